// Geometry the simulator draws, ray-casts and collides: triangle meshes in a body's own frame, and
// bodies placing them in the world. Metres; poses X_WB map body coordinates to world coordinates.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"

namespace pivot::sim {

using logs::Status;

// What a pixel or point belongs to: the ground-truth labels of the depth cameras.
enum class Label : std::uint8_t {
  kBackground = 0,
  kObject = 1,
  kShelfBottom = 2,
  kShelfWall = 3,
  kRobot = 4,
};

// Triangles with outward-facing counter-clockwise winding, vertices in the shape's own frame.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;  // indices into vertices
};

// A box of full side lengths `size`, centred at the origin, axes along x, y, z.
[[nodiscard]] TriangleMesh make_box_mesh(const Eigen::Vector3d& size);
// A cylinder about z, centred at the origin (z from -height/2 to +height/2), `segments` around.
[[nodiscard]] TriangleMesh make_cylinder_mesh(double radius, double height, int segments = 48);
// A capsule about z: a cylinder of `length` between the centres of two hemispheres of `radius`.
[[nodiscard]] TriangleMesh make_capsule_mesh(double radius, double length, int segments = 24);

// Reads a triangle mesh from an OBJ (v/f lines; polygons are fanned) or STL (ASCII or binary) file,
// chosen by extension. Errors name the file, the line or byte, and what was wrong.
Status load_mesh(const std::string& path, TriangleMesh& out);

// Axis-aligned bounds of the mesh's vertices in its own frame.
void mesh_bounds(const TriangleMesh& mesh, Eigen::Vector3d& min, Eigen::Vector3d& max);

// A rigid body's geometry placed in the world, with the label its pixels get and a display colour.
struct Body {
  std::string name;
  Label label = Label::kObject;
  TriangleMesh mesh;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  std::array<float, 4> rgba = {0.8f, 0.8f, 0.8f, 1.0f};
};

}  // namespace pivot::sim
