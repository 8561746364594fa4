// Tests of TSDF fusion against an analytic scene: a floor plane, a floating sphere and a box on the
// floor, rendered into depth images by ray casting written here (not the simulator's cameras).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "pivot/tsdf.hpp"

namespace pivot {
namespace {

const Eigen::Vector3d kSphereCentre(0.0, 0.0, 0.08);
constexpr double kSphereRadius = 0.05;
const Eigen::Vector3d kBoxCentre(0.13, 0.0, 0.04), kBoxHalf(0.03, 0.045, 0.04);

// Distance from p to the analytic scene surface (floor z = 0, sphere, box).
double scene_distance(const Eigen::Vector3d& p) {
  const double floor = std::abs(p.z());
  const double sphere = std::abs((p - kSphereCentre).norm() - kSphereRadius);
  const Eigen::Vector3d q = (p - kBoxCentre).cwiseAbs() - kBoxHalf;
  const double box = std::abs(q.maxCoeff() > 0 ? q.cwiseMax(0.0).norm() : q.maxCoeff());
  return std::min({floor, sphere, box});
}

// Outward surface normal of the nearest analytic surface.
Eigen::Vector3d scene_normal(const Eigen::Vector3d& p) {
  const double floor = std::abs(p.z());
  const double sphere = std::abs((p - kSphereCentre).norm() - kSphereRadius);
  const Eigen::Vector3d d = p - kBoxCentre, q = d.cwiseAbs() - kBoxHalf;
  const double box = std::abs(q.maxCoeff() > 0 ? q.cwiseMax(0.0).norm() : q.maxCoeff());
  if (floor <= sphere && floor <= box) return Eigen::Vector3d::UnitZ();
  if (sphere <= box) return (p - kSphereCentre).normalized();
  Eigen::Index axis = 0;
  q.maxCoeff(&axis);
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n(axis) = d(axis) > 0 ? 1 : -1;
  return n;
}

// Ray (origin o, unit direction d) against the scene: smallest positive distance, or INFINITY.
double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = INFINITY;
  if (d.z() < 0) best = -o.z() / d.z();
  const Eigen::Vector3d oc = o - kSphereCentre;
  const double b = oc.dot(d), c = oc.squaredNorm() - kSphereRadius * kSphereRadius;
  if (b * b - c >= 0) {
    const double t = -b - std::sqrt(b * b - c);
    if (t > 0) best = std::min(best, t);
  }
  double t_lo = -INFINITY, t_hi = INFINITY;  // slabs
  for (int k = 0; k < 3; ++k) {
    const double lo = (kBoxCentre(k) - kBoxHalf(k) - o(k)) / d(k);
    const double hi = (kBoxCentre(k) + kBoxHalf(k) - o(k)) / d(k);
    t_lo = std::max(t_lo, std::min(lo, hi));
    t_hi = std::min(t_hi, std::max(lo, hi));
  }
  if (t_lo <= t_hi && t_lo > 0) best = std::min(best, t_lo);
  return best;
}

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                                      // image down
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

PinholeIntrinsics intrinsics() { return PinholeIntrinsics{200, 150, 170.0, 170.0, 100.0, 75.0}; }

// Depth image (z in the camera frame) of the scene from X_WCam, with Gaussian axial noise.
std::vector<float> render(const Eigen::Isometry3d& X_WCam, double sigma, std::mt19937& rng) {
  const PinholeIntrinsics k = intrinsics();
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<float> depth(static_cast<std::size_t>(k.width * k.height), 0.0f);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d ray_C((u + 0.5 - k.cx) / k.fx, (v + 0.5 - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d d_W = X_WCam.linear() * ray_C;
      const double t = cast(X_WCam.translation(), d_W.normalized());
      if (!std::isfinite(t)) continue;
      const double z = t / d_W.norm();  // the ray has z = 1 in the camera frame
      depth[static_cast<std::size_t>(v * k.width + u)] =
          static_cast<float>(z + (sigma > 0 ? sigma * noise(rng) : 0.0));
    }
  return depth;
}

// Camera poses on an arc in front of and above the scene, like a wrist camera moved around it.
std::vector<Eigen::Isometry3d> arc_poses(int n) {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    const double a = -1.9 + 1.2 * (n == 1 ? 0.5 : static_cast<double>(i) / (n - 1));
    const Eigen::Vector3d eye(0.45 * std::cos(a), 0.45 * std::sin(a), 0.32);
    poses.push_back(look_at(eye, Eigen::Vector3d(0.06, 0.0, 0.04)));
  }
  return poses;
}

// The nearest point and outward normal on each analytic surface: floor, sphere, box.
struct SurfacePoint {
  Eigen::Vector3d q, n;
  double distance;
};
std::array<SurfacePoint, 3> surface_points(const Eigen::Vector3d& p) {
  std::array<SurfacePoint, 3> out;
  out[0] = {{p.x(), p.y(), 0.0}, Eigen::Vector3d::UnitZ(), std::abs(p.z())};
  const Eigen::Vector3d r = (p - kSphereCentre).normalized();
  out[1] = {kSphereCentre + kSphereRadius * r, r,
            std::abs((p - kSphereCentre).norm() - kSphereRadius)};
  const Eigen::Vector3d d = p - kBoxCentre, e = d.cwiseAbs() - kBoxHalf;
  Eigen::Vector3d local = d.cwiseMax(-kBoxHalf).cwiseMin(kBoxHalf);
  Eigen::Index axis = 0;
  (e.maxCoeff() <= 0 ? e : (local - d).cwiseAbs().eval()).maxCoeff(&axis);
  if (e.maxCoeff() <= 0) local(axis) = d(axis) > 0 ? kBoxHalf(axis) : -kBoxHalf(axis);
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n(axis) = d(axis) > 0 ? 1 : -1;
  out[2] = {kBoxCentre + local, n, (kBoxCentre + local - p).norm()};
  return out;
}

// Whether every analytic surface within `reach` of p is, at its point nearest p, facing one of the
// cameras with nothing in between (a point near an unseen face is not counted as seen).
bool surface_seen(const Eigen::Vector3d& p, const std::vector<Eigen::Isometry3d>& poses,
                  double reach = 0.016) {
  for (const SurfacePoint& s : surface_points(p)) {
    if (s.distance > reach) continue;
    bool seen = false;
    for (const Eigen::Isometry3d& X : poses) {
      const Eigen::Vector3d to = s.q - X.translation();
      if (s.n.dot(-to) <= 0.05 * to.norm()) continue;  // back-facing or grazing
      seen |= cast(X.translation(), to.normalized()) > to.norm() - 0.002;
    }
    if (!seen) return false;
  }
  return true;
}

TsdfOptions volume_options() {
  TsdfOptions o;
  o.voxel_size = 0.004;
  o.truncation = 0.016;
  o.bounds_W =
      Eigen::AlignedBox3d(Eigen::Vector3d(-0.12, -0.12, -0.03), Eigen::Vector3d(0.22, 0.12, 0.16));
  return o;
}

struct Fused {
  std::vector<std::vector<float>> images;
  std::vector<DepthFrame> frames;
  std::vector<Eigen::Vector3f> points, normals;
};

// Renders `poses` (each `repeats` times with fresh noise) and fuses them.
void fuse(const std::vector<Eigen::Isometry3d>& poses, int repeats, double sigma, unsigned seed,
          TsdfVolume& volume, Fused& out) {
  std::mt19937 rng(seed);
  for (int r = 0; r < repeats; ++r)
    for (const Eigen::Isometry3d& X : poses) out.images.push_back(render(X, sigma, rng));
  std::size_t k = 0;
  for (int r = 0; r < repeats; ++r)
    for (const Eigen::Isometry3d& X : poses)
      out.frames.push_back(DepthFrame{intrinsics(), out.images[k++], X});
  const logs::Status s =
      fuse_depth_frames(out.frames, volume_options(), volume, out.points, out.normals);
  ASSERT_TRUE(s.is_ok()) << s.message();
}

// Rms distance to the analytic surface over the points on surfaces the cameras saw.
double rms_distance(const std::vector<Eigen::Vector3f>& points,
                    const std::vector<Eigen::Isometry3d>& poses) {
  double ss = 0;
  int n = 0;
  for (const Eigen::Vector3f& p : points) {
    if (!surface_seen(p.cast<double>(), poses)) continue;
    ss += std::pow(scene_distance(p.cast<double>()), 2);
    ++n;
  }
  return std::sqrt(ss / n);
}

TEST(Tsdf, ExactViewsGiveSurfaceWithinAVoxel) {
  TsdfVolume volume;
  Fused f;
  const std::vector<Eigen::Isometry3d> poses = arc_poses(8);
  fuse(poses, 1, 0.0, 1, volume, f);
  ASSERT_GT(f.points.size(), 5000u);
  const double voxel = volume_options().voxel_size;
  int seen = 0, within = 0, normals_ok = 0, near_sphere = 0;
  double worst_unseen = 0;
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    const Eigen::Vector3d p = f.points[i].cast<double>();
    near_sphere += std::abs((p - kSphereCentre).norm() - kSphereRadius) < voxel;
    if (!surface_seen(p, poses)) {  // e.g. the box's back face: only bounded by the truncation
      worst_unseen = std::max(worst_unseen, scene_distance(p));
      continue;
    }
    ++seen;
    within += scene_distance(p) <= voxel;
    normals_ok += f.normals[i].cast<double>().dot(scene_normal(p)) > std::cos(25 * M_PI / 180);
  }
  EXPECT_EQ(within, seen) << "seen-surface points farther than a voxel";
  EXPECT_GT(seen, 0.95 * static_cast<double>(f.points.size()));
  EXPECT_GT(normals_ok, 0.95 * seen);
  EXPECT_LT(worst_unseen, volume_options().truncation);
  // The sphere's visible half is there: its points fit the true centre and radius to 1 mm.
  std::vector<Eigen::Vector3d> s;
  for (const Eigen::Vector3f& p : f.points)
    if ((p.cast<double>() - kSphereCentre).norm() < kSphereRadius + 0.01 && p.z() > 0.01)
      s.push_back(p.cast<double>());
  ASSERT_GT(s.size(), 500u);
  Eigen::MatrixXd A(s.size(), 4);
  Eigen::VectorXd b(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    A.row(static_cast<Eigen::Index>(i)) << 2 * s[i].transpose(), 1.0;
    b(static_cast<Eigen::Index>(i)) = s[i].squaredNorm();
  }
  const Eigen::Vector4d x = A.colPivHouseholderQr().solve(b);
  const Eigen::Vector3d c = x.head<3>();
  const double r = std::sqrt(x(3) + c.squaredNorm());
  EXPECT_LT((c - kSphereCentre).norm(), 0.001);
  EXPECT_NEAR(r, kSphereRadius, 0.001);
  EXPECT_GT(near_sphere, 500);
  // Every frame was counted; the volume saw them.
  EXPECT_EQ(volume.diagnostics().frames, 8);
  EXPECT_GT(volume.diagnostics().voxels_updated, 0);
}

