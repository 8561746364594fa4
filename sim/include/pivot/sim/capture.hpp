// Capturing a scene as the rig sees it: every camera's depth and label image by ray casting the
// shelf, the objects and the robot's links, the fused world-frame cloud, and debug images.
#pragma once

#include <string>
#include <vector>

#include "pivot/perception.hpp"
#include "pivot/sim/depth_camera.hpp"
#include "pivot/sim/png.hpp"
#include "pivot/sim/point_cloud.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::sim {

struct CaptureOptions {
  int threads = 2;            // ray-casting threads
  double crop_margin = 0.03;  // metres around the shelf's outer box kept in the fused cloud
  double voxel_size = 0.003;  // metres; 0 keeps every point
  // Embree's device configuration (rtcNewDevice): e.g. "threads=1" to build the scene's BVH on
  // the calling thread alone, for programs that run one scene per process on every core.
  std::string embree_config;
  // validate_scene first (user input). The task loop captures states the contact engine left,
  // which rest in contact within its compliance and whose bounding boxes (all the scene check
  // knows of a cylinder or a mesh) may overlap a board the shape itself does not touch.
  bool validate = true;
};

struct SceneCapture {
  std::vector<Body> bodies;       // what was ray cast: shelf boards, objects, robot links
  std::vector<DepthImage> depth;  // one per scene camera, in scene order
  PointCloud fused;               // all cameras, world frame, cropped and downsampled
  CloudStats deprojection, cropping, downsampling;
};

// The robot's links as world-placed bodies at the scene's configuration (none without a robot).
Status robot_bodies(const SceneRobot& robot, std::vector<Body>& out);

// Ray casts every camera (noise as the scene says, seeded from scene.seed) and fuses the clouds.
Status capture_scene(const Scene& scene, const CaptureOptions& options, SceneCapture& out);

class MarkerList;

// One debug image per camera: the bodies, the fused cloud coloured by label, the object's pose, and
// any extra markers (an estimate, contacts).
Status render_debug_images(const Scene& scene, const SceneCapture& capture,
                           std::vector<RgbaImage>& out, const MarkerList* extra = nullptr);

// The ground truth of an object as perception would report it (meshes by their bounding box).
[[nodiscard]] ObjectPrimitive true_primitive(const SceneObject& object);

// The colour a label is drawn in.
[[nodiscard]] std::array<float, 4> label_colour(Label label);

}  // namespace pivot::sim
