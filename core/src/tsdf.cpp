// TSDF volume: reset, projective integration of depth frames, zero-crossing extraction with
// gradient normals, and fusing a sequence of frames.
#include "pivot/tsdf.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace pivot {
namespace {

using logs::Status;

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buffer[200];
  std::snprintf(buffer, sizeof(buffer), f, a, b, c);
  return buffer;
}

bool valid_depth(float d, const TsdfOptions& o) {
  return std::isfinite(d) && d >= o.min_depth && d <= o.max_depth;
}

// Pixel index of a camera-frame point (z > 0), or -1 outside the image.
long pixel_of(const PinholeIntrinsics& k, double x, double y, double z) {
  const double u = std::floor(k.fx * x / z + k.cx), v = std::floor(k.fy * y / z + k.cy);
  if (u < 0 || v < 0 || u >= k.width || v >= k.height) return -1;
  return static_cast<long>(v) * k.width + static_cast<long>(u);
}

}  // namespace

Status check_depth_frame(const DepthFrame& f) {
  const PinholeIntrinsics& k = f.intrinsics;
  if (k.width <= 0 || k.height <= 0)
    return Status::error(fmt("depth image size %.0f x %.0f: must be positive", k.width, k.height));
  if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.fx) || !std::isfinite(k.fy) ||
      !std::isfinite(k.cx) || !std::isfinite(k.cy))
    return Status::error(
        fmt("intrinsics fx %g, fy %g: focal lengths must be positive and finite", k.fx, k.fy));
  const std::size_t expected = static_cast<std::size_t>(k.width) * k.height;
  if (f.depth.size() != expected)
    return Status::error("depth image has " + std::to_string(f.depth.size()) +
                         " pixels but the intrinsics say " + std::to_string(k.width) + " x " +
                         std::to_string(k.height) + " = " + std::to_string(expected));
  if (!f.X_WCam.matrix().allFinite()) return Status::error("camera pose has non-finite entries");
  const Eigen::Matrix3d R = f.X_WCam.linear();
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-6 || R.determinant() < 0)
    return Status::error(fmt("camera pose rotation is not a rotation (|RᵀR − I| = %.2g, det %.3f)",
                             orthogonality, R.determinant()));
  return Status::ok();
}

Status TsdfVolume::reset(const TsdfOptions& o) {
  if (!(o.voxel_size > 0) || !std::isfinite(o.voxel_size))
    return Status::error(fmt("TSDF voxel size %g m: must be positive", o.voxel_size));
  if (!(o.truncation >= 2 * o.voxel_size) || !std::isfinite(o.truncation))
    return Status::error(fmt("TSDF truncation %g m: must be at least 2 voxels (%g m)", o.truncation,
                             2 * o.voxel_size));
  if (!(o.min_depth < o.max_depth)) return Status::error("TSDF min_depth must be below max_depth");
  if (!(o.max_weight >= 1)) return Status::error("TSDF max_weight must be at least 1");
  if (o.bounds_W.isEmpty() || !o.bounds_W.min().allFinite() || !o.bounds_W.max().allFinite())
    return Status::error("TSDF bounds are empty or not finite");
  const Eigen::Vector3d size = o.bounds_W.sizes();
  const Eigen::Vector3d n = (size / o.voxel_size).array().floor() + 1;
  const double total = n.prod();
  if (total > static_cast<double>(o.max_voxels))
    return Status::error(fmt("TSDF volume %.2f x %.2f x %.2f m", size.x(), size.y(), size.z()) +
                         fmt(" needs %.3g voxels (limit %.3g): are the bounds in metres?", total,
                             static_cast<double>(o.max_voxels)));
  options_ = o;
  dims_ = n.cast<int>();
  origin_W_ = o.bounds_W.min();
  const std::size_t count = static_cast<std::size_t>(total);
  tsdf_.assign(count, 1.0f);
  weight_.assign(count, 0.0f);
  diagnostics_ = TsdfDiagnostics{};
  return Status::ok();
}

Status TsdfVolume::integrate(const DepthFrame& f) {
  if (tsdf_.empty()) return Status::error("TSDF volume used before reset()");
  PIVOT_RETURN_IF_ERROR(check_depth_frame(f));
  const TsdfOptions& o = options_;
  std::int64_t invalid = 0;
  for (float d : f.depth) invalid += !valid_depth(d, o);
  const auto pixels = static_cast<std::int64_t>(f.depth.size());
  if (invalid == pixels)
    return Status::error("depth image has no valid returns (" + std::to_string(pixels) +
                         " pixels: 0, NaN, inf or outside the depth range)");
  ++diagnostics_.frames;
  diagnostics_.pixels += pixels;
  diagnostics_.invalid_pixels += invalid;
  // Camera-frame position of each voxel centre, stepped along i from the row's first voxel.
  const Eigen::Isometry3d X_CamW = f.X_WCam.inverse();
  const Eigen::Vector3d step_i = X_CamW.linear().col(0) * o.voxel_size;
  const float inv_trunc = static_cast<float>(1.0 / o.truncation);
  const double z_far = o.max_depth + o.truncation;
  std::int64_t updated = 0;
  for (int k = 0; k < dims_.z(); ++k)
    for (int j = 0; j < dims_.y(); ++j) {
      Eigen::Vector3d p_C = X_CamW * voxel_centre(0, j, k);
      float* t = &tsdf_[index(0, j, k)];
      float* w = &weight_[index(0, j, k)];
      for (int i = 0; i < dims_.x(); ++i, p_C += step_i) {
        if (p_C.z() < o.min_depth || p_C.z() > z_far) continue;
        const long pixel = pixel_of(f.intrinsics, p_C.x(), p_C.y(), p_C.z());
        if (pixel < 0) continue;
        const float d = f.depth[static_cast<std::size_t>(pixel)];
        if (!valid_depth(d, o)) continue;
        const double sdf = d - p_C.z();
        if (sdf < -o.truncation) continue;  // behind the surface: unobserved
        const float value = std::min(1.0f, static_cast<float>(sdf) * inv_trunc);
        // Behind the surface the observation fades out (1 at the surface, 0 at −truncation): an
        // occluded voxel's evidence is weak against another view that sees it as free space.
        const float w_obs = value >= 0 ? 1.0f : 1.0f + value;
        if (w_obs <= 0) continue;
        const float w_old = w[i];
        t[i] = (t[i] * w_old + value * w_obs) / (w_old + w_obs);
        w[i] = std::min(o.max_weight, w_old + w_obs);
        ++updated;
      }
    }
  diagnostics_.voxels_updated += updated;
  return Status::ok();
}