TEST(Tsdf, NoiseAveragesDownWithMoreViews) {
  const std::vector<Eigen::Isometry3d> poses = arc_poses(4);
  constexpr double kSigma = 0.003;
  TsdfVolume one, many;
  Fused f1, f16;
  fuse({poses[1]}, 1, kSigma, 7, one, f1);
  fuse(poses, 4, kSigma, 8, many, f16);
  const double rms1 = rms_distance(f1.points, {poses[1]}), rms16 = rms_distance(f16.points, poses);
  // 16 observations shrink σ by about 4; the voxel discretisation leaves a floor.
  EXPECT_LT(rms16, 0.5 * rms1) << "rms 1 view " << rms1 << ", 16 views " << rms16;
  EXPECT_LT(rms16, 0.0015);
}

TEST(Tsdf, InvalidPixelsAreCountedAndSkipped) {
  TsdfVolume volume;
  ASSERT_TRUE(volume.reset(volume_options()).is_ok());
  std::mt19937 rng(3);
  const Eigen::Isometry3d X = arc_poses(1)[0];
  std::vector<float> depth = render(X, 0.0, rng);
  const auto misses = std::count(depth.begin(), depth.end(), 0.0f);
  for (std::size_t i = 0; i < depth.size(); i += 7) depth[i] = i % 2 ? NAN : INFINITY;
  const auto poisoned =
      std::count_if(depth.begin(), depth.end(), [](float d) { return !std::isfinite(d); });
  ASSERT_TRUE(volume.integrate(DepthFrame{intrinsics(), depth, X}).is_ok());
  // Zeros that were poisoned are counted once.
  std::int64_t zeros = 0;
  for (float d : depth) zeros += d == 0.0f;
  EXPECT_EQ(volume.diagnostics().invalid_pixels, poisoned + zeros);
  EXPECT_LE(zeros, misses);
  std::vector<Eigen::Vector3f> points, normals;
  volume.extract(points, normals);
  ASSERT_GT(points.size(), 1000u);
  for (const Eigen::Vector3f& p : points)
    ASSERT_LE(scene_distance(p.cast<double>()), volume_options().voxel_size);
}

