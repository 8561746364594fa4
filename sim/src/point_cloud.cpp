#include "pivot/sim/point_cloud.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

namespace pivot::sim {
namespace {

constexpr std::int64_t kVoxelRange = std::int64_t{1} << 20;  // voxel indices in [-2^20, 2^20)
constexpr std::uint64_t kEmpty = ~std::uint64_t{0};

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Copies point i of `in` to `out` (cameras only where the input has them).
void append(const PointCloud& in, std::size_t i, PointCloud& out) {
  out.positions.push_back(in.positions[i]);
  out.labels.push_back(in.labels[i]);
  if (!in.cameras.empty()) out.cameras.push_back(in.cameras[i]);
}

Status check_alias(const PointCloud& in, const PointCloud& out, const char* fn) {
  if (&in == &out) return Status::error(std::string(fn) + ": out must not be the input cloud");
  return Status::ok();
}

// The most frequent value of `values` (sorted in place), ties to the smallest.
std::int32_t majority(std::vector<std::int32_t>& values) {
  std::sort(values.begin(), values.end());
  std::int32_t best = values.front();
  std::size_t best_n = 0;
  for (std::size_t i = 0; i < values.size();) {
    std::size_t j = i;
    while (j < values.size() && values[j] == values[i]) ++j;
    if (j - i > best_n) {
      best = values[i];
      best_n = j - i;
    }
    i = j;
  }
  return best;
}

// An open-addressing map from packed voxel keys to dense voxel numbers (first-appearance order).
class VoxelTable {
 public:
  explicit VoxelTable(std::size_t points) {
    std::size_t cap = 16;
    while (cap < 2 * points) cap *= 2;
    keys_.assign(cap, kEmpty);
    values_.resize(cap);
    mask_ = cap - 1;
  }
  // The voxel number of `key`, a new one (== count()) if unseen.
  std::uint32_t find_or_add(std::uint64_t key) {
    for (std::size_t s = ((key * 0x9E3779B97F4A7C15ull) >> 20) & mask_;; s = (s + 1) & mask_) {
      if (keys_[s] == key) return values_[s];
      if (keys_[s] == kEmpty) {
        keys_[s] = key;
        return values_[s] = count_++;
      }
    }
  }
  [[nodiscard]] std::uint32_t count() const { return count_; }

 private:
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t mask_ = 0;
  std::uint32_t count_ = 0;
};

}  // namespace

Status PointCloud::check() const {
  if (labels.size() != positions.size()) {
    return Status::error("point cloud has " + std::to_string(positions.size()) + " positions but " +
                         std::to_string(labels.size()) + " labels");
  }
  if (!cameras.empty() && cameras.size() != positions.size()) {
    return Status::error("point cloud has " + std::to_string(positions.size()) + " positions but " +
                         std::to_string(cameras.size()) + " camera indices");
  }
  return Status::ok();
}

Status deproject_to_world(const DepthImage& image, const Camera& camera, PointCloud& out,
                          int camera_index, CloudStats* stats) try {
  PIVOT_RETURN_IF_ERROR(check_camera(camera).with_context("deproject_to_world"));
  const CameraIntrinsics& k = camera.intrinsics;
  if (image.width != k.width || image.height != k.height) {
    return Status::error("deproject_to_world: depth image " + std::to_string(image.width) + "x" +
                         std::to_string(image.height) + " does not match camera '" + camera.name +
                         "' (" + std::to_string(k.width) + "x" + std::to_string(k.height) + ")");
  }
  const std::size_t n = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  if (image.depth.size() != n || image.labels.size() != n) {
    return Status::error("deproject_to_world: depth image buffers hold " +
                         std::to_string(image.depth.size()) + " depths and " +
                         std::to_string(image.labels.size()) + " labels, not " + std::to_string(n));
  }
  out.clear();
  CloudStats st;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t idx = image.index(u, v);
      const float z = image.depth[idx];
      if (z == 0.0f) continue;
      ++st.points_in;
      if (!std::isfinite(z) || z < 0) {
        ++st.non_finite;
        continue;
      }
      out.positions.push_back((camera.X_WCam * deproject(k, u, v, z)).cast<float>());
      out.labels.push_back(image.labels[idx]);
      if (camera_index >= 0) out.cameras.push_back(camera_index);
    }
  }
  st.points_out = out.size();
  if (stats) *stats = st;
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("deproject_to_world: ") + e.what());
}

Status fuse(std::span<const PointCloud> clouds, PointCloud& out, CloudStats* stats) try {
  std::size_t total = 0;
  for (std::size_t c = 0; c < clouds.size(); ++c) {
    PIVOT_RETURN_IF_ERROR(check_alias(clouds[c], out, "fuse"));
    PIVOT_RETURN_IF_ERROR(clouds[c].check().with_context("fuse: cloud " + std::to_string(c)));
    total += clouds[c].size();
  }
  out.clear();
  out.positions.reserve(total);
  out.labels.reserve(total);
  out.cameras.reserve(total);
  CloudStats st;
  st.points_in = total;
  for (std::size_t c = 0; c < clouds.size(); ++c) {
    const PointCloud& in = clouds[c];
    for (std::size_t i = 0; i < in.size(); ++i) {
      if (!in.positions[i].allFinite()) {
        ++st.non_finite;
        continue;
      }
      out.positions.push_back(in.positions[i]);
      out.labels.push_back(in.labels[i]);
      out.cameras.push_back(in.cameras.empty() ? static_cast<std::int32_t>(c) : in.cameras[i]);
    }
  }
  st.points_out = out.size();
  if (stats) *stats = st;
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("fuse: ") + e.what());
}

