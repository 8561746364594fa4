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

// What a real rig does to the data, beyond the camera's own noise model (DepthNoise): the stress
// variants of bench_perception (docs/perception.md). All zero: the simulator as it always was.
struct SensorStress {
  // Axial depth noise facing the camera at 0.5 m (metres): DepthNoise's axial_a and axial_b are
  // scaled together to give it (its default is 0.875 mm). 0 keeps the default.
  double axial_sigma_at_half_metre = 0.0;
  // Share, in [0, 1], of the returned pixels at a depth edge (a 4-neighbour's noise-free depth
  // more than DepthNoise::edge_threshold away) whose depth becomes a mixture of the two sides:
  // z + t (z_neighbour - z), t uniform in (0, 1), as a stereo matcher's window straddling a
  // silhouette gives.
  double flying_pixels = 0.0;
  // Calibration error: each camera's cloud is deprojected with its pose moved by this much
  // (metres, radians) about a direction drawn per camera from the scene's seed; rendering uses
  // the true pose.
  double extrinsic_position = 0.0;
  double extrinsic_rotation = 0.0;
  // The world frame the cloud is reported in, tilted by this angle (radians) about a horizontal
  // axis through W's origin drawn from the scene's seed (a rig's world calibration off level).
  // SceneCapture::X_WtiltW says how; the truth in that frame is X_WtiltW * X_WO.
  double tilt = 0.0;
  // Ok, or an error naming the first field that is negative, non-finite or out of range.
  [[nodiscard]] Status check() const;
};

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
  SensorStress stress;
};

struct SceneCapture {
  std::vector<Body> bodies;       // what was ray cast: shelf boards, objects, robot links
  std::vector<DepthImage> depth;  // one per scene camera, in scene order
  PointCloud fused;               // all cameras, world frame, cropped and downsampled
  CloudStats deprojection, cropping, downsampling;
  // The frame `fused` is in, relative to W: identity unless SensorStress::tilt is set.
  Eigen::Isometry3d X_WtiltW = Eigen::Isometry3d::Identity();
  // Each camera's pose as the rig believes it, in the frame of `fused` (the scene's poses but for
  // SensorStress's extrinsic error and tilt): what depth images are fused with.
  std::vector<Eigen::Isometry3d> believed_X_WCam;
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
