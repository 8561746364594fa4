// Point clouds from depth cameras: deprojection to the world frame, fusion of several cameras,
// cropping to an oriented box and voxel downsampling.
//
// Frames and units: positions p_WP in world W, metres, float32. Every function writes a new cloud
// into `out` (reusing its capacity; `out` must not be an input) and returns a Status for bad input
// (message names the function and the problem). Points with a NaN or infinite coordinate (pixels
// with NaN, infinite or negative depth) are never kept: they are skipped and counted in
// CloudStats::non_finite.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pivot/sim/camera_model.hpp"
#include "pivot/sim/depth_camera.hpp"
#include "pivot/sim/shapes.hpp"

namespace pivot::sim {

// Points in the world with their ground-truth labels and, optionally, the camera each came from.
// Copyable and movable.
struct PointCloud {
  std::vector<Eigen::Vector3f> positions;  // p_WP, metres
  std::vector<Label> labels;               // one per position
  std::vector<std::int32_t> cameras;       // empty, or one per position: source camera index

  [[nodiscard]] std::size_t size() const { return positions.size(); }
  [[nodiscard]] bool empty() const { return positions.empty(); }
  void clear() {
    positions.clear();
    labels.clear();
    cameras.clear();
  }
  // Ok, or an error when labels (or a non-empty cameras) do not have one entry per position.
  [[nodiscard]] Status check() const;
};

// What an operation read and wrote.
struct CloudStats {
  std::size_t points_in = 0;   // pixels with a return (deprojection) or input points
  std::size_t points_out = 0;  // points written
  std::size_t non_finite = 0;  // inputs skipped for a NaN or infinite coordinate or a bad depth
};

// The points of `image`'s returns (depth > 0; depth 0 is "no return" and not counted) in W:
// p_WP = X_WCam · deproject(intrinsics, u, v, depth), labels from the image. With camera_index >= 0
// every point's cameras entry is camera_index; otherwise cameras stays empty. Errors: a camera
// check_camera rejects, an image whose size does not match the camera's, or whose buffers do not
// hold width × height entries.
Status deproject_to_world(const DepthImage& image, const Camera& camera, PointCloud& out,
                          int camera_index = -1, CloudStats* stats = nullptr);

// All points of `clouds` in order. A point's cameras entry is its cloud's entry, or the cloud's
// index in `clouds` where that cloud has none. Errors: a malformed cloud (PointCloud::check).
Status fuse(std::span<const PointCloud> clouds, PointCloud& out, CloudStats* stats = nullptr);

// The points inside the box of full side lengths `size` centred at X_WBox (its axes are the box's),
// boundary included: |(X_WBox⁻¹ p)_i| <= size_i / 2. Order kept. Errors: non-finite or non-rigid
// pose, size not finite and positive, malformed cloud.
Status crop_box(const PointCloud& cloud, const Eigen::Isometry3d& X_WBox,
                const Eigen::Vector3d& size, PointCloud& out, CloudStats* stats = nullptr);

// One point per occupied voxel of a grid of cubes of side voxel_size anchored at the world origin
// (voxel index floor(p / voxel_size) per axis). The point is the voxel's centroid (summed in
// double, in input order); its label is the voxel's most frequent label and its camera the most
// frequent camera index, ties going to the smaller value. Voxels are output in order of their first
// point in the input, so the result is deterministic. Errors: voxel_size not finite and positive, a
// point more than 2^20 voxels from the origin on some axis, malformed cloud.
Status voxel_downsample(const PointCloud& cloud, double voxel_size, PointCloud& out,
                        CloudStats* stats = nullptr);

}  // namespace pivot::sim
