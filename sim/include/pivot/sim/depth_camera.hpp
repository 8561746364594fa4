// Depth cameras ray-cast with Embree 3: a scene of labelled static and dynamic bodies, and depth +
// label images rendered from it with an optional noise model resembling an Intel RealSense D415.
//
// Frames and units: world W (metres); camera poses X_WCam in the optical frame (z forward, x right,
// y down, camera_model.hpp); body poses X_WB. Images are row-major, pixel (u, v) at index
// v * width + u, its ray through the pixel centre (u + 0.5, v + 0.5).
//
// Errors: no exception crosses this API. Bad input (non-finite or non-rigid poses, unknown ids,
// empty or malformed meshes, zero-size images, bad noise parameters) returns a Status whose message
// names the function, the body or camera and what was wrong; Embree errors are returned the same
// way.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "pivot/sim/camera_model.hpp"
#include "pivot/sim/shapes.hpp"

namespace pivot::sim {

// One rendered camera frame. Copyable and movable; render_depth reuses its buffers when the size
// is unchanged, so rendering into the same image again allocates nothing.
struct DepthImage {
  int width = 0;
  int height = 0;
  // Measured depth: z of the hit point in the camera frame, metres; 0 = no return (a miss, or a
  // pixel the noise model dropped). [height * width]
  std::vector<float> depth;
  // Noise-free depth of the surface the pixel's ray hit (the laterally jittered ray when lateral
  // noise is on), before axial noise, range limits, quantisation and dropout; 0 = miss.
  std::vector<float> depth_exact;
  // What the pixel's ray hit (kBackground for a miss), kept even where noise dropped the depth.
  std::vector<Label> labels;

  [[nodiscard]] float depth_at(int u, int v) const { return depth[index(u, v)]; }
  [[nodiscard]] Label label_at(int u, int v) const { return labels[index(u, v)]; }
  [[nodiscard]] std::size_t index(int u, int v) const {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(u);
  }
};

// The depth noise of an active stereo camera. Defaults resemble a D415 at 640×480 (55 mm baseline,
// ~0.08 px sub-pixel disparity error, 1 mm depth unit). Applied per pixel in this order:
//
//   1. lateral:  the ray goes through (u + 0.5 + du, v + 0.5 + dv), du, dv ~ N(0, lateral_px²);
//                constant in pixels, so the lateral error in metres, z·lateral_px/f, grows with z.
//   2. axial:    z' = z + sigma_z · n,  n ~ N(0, 1),
//                sigma_z = (axial_a + axial_b · z²) · min(1 / |cos θ|, grazing_max_factor),
//                θ the angle between the ray and the surface normal at the hit.
//   3. range:    z' <= 0 or outside [min_depth, max_depth] gives 0 (no return).
//   4. quantise: z'' = depth_unit · round(z' / depth_unit), halves up; depth_unit = 0 keeps z'.
//   5. edges:    once the whole image is cast, a returned pixel whose noise-free depth differs
//                from a 4-neighbour's by more than edge_threshold (or whose neighbour is a miss)
//                is dropped (depth 0) with probability edge_dropout.
//
// Random numbers come from a counter-based generator keyed by (the two draws render_depth takes
// from its rng, the camera's name, the pixel index), so a frame depends only on the seed, never
// on the thread count or the ray path.
struct DepthNoise {
  bool enabled = true;
  // axial_b = subpixel / (fx · baseline) = 0.08 / (1005 px · 0.055 m) at the D415's 1280 px
  // width; sigma_z facing the camera is 0.875 mm at 0.5 m and 2.0 mm at 1 m.
  double axial_a = 0.0005;          // metres, noise floor at z = 0
  double axial_b = 0.0015;          // 1/metre
  double grazing_max_factor = 4.0;  // clip on 1/|cos θ| (θ = 75.5°), >= 1
  double lateral_px = 0.3;          // pixels, standard deviation of du and dv
  double edge_threshold = 0.02;     // metres, depth jump between neighbours that counts as an edge
  double edge_dropout = 0.5;        // probability that an edge pixel is dropped, in [0, 1]
  double depth_unit = 0.001;        // metres per count: 0 (none) or >= max_depth / 2^24
  double min_depth = 0.16;          // metres, nearest return
  double max_depth = 10.0;          // metres, farthest return