TEST(Tsdf, BadInputGivesClearErrors) {
  TsdfVolume volume;
  std::vector<float> depth(static_cast<std::size_t>(200 * 150), 0.5f);
  const Eigen::Isometry3d X = arc_poses(1)[0];
  const auto message = [](const logs::Status& s) { return s.is_ok() ? "ok" : s.message(); };
  EXPECT_EQ(message(volume.integrate(DepthFrame{intrinsics(), depth, X})),
            "TSDF volume used before reset()");
  TsdfOptions o = volume_options();
  o.voxel_size = 0;
  EXPECT_EQ(message(volume.reset(o)), "TSDF voxel size 0 m: must be positive");
  o = volume_options();
  o.truncation = 0.005;
  EXPECT_EQ(message(volume.reset(o)),
            "TSDF truncation 0.005 m: must be at least 2 voxels (0.008 m)");
  o = volume_options();
  o.bounds_W =
      Eigen::AlignedBox3d(Eigen::Vector3d(-120, -120, -30), Eigen::Vector3d(220, 120, 160));
  EXPECT_NE(message(volume.reset(o)).find("are the bounds in metres?"), std::string::npos);
  EXPECT_EQ(message(volume.reset(TsdfOptions{})), "TSDF bounds are empty or not finite");
  ASSERT_TRUE(volume.reset(volume_options()).is_ok());

  EXPECT_EQ(message(volume.integrate(DepthFrame{intrinsics(), {}, X})),
            "depth image has 0 pixels but the intrinsics say 200 x 150 = 30000");
  std::vector<float> small(100, 0.5f);
  EXPECT_EQ(message(volume.integrate(DepthFrame{intrinsics(), small, X})),
            "depth image has 100 pixels but the intrinsics say 200 x 150 = 30000");
  std::vector<float> nan(depth.size(), NAN);
  EXPECT_EQ(message(volume.integrate(DepthFrame{intrinsics(), nan, X})),
            "depth image has no valid returns (30000 pixels: 0, NaN, inf or outside the depth "
            "range)");
  PinholeIntrinsics k = intrinsics();
  k.fx = 0;
  EXPECT_EQ(message(volume.integrate(DepthFrame{k, depth, X})),
            "intrinsics fx 0, fy 170: focal lengths must be positive and finite");
  Eigen::Isometry3d scaled = X;
  scaled.linear() *= 1.01;
  EXPECT_NE(message(volume.integrate(DepthFrame{intrinsics(), depth, scaled}))
                .find("camera pose rotation is not a rotation"),
            std::string::npos);
  Eigen::Isometry3d mirrored = X;
  mirrored.linear().col(0) *= -1;
  EXPECT_NE(message(volume.integrate(DepthFrame{intrinsics(), depth, mirrored})).find("det -1"),
            std::string::npos);
  Eigen::Isometry3d nan_pose = X;
  nan_pose.translation().x() = NAN;
  EXPECT_EQ(message(volume.integrate(DepthFrame{intrinsics(), depth, nan_pose})),
            "camera pose has non-finite entries");
  EXPECT_EQ(volume.diagnostics().frames, 0);  // nothing was integrated

  std::vector<Eigen::Vector3f> points, normals;
  EXPECT_EQ(message(fuse_depth_frames({}, volume_options(), volume, points, normals)),
            "no depth frames to fuse");
  const std::vector<DepthFrame> frames = {DepthFrame{intrinsics(), depth, X},
                                          DepthFrame{intrinsics(), small, X}};
  EXPECT_EQ(message(fuse_depth_frames(frames, volume_options(), volume, points, normals)),
            "depth frame 1: depth image has 100 pixels but the intrinsics say 200 x 150 = 30000");
}

