// Reduction of a dense cloud to a standard density with PCL's VoxelGrid (docs/dependencies.md),
// keeping for each centroid the input points it stands for.
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>

#include "perception_internal.hpp"

namespace pivot::internal {

bool reduce_cloud(double voxel, std::vector<Eigen::Vector3d>& points, const std::vector<int>& index,
                  std::vector<int>& offset, std::vector<int>& members) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr in(new pcl::PointCloud<pcl::PointXYZ>);
  in->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    (*in)[i] = pcl::PointXYZ(static_cast<float>(points[i].x()), static_cast<float>(points[i].y()),
                             static_cast<float>(points[i].z()));
  // PCL grids in float; the cube of a point is floor(p / leaf) as it computes it.
  const float leaf = static_cast<float>(voxel), inverse = 1.0f / leaf;
  const auto cell = [&](const pcl::PointXYZ& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x * inverse)),
                           static_cast<int>(std::floor(p.y * inverse)),
                           static_cast<int>(std::floor(p.z * inverse)));
  };
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = -lo;
  for (const pcl::PointXYZ& p : *in) {
    lo = lo.cwiseMin(p.getVector3fMap());
    hi = hi.cwiseMax(p.getVector3fMap());
  }
  const double cells = (std::floor(hi.x() * inverse) - std::floor(lo.x() * inverse) + 1) *
                       (std::floor(hi.y() * inverse) - std::floor(lo.y() * inverse) + 1) *
                       (std::floor(hi.z() * inverse) - std::floor(lo.z() * inverse) + 1);
  if (!(cells < 2.0e9)) return false;  // PCL's grid index is an int
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(in);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setMinimumPointsNumberPerVoxel(1);
  pcl::PointCloud<pcl::PointXYZ> out;
  grid.filter(out);
  if (out.empty()) return false;
  // Centroid of each cube, found by the cube of each input point (a centroid lies in its cube;
  // where float rounding puts it on a face, the nearest centroid among the neighbours serves).
  KeyTable table;
  table.reset(out.size());
  for (std::size_t j = 0; j < out.size(); ++j) {
    const Eigen::Vector3i c = cell(out[j]);
    if (table.find(VoxelGrid::key(c.x(), c.y(), c.z())) < 0)
      table.insert(VoxelGrid::key(c.x(), c.y(), c.z()), static_cast<int>(j));
  }
  std::vector<int> owner(points.size(), -1), count(out.size() + 1, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3i c = cell((*in)[i]);
    int j = table.find(VoxelGrid::key(c.x(), c.y(), c.z()));
    if (j < 0) {
      float best = INFINITY;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const int k = table.find(VoxelGrid::key(c.x() + dx, c.y() + dy, c.z() + dz));
            if (k < 0) continue;
            const float d = ((*in)[i].getVector3fMap() - out[k].getVector3fMap()).squaredNorm();
            if (d < best) best = d, j = k;
          }
    }
    if (j < 0) return false;  // cannot happen: every input point is in some cube
    owner[i] = j;
    ++count[j + 1];
  }
  offset.assign(count.begin(), count.end());
  for (std::size_t j = 1; j < offset.size(); ++j) offset[j] += offset[j - 1];
  members.resize(points.size());
  std::vector<int> next(offset.begin(), offset.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i) members[next[owner[i]]++] = index[i];
  points.resize(out.size());
  for (std::size_t j = 0; j < out.size(); ++j) points[j] = out[j].getVector3fMap().cast<double>();
  return true;
}

}  // namespace pivot::internal
