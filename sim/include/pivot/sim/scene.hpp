// Scenes: a shelf, objects in it, the robot, the camera rig and the seed, saved and loaded as a
// readable JSON file and recorded in logs. Frames: world W has z up with the robot's base at its
// origin; the shelf frame S has its origin at the centre of the front edge of the shelf floor's top
// surface, x along the opening, y into the shelf, z up. Metres, radians (the file uses degrees
// where its field name says `_deg`), kilograms.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "pivot/sim/camera_model.hpp"
#include "pivot/sim/shapes.hpp"

namespace pivot::sim {

enum class ShelfVariant { kBackWall, kNoBackWall, kMiddleWall, kCorner };

struct Shelf {
  double inner_length = 0.475;  // along the opening (S x)
  double depth = 0.19;          // into the shelf (S y)
  double height = 0.315;        // floor top to ceiling bottom (S z)
  double wall_thickness = 0.015;
  double bottom_thickness = 0.02;
  ShelfVariant variant = ShelfVariant::kBackWall;
  // A board on top of the walls (wall_thickness thick, over the whole footprint), as most shelves
  // are built; the cameras look in under its front edge.
  bool top_board = false;
  double yaw = 0.0;                                   // about W z, radians
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();   // in W x, y, metres
  Eigen::Vector3d nominal_position{0.0, 0.30, 0.10};  // S origin in W before the offset

  [[nodiscard]] Eigen::Isometry3d X_WS() const;
};

enum class ObjectShape { kCuboid, kCylinder, kMesh };

// One object: its catalogue name, shape, size after scaling, mass, pose of its centroid frame O
// (axes along the primitive's principal axes; a cylinder's symmetry axis is O z).
struct SceneObject {
  std::string name;
  ObjectShape shape = ObjectShape::kCuboid;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();  // cuboid x, y, z; cylinder (d, d, h)
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();       // applied to the catalogue's dimensions
  double mass = 0.0;
  std::string mesh_path;  // kMesh only: OBJ or STL, metres, in O
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
};

struct SceneRobot {
  std::string urdf;  // empty: no robot in the scene; relative paths are against the data folder
  std::vector<double> q;
  Eigen::Isometry3d X_WBase = Eigen::Isometry3d::Identity();
};

struct Scene {
  std::uint64_t seed = 1;
  Shelf shelf;
  std::vector<SceneObject> objects;
  SceneRobot robot;
  std::vector<Camera> cameras;
  bool depth_noise = true;
};

// --- catalogue ---------------------------------------------------------------------------------

struct CatalogueEntry {
  const char* name;
  ObjectShape shape;
  Eigen::Vector3d dimensions;  // metres: cuboid x, y, z; cylinder (diameter, diameter, height)
  double mass;                 // kilograms
};
// The YCB-sized objects of the published data-generation configuration.
[[nodiscard]] const std::vector<CatalogueEntry>& object_catalogue();
[[nodiscard]] const CatalogueEntry* find_catalogue_entry(const std::string& name);

// --- files -------------------------------------------------------------------------------------

// JSON text of a scene: fields in a stable order, numbers in the shortest form that reads back to
// the same double (poses pass through a quaternion, so they come back to about 1e-16).
[[nodiscard]] std::string scene_to_json(const Scene& scene);
// Parses and validates; errors name the field ("objects[0].dimensions[1] must be positive").
Status scene_from_json(const std::string& text, Scene& out);
Status save_scene(const Scene& scene, const std::string& path);
Status load_scene(const std::string& path, Scene& out);

// Checks sizes, finiteness, known objects and that no object intersects the shelf or another
// object (oriented bounding boxes, 0.5 mm tolerance); errors name the field and the part hit.
Status validate_scene(const Scene& scene);

// --- geometry ----------------------------------------------------------------------------------

// The shelf's boards as world-placed boxes (floor labelled kShelfBottom, the rest kShelfWall).
[[nodiscard]] std::vector<Body> shelf_bodies(const Shelf& shelf);
// The object's shape as a world-placed body (meshes loaded from mesh_path).
Status object_body(const SceneObject& object, Body& out);
// Oriented-box overlap by separating axes; sizes are full side lengths.
[[nodiscard]] bool boxes_overlap(const Eigen::Isometry3d& X_WA, const Eigen::Vector3d& size_a,
                                 const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& size_b,
                                 double tolerance = 0.0);

// The default rig: front, front-left and front-right cameras around the shelf opening.
[[nodiscard]] std::vector<Camera> default_camera_rig(
    const Shelf& shelf, const CameraIntrinsics& intrinsics = CameraIntrinsics::d415(320, 240));

// --- sampling ----------------------------------------------------------------------------------

enum class Placement { kNearWall, kCorner, kMiddle };

struct SamplerOptions {
  std::vector<std::string> objects;         // catalogue names to draw from; empty: all
  double scale_min = 0.6, scale_max = 1.3;  // per principal axis
  std::vector<Placement> placements = {Placement::kNearWall, Placement::kCorner,
                                       Placement::kMiddle};
  bool random_shelf = true;  // shelf size, variant, yaw and offset from the published ranges
  bool with_robot = true;    // the Panda at its ready pose
};

// A scene drawn reproducibly from `seed`: shelf, one object in a stable pose near a wall, in a
// corner or in the middle, not intersecting anything, and the default rig.
Status sample_scene(std::uint64_t seed, const SamplerOptions& options, Scene& out);

}  // namespace pivot::sim