TEST(Tsdf, BoundsFromTheFramesWhenNotGiven) {
  std::mt19937 rng(5);
  const std::vector<Eigen::Isometry3d> poses = arc_poses(3);
  std::vector<std::vector<float>> images;
  std::vector<DepthFrame> frames;
  for (const auto& X : poses) images.push_back(render(X, 0.0, rng));
  for (std::size_t i = 0; i < poses.size(); ++i)
    frames.push_back(DepthFrame{intrinsics(), images[i], poses[i]});
  TsdfOptions o = volume_options();
  o.bounds_W.setEmpty();
  o.voxel_size = 0.006;
  o.truncation = 0.02;
  o.max_depth = 0.8;  // the floor runs to the horizon
  TsdfVolume volume;
  std::vector<Eigen::Vector3f> points, normals;
  const logs::Status s = fuse_depth_frames(frames, o, volume, points, normals);
  ASSERT_TRUE(s.is_ok()) << s.message();
  // The volume covers what the cameras saw (the floor reaches beyond the objects).
  EXPECT_LT(volume.voxel_centre(0, 0, 0).z(), -0.01);
  ASSERT_GT(points.size(), 1000u);
  int seen = 0, within = 0;
  for (const Eigen::Vector3f& p : points) {
    if (!surface_seen(p.cast<double>(), poses, o.truncation)) continue;
    ++seen;
    within += scene_distance(p.cast<double>()) <= o.voxel_size;
  }
  EXPECT_EQ(within, seen);
  EXPECT_GT(seen, 0.95 * static_cast<double>(points.size()));
}

}  // namespace
}  // namespace pivot
