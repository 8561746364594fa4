// Volumetric fusion: a truncated signed distance field (TSDF) over a bounded dense voxel volume,
// integrated from depth images with known camera poses (a wrist camera moved around the shelf), and
// the world-frame cloud of its zero crossings with normals from the TSDF gradient.
//
// Frames and units: world W, metres. Cameras use the optical frame (z forward = depth, x right,
// y down); pixel (u, v) covers [u, u + 1) × [v, v + 1) with its centre at (u + 0.5, v + 0.5), the
// same pinhole convention as the simulator's cameras.
//
// Model / Data: TsdfOptions is the description; TsdfVolume is the workspace. reset() allocates the
// voxels once; integrate() and extract() allocate nothing after that (extract() reuses the
// capacity of the caller's vectors).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <vector>

#include "pivot/depth_filter.hpp"
#include "pivot/logs/status.hpp"

namespace pivot {

// Pinhole intrinsics: focal lengths and principal point in pixels (continuous coordinates).
struct PinholeIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0;
  double cx = 0, cy = 0;
};

// One depth image and the pose it was taken from. depth: z of the surface in the camera frame,
// metres, row-major [height * width]; 0, negative, NaN and inf mean "no return" (counted, skipped).
struct DepthFrame {
  PinholeIntrinsics intrinsics;
  std::span<const float> depth;
  Eigen::Isometry3d X_WCam = Eigen::Isometry3d::Identity();
};

struct TsdfOptions {
  double voxel_size = 0.003;  // metres, edge of a cubic voxel
  double truncation = 0.012;  // metres, at least 2 × voxel_size; the field is clamped to ±1 beyond
  // The volume: voxel centres fill this world-frame box. Empty (the default): the box around every
  // valid depth point of the frames given to fuse_depth_frames, grown by bounds_margin.
  Eigen::AlignedBox3d bounds_W;
  double bounds_margin = 0.02;
  double min_depth = 0.05, max_depth = 4.0;  // metres; returns outside are skipped
  float max_weight = 128.0f;                 // running-average weight cap (lets a scene change)
  float min_extract_weight = 0.5f;       // both voxels of a crossing need this much (one view: 1 in
                                         // front of the surface, 1 − depth/truncation behind it)
  std::int64_t max_voxels = 64'000'000;  // larger volumes are refused (a units mistake)
  // perceive_depth only: the frames' flying pixels are removed first (depth_filter.hpp, on a
  // copy; OpenCV allocates per call). fuse_depth_frames itself never filters.
  bool remove_depth_edges = true;
  DepthEdgeOptions depth_edges;
};

struct TsdfDiagnostics {
  int frames = 0;
  std::int64_t pixels = 0;
  std::int64_t invalid_pixels = 0;  // 0, NaN, inf or out of [min_depth, max_depth]
  std::int64_t voxels_updated = 0;  // voxel updates summed over frames
};

// A dense TSDF volume. Moves; does not copy.
class TsdfVolume {
 public:
  TsdfVolume() = default;
  TsdfVolume(const TsdfVolume&) = delete;
  TsdfVolume& operator=(const TsdfVolume&) = delete;
  TsdfVolume(TsdfVolume&&) = default;
  TsdfVolume& operator=(TsdfVolume&&) = default;

  // Sizes the volume for options.bounds_W and clears it (allocates only when it grows). Errors:
  // non-positive or non-finite voxel size, truncation under 2 voxels, empty or non-finite bounds,
  // more than max_voxels voxels, min_depth >= max_depth, max_weight < 1.
  [[nodiscard]] logs::Status reset(const TsdfOptions& options);

  // Integrates one frame (projective distance along the optical axis, weight 1 per observation).
  // Errors: no reset yet, non-positive size or focal length, a depth span of the wrong length, a
  // pose with a non-finite entry or a rotation that is not orthonormal with determinant +1, a
  // frame without a single valid return. The volume is unchanged on error.
  [[nodiscard]] logs::Status integrate(const DepthFrame& frame);

  // The zero crossings between neighbouring observed voxels (along x, y and z), linearly
  // interpolated, in the world frame; normals_W (unit, pointing out of the surface toward free
  // space) from the central-difference TSDF gradient. Clears and fills the vectors.
  void extract(std::vector<Eigen::Vector3f>& points_W,
               std::vector<Eigen::Vector3f>& normals_W) const;

  // Field value in [-1, 1] (distance / truncation) and weight of voxel (i, j, k).
  [[nodiscard]] float tsdf(int i, int j, int k) const { return tsdf_[index(i, j, k)]; }
  [[nodiscard]] float weight(int i, int j, int k) const { return weight_[index(i, j, k)]; }
  // World position of voxel (i, j, k)'s centre.
  [[nodiscard]] Eigen::Vector3d voxel_centre(int i, int j, int k) const {
    return origin_W_ + options_.voxel_size * Eigen::Vector3d(i, j, k);
  }
  [[nodiscard]] Eigen::Vector3i dims() const { return dims_; }
  [[nodiscard]] const TsdfOptions& options() const { return options_; }
  [[nodiscard]] const TsdfDiagnostics& diagnostics() const { return diagnostics_; }

 private:
  [[nodiscard]] std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * static_cast<std::size_t>(dims_.y()) +
            static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(dims_.x()) +
           static_cast<std::size_t>(i);
  }
  // Central-difference gradient of the field at voxel (i, j, k) (one-sided at unobserved
  // neighbours); false when neither neighbour along some axis is observed.
  bool gradient(int i, int j, int k, Eigen::Vector3f& g) const;

  TsdfOptions options_;
  Eigen::Vector3d origin_W_ = Eigen::Vector3d::Zero();  // centre of voxel (0, 0, 0)
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  std::vector<float> tsdf_, weight_;
  TsdfDiagnostics diagnostics_;
};

// Checks a frame without integrating it (the same errors as integrate()).
[[nodiscard]] logs::Status check_depth_frame(const DepthFrame& frame);

// Fuses the frames into `volume` (bounds from the frames when options.bounds_W is empty) and
// extracts its cloud. Errors: no frames, any bad frame (named by its index), a bad volume.
[[nodiscard]] logs::Status fuse_depth_frames(std::span<const DepthFrame> frames,
                                             const TsdfOptions& options, TsdfVolume& volume,
                                             std::vector<Eigen::Vector3f>& points_W,
                                             std::vector<Eigen::Vector3f>& normals_W);

}  // namespace pivot