  // Noise switched off: depth is the exact z of the pixel-centre ray.
  [[nodiscard]] static DepthNoise off() {
    DepthNoise n;
    n.enabled = false;
    return n;
  }
  // Ok, or an error naming the first parameter that is non-finite or out of range.
  [[nodiscard]] Status check() const;
};

// Scene construction options.
struct DepthSceneOptions {
  int threads = 2;            // render threads, the calling thread included, >= 1
  std::string embree_config;  // rtcNewDevice configuration, e.g. "isa=avx2" to force a kernel ISA
};

// Index of a body in a DepthScene, in the order bodies were added (0, 1, 2, ...).
using BodyId = int;

// The ray-casting model: an Embree device and a two-level scene. Static bodies (the shelf) are
// baked into world coordinates in one bottom-level BVH that is built once (and again only if a
// static body is added later); each dynamic body (object, robot links) has its own bottom-level BVH
// in its body frame, placed by an instance transform, so set_pose + commit rebuilds only the small
// top-level BVH over the instances. Every geometry carries its body's Label.
//
// Usage: init, add bodies, commit, render; after set_pose or add_*, commit again before rendering.
// Mutating calls are not thread-safe; render_depth may be called from several threads at once on
// a committed scene (calls share the scene's worker threads and run one after another).
// Movable, not copyable (it owns the Embree device and the worker threads).
class DepthScene {
 public:
  DepthScene();
  ~DepthScene();
  DepthScene(DepthScene&&) noexcept;
  DepthScene& operator=(DepthScene&&) noexcept;
  DepthScene(const DepthScene&) = delete;
  DepthScene& operator=(const DepthScene&) = delete;

  // Creates the Embree device and the worker threads. Errors: threads < 1, a device Embree rejects
  // (the configuration string is named), threads that cannot be started. Calling it again resets.
  Status init(const DepthSceneOptions& options = {});

  // Adds a body that never moves, its mesh placed at body.X_WB. `id` (optional) receives its id.
  // Errors: not initialised, empty mesh, out-of-range triangle index, non-finite vertex or pose,
  // non-rigid pose.
  Status add_static(const Body& body, BodyId* id = nullptr);
  // Adds a body that set_pose moves, initially at body.X_WB. Errors as add_static.
  Status add_dynamic(const Body& body, BodyId* id = nullptr);
  // Moves dynamic body `id` to X_WB (in effect after the next commit); allocates nothing. Errors:
  // unknown id, a static body, non-finite or non-rigid pose; on error the scene is unchanged.
  Status set_pose(BodyId id, const Eigen::Isometry3d& X_WB);
  // Builds what changed: the static BVH if a static body was added, then the top-level BVH.
  Status commit();
  // Sets the number of render threads (caller included); restarts the workers. Errors: n < 1.
  Status set_threads(int threads);

  [[nodiscard]] bool initialised() const { return impl_ != nullptr; }
  [[nodiscard]] bool committed() const;  // no changes since the last commit
  [[nodiscard]] int threads() const;
  [[nodiscard]] int body_count() const;
  // How many times the static BVH was built: stays 1 while only dynamic bodies move.
  [[nodiscard]] int static_builds() const;

  struct Impl;  // defined in depth_camera.cpp

 private:
  friend Status render_depth(const DepthScene&, const Camera&, const DepthNoise&, std::mt19937&,
                             DepthImage&);
  friend Status render_depth_single_ray(const DepthScene&, const Camera&, const DepthNoise&,
                                        std::mt19937&, DepthImage&);
  std::unique_ptr<Impl> impl_;
};

// Renders `camera`'s depth and label images into `out` (resized to the camera's intrinsics): one
// ray per pixel in 4×4 packets (rtcIntersect16), bands of rows spread across the scene's threads.
// Takes two numbers from `rng` per call (with noise on or off). Allocates only when out's size
// changes. Runs with flush-to-zero/denormals-are-zero set (restored on return), as Embree asks.
// Errors: scene not initialised or not committed, a camera check_camera rejects, bad noise
// parameters; out is left unchanged on error.
Status render_depth(const DepthScene& scene, const Camera& camera, const DepthNoise& noise,
                    std::mt19937& rng, DepthImage& out);

// The reference: the same rays (same set-up and noise) cast one rtcIntersect1 at a time on the
// calling thread; gives the same image as render_depth. Errors as render_depth.
Status render_depth_single_ray(const DepthScene& scene, const Camera& camera,
                               const DepthNoise& noise, std::mt19937& rng, DepthImage& out);

// Ok, or an error naming the camera when its image size is not positive (or above 16384 a side),
// its focal lengths are not finite and positive, its principal point is not finite or its pose
// X_WCam is not a finite rigid transform.
[[nodiscard]] Status check_camera(const Camera& camera);

// Ok, or an error "<what> is not finite" / "<what> is not a rigid transform" (rotation orthonormal
// to 1e-6 with determinant +1).
[[nodiscard]] Status check_pose(const Eigen::Isometry3d& X, const std::string& what);

}  // namespace pivot::sim