bool TsdfVolume::gradient(int i, int j, int k, Eigen::Vector3f& g) const {
  const Eigen::Vector3i c(i, j, k);
  const float centre = tsdf_[index(i, j, k)];
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector3i lo = c, hi = c;
    --lo(a);
    ++hi(a);
    const bool has_lo = lo(a) >= 0 && weight_[index(lo.x(), lo.y(), lo.z())] > 0;
    const bool has_hi = hi(a) < dims_(a) && weight_[index(hi.x(), hi.y(), hi.z())] > 0;
    const float v_lo = has_lo ? tsdf_[index(lo.x(), lo.y(), lo.z())] : centre;
    const float v_hi = has_hi ? tsdf_[index(hi.x(), hi.y(), hi.z())] : centre;
    if (!has_lo && !has_hi) return false;
    g(a) = (v_hi - v_lo) / static_cast<float>(has_lo && has_hi ? 2 : 1);
  }
  return true;
}

void TsdfVolume::extract(std::vector<Eigen::Vector3f>& points_W,
                         std::vector<Eigen::Vector3f>& normals_W) const {
  points_W.clear();
  normals_W.clear();
  const float w_min = std::max(options_.min_extract_weight, 1e-6f);
  for (int k = 0; k < dims_.z(); ++k)
    for (int j = 0; j < dims_.y(); ++j)
      for (int i = 0; i < dims_.x(); ++i) {
        const std::size_t a = index(i, j, k);
        const float t0 = tsdf_[a];
        if (weight_[a] < w_min || std::abs(t0) >= 1.0f) continue;
        for (int axis = 0; axis < 3; ++axis) {
          Eigen::Vector3i n(i, j, k);
          if (++n(axis) >= dims_(axis)) continue;
          const std::size_t b = index(n.x(), n.y(), n.z());
          const float t1 = tsdf_[b];
          if (weight_[b] < w_min || std::abs(t1) >= 1.0f || (t0 >= 0) == (t1 >= 0)) continue;
          const float s = t0 / (t0 - t1);  // in [0, 1]: signs differ
          Eigen::Vector3d p = voxel_centre(i, j, k);
          p(axis) += s * options_.voxel_size;
          Eigen::Vector3f g0, g1;
          if (!gradient(i, j, k, g0) || !gradient(n.x(), n.y(), n.z(), g1)) continue;
          const Eigen::Vector3f g = (1 - s) * g0 + s * g1;
          if (g.squaredNorm() < 1e-12f) continue;
          points_W.push_back(p.cast<float>());
          normals_W.push_back(g.normalized());
        }
      }
}

Status fuse_depth_frames(std::span<const DepthFrame> frames, const TsdfOptions& options,
                         TsdfVolume& volume, std::vector<Eigen::Vector3f>& points_W,
                         std::vector<Eigen::Vector3f>& normals_W) {
  if (frames.empty()) return Status::error("no depth frames to fuse");
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Status s = check_depth_frame(frames[f]);  // context built only on error
    if (!s.is_ok()) return s.with_context("depth frame " + std::to_string(f));
  }
  TsdfOptions o = options;
  if (o.bounds_W.isEmpty()) {
    // The box around every valid return, grown by the margin.
    for (const DepthFrame& f : frames) {
      const PinholeIntrinsics& k = f.intrinsics;
      for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u) {
          const float d = f.depth[static_cast<std::size_t>(v) * k.width + u];
          if (!valid_depth(d, o)) continue;
          const Eigen::Vector3d p_C((u + 0.5 - k.cx) / k.fx * d, (v + 0.5 - k.cy) / k.fy * d, d);
          o.bounds_W.extend(f.X_WCam * p_C);
        }
    }
    if (o.bounds_W.isEmpty()) return Status::error("no depth frame has a valid return");
    o.bounds_W.min().array() -= o.bounds_margin;
    o.bounds_W.max().array() += o.bounds_margin;
  }
  PIVOT_RETURN_IF_ERROR(volume.reset(o));
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const Status s = volume.integrate(frames[f]);  // context built only on error
    if (!s.is_ok()) return s.with_context("depth frame " + std::to_string(f));
  }
  volume.extract(points_W, normals_W);
  if (points_W.empty()) return Status::error("fused volume has no surface (no zero crossings)");
  return Status::ok();
}

}  // namespace pivot
