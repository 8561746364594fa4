// Internals of perception: the voxel-hash neighbour grid, normals and the primitive fits.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "pivot/perception.hpp"

namespace pivot::internal {

// Points bucketed by a cubic voxel of side `cell`: `order` lists point indices grouped by voxel,
// `ranges` maps a voxel key to its [begin, end) in `order`. Built once, queried without allocation.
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
  [[nodiscard]] const std::vector<int>& order() const { return order_; }
  [[nodiscard]] const std::unordered_map<std::uint64_t, std::pair<int, int>>& ranges() const {
    return ranges_;
  }

 private:
  double cell_ = 1.0;
  std::vector<int> order_;
  std::unordered_map<std::uint64_t, std::pair<int, int>> ranges_;
};

// Per-point PCA normals over neighbours within `radius`; valid[i] is 0 where the neighbourhood is
// too small or not planar. Normals have unit length and arbitrary sign.
void estimate_normals(const std::vector<Eigen::Vector3d>& points, double radius,
                      std::vector<Eigen::Vector3d>& normals, std::vector<char>& valid);

// The floor the object rests on: n · p = offset, n up.
struct FloorConstraint {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
};

// Cuboid from the two most populated sign-insensitive normal clusters (appendix A). Writes the
// primitive (confidence left 0). False when the normals give no two distinct directions.
bool fit_cuboid(const std::vector<Eigen::Vector3d>& points,
                const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& valid,
                const FloorConstraint& floor, double cluster_angle, ObjectPrimitive& cuboid);

// Cylinder: the cuboid's axes as candidate symmetry axes, the one whose 90°-rotated union has the
// smallest box wins (appendix A), then refined by the side normals and a circle fit.
void fit_cylinder(const std::vector<Eigen::Vector3d>& points,
                  const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& valid,
                  const FloorConstraint& floor, const ObjectPrimitive& cuboid,
                  ObjectPrimitive& cylinder);

// Mean distance of the points to the primitive's surface, metres.
[[nodiscard]] double surface_residual(const std::vector<Eigen::Vector3d>& points,
                                      const ObjectPrimitive& primitive);

}  // namespace pivot::internal
