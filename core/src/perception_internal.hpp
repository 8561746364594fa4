// Internals of perception: the voxel-hash neighbour grid, normals and the primitive fits.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "pivot/perception.hpp"

namespace pivot::internal {

// Open-addressing hash from voxel keys to ints; reset() keeps the capacity it has grown to, so a
// table reused for clouds of the same size allocates nothing.
class KeyTable {
 public:
  KeyTable() = default;
  KeyTable(const KeyTable&) = delete;
  KeyTable& operator=(const KeyTable&) = delete;

  // Empties the table, sized for `entries` keys.
  void reset(std::size_t entries);
  // Stores key → value; the key must not be present yet.
  void insert(std::uint64_t key, int value);
  // The value stored for key, or -1.
  [[nodiscard]] int find(std::uint64_t key) const;

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // VoxelGrid keys use 63 bits
  std::vector<std::uint64_t> keys_;
  std::vector<int> values_;
  std::size_t mask_ = 0;
};

// An occupied voxel: its key and its [begin, end) in VoxelGrid::order().
struct Voxel {
  std::uint64_t key = 0;
  int begin = 0, end = 0;
};

// Points bucketed by a cubic voxel of side `cell`: `order` lists point indices grouped by voxel,
// `voxels` the occupied voxels. Rebuilt per cloud without allocation once grown; queried without.
class VoxelGrid {
 public:
  VoxelGrid() = default;
  VoxelGrid(const VoxelGrid&) = delete;
  VoxelGrid& operator=(const VoxelGrid&) = delete;

  void build(const std::vector<Eigen::Vector3d>& points, double cell);
  [[nodiscard]] Eigen::Vector3i cell_of(const Eigen::Vector3d& p) const;
  [[nodiscard]] static std::uint64_t key(int x, int y, int z);
  // Range of `order` in voxel (x, y, z); begin == end when empty.
  void range(int x, int y, int z, int& begin, int& end) const;
  // Index into voxels() of voxel (x, y, z), or -1 when empty.
  [[nodiscard]] int voxel_index(int x, int y, int z) const { return table_.find(key(x, y, z)); }
  [[nodiscard]] const std::vector<int>& order() const { return order_; }
  [[nodiscard]] const std::vector<Voxel>& voxels() const { return voxels_; }

 private:
  double cell_ = 1.0;
  std::vector<std::pair<std::uint64_t, int>> keyed_;
  std::vector<int> order_;
  std::vector<Voxel> voxels_;
  KeyTable table_;
};

// Scratch of the normal estimation and the fits, reused between calls.
struct FitScratch {
  VoxelGrid grid;
  std::vector<double> s, sorted, near_lo, near_hi, values;
  std::vector<int> candidates;
  std::vector<char> rest;
  std::vector<Eigen::Vector2d> xy, hull;
};

// The in-plane direction (perpendicular to the unit `axis`) of one side of the minimum-area
// rectangle around the points' projections: a convex hull (monotone chain), then rotating
// calipers over its edges.
[[nodiscard]] Eigen::Vector3d min_area_side(const std::vector<Eigen::Vector3d>& points,
                                            const Eigen::Vector3d& axis, FitScratch& scratch);

// Per-point PCA normals over neighbours within `radius`; valid[i] is 0 where the neighbourhood is
// too small or not planar. Normals have unit length and arbitrary sign.
void estimate_normals(const std::vector<Eigen::Vector3d>& points, double radius,
                      FitScratch& scratch, std::vector<Eigen::Vector3d>& normals,
                      std::vector<char>& valid);

// The floor the object rests on: n · p = offset, n up.
struct FloorConstraint {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
};

// Cuboid from the two most populated sign-insensitive normal clusters (appendix A). Writes the
// primitive (confidence left 0). False when the normals give no two distinct directions.
bool fit_cuboid(const std::vector<Eigen::Vector3d>& points,
                const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& valid,
                const FloorConstraint& floor, double cluster_angle, FitScratch& scratch,
                ObjectPrimitive& cuboid);

// Cylinder: the cuboid's axes as candidate symmetry axes, the one whose 90°-rotated union has the
// smallest box wins (appendix A), then refined by the side normals and a circle fit.
void fit_cylinder(const std::vector<Eigen::Vector3d>& points,
                  const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& valid,
                  const FloorConstraint& floor, const ObjectPrimitive& cuboid, FitScratch& scratch,
                  ObjectPrimitive& cylinder);

// Mean distance of the points to the primitive's surface, metres; `inlier_share` (optional)
// receives the share of the points within inlier_distance of it.
[[nodiscard]] double surface_residual(const std::vector<Eigen::Vector3d>& points,
                                      const ObjectPrimitive& primitive,
                                      double inlier_distance = 0.0, double* inlier_share = nullptr);

// Reduces `points` (whose input indices are `index`) to one point per cube of side `voxel`, the
// centroid of the cube's points (PCL's VoxelGrid). Afterwards point i stands for the input points
// members[offset[i]] .. members[offset[i + 1] - 1]. False (nothing changed) when PCL cannot grid
// the cloud at that size (its voxel count would overflow).
bool reduce_cloud(double voxel, std::vector<Eigen::Vector3d>& points, const std::vector<int>& index,
                  std::vector<int>& offset, std::vector<int>& members);

// Everything perceive() needs between input and result, kept by PerceptionWorkspace.
struct PerceptionScratch {
  std::vector<Eigen::Vector3d> points;  // finite input points (reduced: the cubes' centroids)
  std::vector<int> index;               // their indices in the input (unreduced)
  std::vector<int> group_offset, group_members;  // reduced: the input points of each point
  std::vector<Eigen::Vector3f> levelled;         // the input rotated level, when it was tilted
  std::vector<double> residuals;
  std::vector<double> plane_band;              // per result plane, its band (metres)
  std::vector<std::vector<float>> edge_depth;  // perceive_depth: the frames' filtered copies
  std::vector<DepthFrame> edge_frames;
  std::vector<double> heights, floor_y, strip_x, outer, x, y, h;
  std::vector<int> inliers, histogram, counts;
  std::vector<char> environment, above_floor, hit, dropped;
  std::vector<Eigen::Vector3d> candidates;  // points left for the object
  std::vector<int> candidate_index;         // into `points`
  VoxelGrid cluster_grid;
  std::vector<int> parent, root_cluster, point_cluster, cluster_size, cluster_order;
  std::vector<Eigen::Vector3d> object_points, normals, samples;
  std::vector<char> valid;
  FitScratch fit;
};

}  // namespace pivot::internal