Status crop_box(const PointCloud& cloud, const Eigen::Isometry3d& X_WBox,
                const Eigen::Vector3d& size, PointCloud& out, CloudStats* stats) try {
  PIVOT_RETURN_IF_ERROR(check_alias(cloud, out, "crop_box"));
  PIVOT_RETURN_IF_ERROR(cloud.check().with_context("crop_box"));
  PIVOT_RETURN_IF_ERROR(check_pose(X_WBox, "crop_box: pose X_WBox"));
  if (!size.allFinite() || (size.array() <= 0).any()) {
    return Status::error("crop_box: size (" + fmt(size.x()) + ", " + fmt(size.y()) + ", " +
                         fmt(size.z()) + ") must be finite and positive");
  }
  // Points are tested in the box frame: p_Box = R_WBox^T (p_W - p_WBox), in double.
  const Eigen::Matrix3d R_BoxW = X_WBox.linear().transpose();
  const Eigen::Vector3d p_WBox = X_WBox.translation(), half = size / 2;
  out.clear();
  CloudStats st;
  st.points_in = cloud.size();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.positions[i];
    if (!p.allFinite()) {
      ++st.non_finite;
      continue;
    }
    const Eigen::Vector3d p_Box = R_BoxW * (p.cast<double>() - p_WBox);
    if ((p_Box.cwiseAbs().array() <= half.array()).all()) append(cloud, i, out);
  }
  st.points_out = out.size();
  if (stats) *stats = st;
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("crop_box: ") + e.what());
}

Status voxel_downsample(const PointCloud& cloud, double voxel_size, PointCloud& out,
                        CloudStats* stats) try {
  PIVOT_RETURN_IF_ERROR(check_alias(cloud, out, "voxel_downsample"));
  PIVOT_RETURN_IF_ERROR(cloud.check().with_context("voxel_downsample"));
  if (!std::isfinite(voxel_size) || voxel_size <= 0) {
    return Status::error("voxel_downsample: voxel size " + fmt(voxel_size) +
                         " must be finite and positive");
  }
  const std::size_t n = cloud.size();
  CloudStats st;
  st.points_in = n;
  // Each finite point's voxel number, in first-appearance order (kEmpty-marked: skipped).
  VoxelTable table(n);
  std::vector<std::uint32_t> voxel_of(n, ~std::uint32_t{0});
  const double inv = 1.0 / voxel_size;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = cloud.positions[i];
    if (!p.allFinite()) {
      ++st.non_finite;
      continue;
    }
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double f = std::floor(static_cast<double>(p[a]) * inv);
      if (f < -static_cast<double>(kVoxelRange) || f >= static_cast<double>(kVoxelRange)) {
        return Status::error("voxel_downsample: point " + std::to_string(i) +
                             " is more than 2^20 voxels of " + fmt(voxel_size) +
                             " m from the origin");
      }
      key = (key << 21) | static_cast<std::uint64_t>(static_cast<std::int64_t>(f) + kVoxelRange);
    }
    voxel_of[i] = table.find_or_add(key);
  }
  // Group the points by voxel, keeping input order inside each (a counting sort).
  const std::uint32_t voxels = table.count();
  std::vector<std::uint32_t> start(voxels + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (voxel_of[i] != ~std::uint32_t{0}) ++start[voxel_of[i] + 1];
  }
  for (std::uint32_t v = 0; v < voxels; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> order(start[voxels]);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    if (voxel_of[i] != ~std::uint32_t{0})
      order[fill[voxel_of[i]]++] = static_cast<std::uint32_t>(i);
  }
  // One point per voxel: centroid, majority label, majority camera.
  out.clear();
  out.positions.reserve(voxels);
  out.labels.reserve(voxels);
  if (!cloud.cameras.empty()) out.cameras.reserve(voxels);
  std::vector<std::int32_t> scratch;
  for (std::uint32_t v = 0; v < voxels; ++v) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    scratch.clear();
    for (std::uint32_t j = start[v]; j < start[v + 1]; ++j) {
      sum += cloud.positions[order[j]].cast<double>();
      scratch.push_back(static_cast<std::int32_t>(cloud.labels[order[j]]));
    }
    out.positions.push_back((sum / static_cast<double>(start[v + 1] - start[v])).cast<float>());
    out.labels.push_back(static_cast<Label>(majority(scratch)));
    if (!cloud.cameras.empty()) {
      scratch.clear();
      for (std::uint32_t j = start[v]; j < start[v + 1]; ++j)
        scratch.push_back(cloud.cameras[order[j]]);
      out.cameras.push_back(majority(scratch));
    }
  }
  st.points_out = out.size();
  if (stats) *stats = st;
  return Status::ok();
} catch (const std::exception& e) {
  return Status::error(std::string("voxel_downsample: ") + e.what());
}

}  // namespace pivot::sim
