// Depth cameras against analytic truth: planes and boxes with known depth, silhouettes without
// holes, labels, moving bodies, the noise model's statistics against its formula, determinism
// across threads and ray paths, allocation-free rendering, and error messages for bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>

#include "pivot/sim/depth_camera.hpp"
#include "sim/sim_test_util.hpp"

namespace {
std::atomic<bool> g_count_allocations{false};
std::atomic<long> g_allocations{0};
}  // namespace

// Counts heap allocations while g_count_allocations is set (the allocation-free test).
void* operator new(std::size_t n) {
  if (g_count_allocations.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// Not inlined, so the compiler does not pair the malloc above with the new-expressions it sees.
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace pivot::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

// A narrow camera (2.9° field of view) so incidence barely varies across the image.
CameraIntrinsics narrow(int side = 200) {
  CameraIntrinsics k;
  k.width = k.height = side;
  k.fx = k.fy = 4000;
  k.cx = k.cy = side / 2.0;
  return k;
}

Camera camera_at(const Isometry3d& X_WCam, const CameraIntrinsics& k,
                 const std::string& name = "cam") {
  return Camera{name, k, X_WCam};
}

// A thin 4 m × 4 m slab whose front face passes through p0 with outward normal n.
Body plane_body(const Vector3d& p0, const Vector3d& n, Label label = Label::kShelfWall) {
  const double h = 0.005;
  Body b;
  b.name = "plane";
  b.label = label;
  b.mesh = make_box_mesh({4, 4, 2 * h});
  b.X_WB.linear() =
      Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), n.normalized()).toRotationMatrix();
  b.X_WB.translation() = p0 - b.X_WB.linear() * Vector3d(0, 0, h);
  return b;
}

using testing::box_body;
using testing::translation;

// Analytic depth (camera-frame z) at pixel (u, v) of the plane {p : n·p = n·p0}, all in W, for a
// camera at X_WCam.
double plane_depth(const Camera& cam, const Vector3d& p0_W, const Vector3d& n_W, int u, int v) {
  const Vector3d r_W = cam.X_WCam.linear() * pixel_ray(cam.intrinsics, u + 0.5, v + 0.5);
  return n_W.dot(p0_W - cam.X_WCam.translation()) / n_W.dot(r_W);
}

// |cos θ| between pixel (u, v)'s ray and normal n_W.
double plane_cos(const Camera& cam, const Vector3d& n_W, int u, int v) {
  const Vector3d r_W = cam.X_WCam.linear() * pixel_ray(cam.intrinsics, u + 0.5, v + 0.5);
  return std::abs(n_W.normalized().dot(r_W.normalized()));
}

DepthScene make_scene(const std::vector<Body>& statics, const std::vector<Body>& dynamics = {}) {
  DepthScene scene;
  EXPECT_TRUE(scene.init().is_ok());
  for (const Body& b : statics) EXPECT_TRUE(scene.add_static(b).is_ok());
  for (const Body& b : dynamics) EXPECT_TRUE(scene.add_dynamic(b).is_ok());
  EXPECT_TRUE(scene.commit().is_ok());
  return scene;
}

DepthImage render(const DepthScene& scene, const Camera& cam, const DepthNoise& noise,
                  unsigned seed = 1) {
  std::mt19937 rng(seed);
  DepthImage img;
  const Status st = render_depth(scene, cam, noise, rng, img);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return img;
}

TEST(DepthCamera, PlaneFacingCameraMatchesAnalyticDepth) {
  const Camera cam = camera_at(Isometry3d::Identity(), CameraIntrinsics::d415(160, 120));
  const Vector3d p0(0, 0, 0.7), n(0, 0, -1);
  const DepthScene scene = make_scene({plane_body(p0, n)});
  const DepthImage img = render(scene, cam, DepthNoise::off());
  ASSERT_EQ(img.width, 160);
  ASSERT_EQ(img.height, 120);
  for (const auto& [u, v] :
       std::vector<std::pair<int, int>>{{0, 0}, {80, 60}, {159, 119}, {17, 101}, {140, 3}}) {
    EXPECT_NEAR(img.depth_at(u, v), 0.7, 1e-5) << u << "," << v;
    EXPECT_EQ(img.label_at(u, v), Label::kShelfWall);
  }
}

// A plane tilted by 35° about two axes, as a static and as a dynamic (instanced) body.
TEST(DepthCamera, TiltedPlaneMatchesAnalyticDepth) {
  const Camera cam =
      camera_at(look_at({0.1, -0.2, 0.05}, {0.3, 0.5, 0.2}), CameraIntrinsics::d415(160, 120));
  const Vector3d p0(0.3, 0.5, 0.2);
  const Vector3d n = (cam.X_WCam.translation() - p0).normalized() + Vector3d(0.4, 0, 0.5);
  for (const bool dynamic : {false, true}) {
    const DepthScene scene =
        dynamic ? make_scene({}, {plane_body(p0, n)}) : make_scene({plane_body(p0, n)});
    const DepthImage img = render(scene, cam, DepthNoise::off());
    for (int v = 0; v < img.height; v += 7) {
      for (int u = 0; u < img.width; u += 9) {
        EXPECT_NEAR(img.depth_at(u, v), plane_depth(cam, p0, n, u, v), 1e-5)
            << u << "," << v << " dynamic " << dynamic;
      }
    }
  }
}

TEST(DepthCamera, BoxFaceMatchesAnalyticDepth) {
  const Camera cam = camera_at(Isometry3d::Identity(), CameraIntrinsics::d415(160, 120));
  const DepthScene scene = make_scene(
      {}, {box_body("box", {0.2, 0.1, 0.3}, translation(0.02, -0.01, 0.65), Label::kObject)});
  const DepthImage img = render(scene, cam, DepthNoise::off());
  // Pixels whose centre ray meets the face z = 0.5 inside its extent (x in [-0.08, 0.12], y in
  // [-0.06, 0.04]).
  int checked = 0;
  for (int v = 0; v < img.height; ++v) {
    for (int u = 0; u < img.width; ++u) {
      const Vector3d p = pixel_ray(cam.intrinsics, u + 0.5, v + 0.5) * 0.5;
      const bool inside = p.x() > -0.075 && p.x() < 0.115 && p.y() > -0.055 && p.y() < 0.035;
      const bool outside = p.x() < -0.085 || p.x() > 0.125 || p.y() < -0.065 || p.y() > 0.045;
      if (inside) {
        EXPECT_NEAR(img.depth_at(u, v), 0.5, 1e-5);
        EXPECT_EQ(img.label_at(u, v), Label::kObject);
        ++checked;
      } else if (outside) {
        EXPECT_EQ(img.depth_at(u, v), 0.0f);
        EXPECT_EQ(img.label_at(u, v), Label::kBackground);
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

// Convex hull (counter-clockwise) of 2-D points, Andrew's monotone chain.
std::vector<Vector2d> convex_hull(std::vector<Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Vector2d& a, const Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  const auto cross = [](const Vector2d& o, const Vector2d& a, const Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// Signed distance (pixels) of q inside a counter-clockwise convex polygon: > 0 inside.
double inside_distance(const std::vector<Vector2d>& hull, const Vector2d& q) {
  double d = 1e300;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vector2d a = hull[i], b = hull[(i + 1) % hull.size()], e = (b - a).normalized();
    d = std::min(d, e.x() * (q - a).y() - e.y() * (q - a).x());
  }
  return d;
}

TEST(DepthCamera, NoHolesAlongBoxEdges) {
  const CameraIntrinsics k = CameraIntrinsics::d415(320, 240);
  const Camera cam = camera_at(look_at({0.35, -0.45, 0.4}, {0, 0, 0}), k);
  Isometry3d X_WB = Isometry3d::Identity();
  X_WB.linear() =
      (Eigen::AngleAxisd(0.5, Vector3d::UnitZ()) * Eigen::AngleAxisd(0.3, Vector3d::UnitX()))
          .toRotationMatrix();
  const Vector3d size(0.09, 0.18, 0.045);
  const DepthScene scene = make_scene({}, {box_body("object", size, X_WB, Label::kObject)});
  const DepthImage img = render(scene, cam, DepthNoise::off());
  std::vector<Vector2d> corners;
  for (int i = 0; i < 8; ++i) {
    const Vector3d c((i & 1 ? 0.5 : -0.5) * size.x(), (i & 2 ? 0.5 : -0.5) * size.y(),
                     (i & 4 ? 0.5 : -0.5) * size.z());
    corners.push_back(project(k, cam.X_WCam.inverse() * (X_WB * c)));
  }
  const std::vector<Vector2d> hull = convex_hull(corners);
  int inside = 0, holes = 0, leaks = 0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const double d = inside_distance(hull, {u + 0.5, v + 0.5});
      const bool hit = img.label_at(u, v) == Label::kObject && img.depth_at(u, v) > 0;
      if (d >= 1.0) {
        ++inside;
        holes += hit ? 0 : 1;
      } else if (d <= -1.0) {
        leaks += hit ? 1 : 0;
      }
    }
  }
  EXPECT_GT(inside, 2000);
  EXPECT_EQ(holes, 0);
  EXPECT_EQ(leaks, 0);
}

TEST(DepthCamera, LabelsOfObjectShelfAndBackground) {
  const Body floor =
      box_body("floor", {0.5, 0.3, 0.02}, translation(0, 0.15, -0.01), Label::kShelfBottom);
  const Body wall =
      box_body("wall", {0.5, 0.02, 0.3}, translation(0, 0.31, 0.15), Label::kShelfWall);
  const Body object =
      box_body("object", {0.1, 0.1, 0.05}, translation(0, 0.15, 0.025), Label::kObject);
  const DepthScene scene = make_scene({floor, wall}, {object});
  const CameraIntrinsics k = CameraIntrinsics::d415(160, 120);
  const Camera cam = camera_at(look_at({0, -0.4, 0.2}, {0, 0.15, 0.15}), k);
  const DepthImage img = render(scene, cam, DepthNoise::off());
  const auto pixel_of = [&](const Vector3d& p_W) {
    const Vector2d px = project(k, cam.X_WCam.inverse() * p_W);
    return std::pair<int, int>(static_cast<int>(px.x()), static_cast<int>(px.y()));
  };
  const auto check = [&](const Vector3d& p_W, Label want) {
    const auto [u, v] = pixel_of(p_W);
    ASSERT_TRUE(u >= 0 && u < k.width && v >= 0 && v < k.height);
    EXPECT_EQ(img.label_at(u, v), want) << p_W.transpose();
    EXPECT_NEAR(img.depth_at(u, v), (cam.X_WCam.inverse() * p_W).z(), 0.01);
  };
  check({0, 0.15, 0.05}, Label::kObject);
  check({0.18, 0.25, 0.0}, Label::kShelfBottom);
  check({-0.2, 0.3, 0.2}, Label::kShelfWall);
  EXPECT_EQ(img.label_at(80, 1), Label::kBackground);
  EXPECT_EQ(img.depth_at(80, 1), 0.0f);
}

TEST(DepthCamera, SetPoseMovesObjectAndLeavesStaticGeometry) {
  const Camera cam = camera_at(Isometry3d::Identity(), CameraIntrinsics::d415(160, 120));
  DepthScene scene;
  ASSERT_TRUE(scene.init().is_ok());
  ASSERT_TRUE(scene.add_static(plane_body({0, 0, 1.0}, {0, 0, -1})).is_ok());
  BodyId id = -1;
  ASSERT_TRUE(
      scene
          .add_dynamic(box_body("object", {0.1, 0.1, 0.1}, translation(0, 0, 0.6), Label::kObject),
                       &id)
          .is_ok());
  EXPECT_EQ(id, 1);
  ASSERT_TRUE(scene.commit().is_ok());
  const DepthImage before = render(scene, cam, DepthNoise::off());
  const auto centre_pixel = [&](double x, double z) {
    const Vector2d px = project(cam.intrinsics, {x, 0, z});
    return std::pair<int, int>(static_cast<int>(px.x()), static_cast<int>(px.y()));
  };
  const auto [u0, v0] = centre_pixel(0, 0.55);
  EXPECT_NEAR(before.depth_at(u0, v0), 0.55, 1e-5);

  ASSERT_TRUE(scene.set_pose(id, translation(0.08, 0, 0.5)).is_ok());
  EXPECT_FALSE(scene.committed());
  std::mt19937 rng(1);
  DepthImage scratch;
  EXPECT_EQ(render_depth(scene, cam, DepthNoise::off(), rng, scratch).message(),
            "render_depth: the scene has uncommitted changes; call commit()");
  ASSERT_TRUE(scene.commit().is_ok());
  const DepthImage after = render(scene, cam, DepthNoise::off());
  const auto [u1, v1] = centre_pixel(0.08, 0.45);
  EXPECT_NEAR(after.depth_at(u1, v1), 0.45, 1e-5);
  EXPECT_EQ(after.label_at(u1, v1), Label::kObject);
  EXPECT_EQ(scene.static_builds(), 1);
  // Pixels the object covers in neither frame see the static plane exactly as before.
  int same = 0;
  for (int v = 0; v < cam.intrinsics.height; ++v) {
    for (int u = 0; u < cam.intrinsics.width; ++u) {
      if (before.label_at(u, v) == Label::kShelfWall && after.label_at(u, v) == Label::kShelfWall) {
        EXPECT_EQ(before.depth_at(u, v), after.depth_at(u, v));
        ++same;
      }
    }
  }
  EXPECT_GT(same, 10000);
  // The old centre now sees the wall at 1 m.
  EXPECT_NEAR(after.depth_at(u0 - 10, v0), 1.0, 1e-5);
}

// Mean and standard deviation of the depth errors divided by the formula's sigma per pixel.
struct Standardised {
  double mean = 0, std = 0;
  int n = 0;
};

template <class Sigma>
Standardised standardise(const DepthImage& img, const Camera& cam, const Vector3d& p0,
                         const Vector3d& n, Sigma sigma) {
  double s = 0, s2 = 0;
  int count = 0;
  for (int v = 0; v < img.height; ++v) {
    for (int u = 0; u < img.width; ++u) {
      if (img.depth_at(u, v) == 0) continue;
      const double z = plane_depth(cam, p0, n, u, v);
      const double r = (img.depth_at(u, v) - z) / sigma(u, v, z);
      s += r;
      s2 += r * r;
      ++count;
    }
  }
  const double mean = s / count;
  return {mean, std::sqrt(s2 / count - mean * mean), count};
}

DepthNoise axial_only() {
  DepthNoise noise;
  noise.lateral_px = 0;
  noise.edge_dropout = 0;
  noise.depth_unit = 0;
  return noise;
}

// 200 × 200 pixels of a plane at 0.5 m and 1 m (facing the camera), and at 60° and 80° incidence
// (the latter clipped by grazing_max_factor), the plane a dynamic body so the normal is rotated.
TEST(DepthNoiseModel, AxialNoiseMatchesFormula) {
  const Camera cam = camera_at(Isometry3d::Identity(), narrow());
  const DepthNoise noise = axial_only();
  struct Case {
    double distance, incidence_deg;
  };
  for (const Case c : {Case{0.5, 0}, Case{1.0, 0}, Case{0.7, 60}, Case{0.7, 80}}) {
    const double a = c.incidence_deg * M_PI / 180;
    const Vector3d p0(0, 0, c.distance), n(std::sin(a), 0, -std::cos(a));
    const DepthScene scene = make_scene({}, {plane_body(p0, n)});
    const DepthImage img = render(scene, cam, noise, 7);
    const auto sigma = [&](int u, int v, double z) {
      return (noise.axial_a + noise.axial_b * z * z) *
             std::min(1 / plane_cos(cam, n, u, v), noise.grazing_max_factor);
    };
    const Standardised s = standardise(img, cam, p0, n, sigma);
    EXPECT_EQ(s.n, 200 * 200);
    EXPECT_NEAR(s.mean, 0.0, 0.02) << c.distance << " m at " << c.incidence_deg << "°";
    EXPECT_NEAR(s.std, 1.0, 0.03) << c.distance << " m at " << c.incidence_deg << "°";
  }
  // The raw numbers at 1 m facing the camera: sigma = a + b = 2.0 mm.
  const DepthScene scene = make_scene({plane_body({0, 0, 1.0}, {0, 0, -1})});
  const DepthImage img = render(scene, cam, noise, 3);
  double sum = 0, sum2 = 0;
  for (const float z : img.depth) {
    sum += z - 1.0;
    sum2 += (z - 1.0) * (z - 1.0);
  }
  const double mean = sum / img.depth.size();
  EXPECT_NEAR(mean, 0.0, 0.00004);
  EXPECT_NEAR(std::sqrt(sum2 / img.depth.size() - mean * mean), 0.0020, 0.00006);
}

// Lateral jitter on a plane at 60°: the depth error is the depth gradient times the jitter.
TEST(DepthNoiseModel, LateralNoiseMatchesFormula) {
  const Camera cam = camera_at(Isometry3d::Identity(), narrow());
  DepthNoise noise = axial_only();
  noise.axial_a = noise.axial_b = 0;
  noise.lateral_px = 0.5;
  const double a = 60 * M_PI / 180;
  const Vector3d p0(0, 0, 0.7), n(std::sin(a), 0.2, -std::cos(a));
  const DepthScene scene = make_scene({plane_body(p0, n)});
  const DepthImage img = render(scene, cam, noise, 11);
  const auto sigma = [&](int u, int v, double) {
    const Vector3d r = cam.X_WCam.linear() * pixel_ray(cam.intrinsics, u + 0.5, v + 0.5);
    const double c = n.dot(p0), nr = n.dot(r);
    // z = c / (n · r(px, py)): dz/dpx = -c n_x / (fx (n·r)²), likewise for py.
    const double gx = -c * n.x() / (cam.intrinsics.fx * nr * nr),
                 gy = -c * n.y() / (cam.intrinsics.fy * nr * nr);
    return noise.lateral_px * std::hypot(gx, gy);
  };
  const Standardised s = standardise(img, cam, p0, n, sigma);
  EXPECT_NEAR(s.mean, 0.0, 0.02);
  EXPECT_NEAR(s.std, 1.0, 0.03);
}

TEST(DepthNoiseModel, QuantisationToDepthUnit) {
  const Camera cam = camera_at(Isometry3d::Identity(), narrow(100));
  const DepthScene scene = make_scene({plane_body({0, 0, 0.5}, {0, 0, -1})});
  DepthNoise noise = axial_only();
  noise.depth_unit = 0.001;
  const DepthImage img = render(scene, cam, noise);
  std::vector<long> counts;
  for (const float z : img.depth) {
    const double q = z / 0.001;
    EXPECT_NEAR(q, std::round(q), 1e-3);
    counts.push_back(std::lround(q));
  }
  std::sort(counts.begin(), counts.end());
  counts.erase(std::unique(counts.begin(), counts.end()), counts.end());
  EXPECT_GE(counts.size(), 4u);  // sigma 0.875 mm spreads over several steps
  EXPECT_LE(counts.size(), 12u);
  noise.depth_unit = 0.01;  // a coarse unit: everything rounds to 0.50
  const DepthImage coarse = render(scene, cam, noise);
  for (const float z : coarse.depth) EXPECT_NEAR(z, 0.50, 1e-6);
}

TEST(DepthNoiseModel, EdgeDropoutAtDepthDiscontinuities) {
  const Camera cam = camera_at(Isometry3d::Identity(), CameraIntrinsics::d415(320, 240));
  const DepthScene scene = make_scene(
      {plane_body({0, 0, 1.0}, {0, 0, -1})},
      {box_body("object", {0.2, 0.15, 0.1}, translation(0.01, 0.02, 0.6), Label::kObject)});
  DepthNoise noise = axial_only();
  noise.axial_a = 0.0001;
  noise.axial_b = 0;
  for (const double p : {0.0, 0.5, 1.0}) {
    noise.edge_dropout = p;
    const DepthImage img = render(scene, cam, noise, 5);
    int edges = 0, dropped = 0, interior_dropped = 0;
    for (int v = 0; v < img.height; ++v) {
      for (int u = 0; u < img.width; ++u) {
        const float z = img.depth_exact[img.index(u, v)];
        bool edge = false;
        for (const auto& [du, dv] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const int un = u + du, vn = v + dv;
          if (un >= 0 && un < img.width && vn >= 0 && vn < img.height) {
            edge |= std::abs(img.depth_exact[img.index(un, vn)] - z) > noise.edge_threshold;
          }
        }
        edges += edge;
        dropped += edge && img.depth_at(u, v) == 0;
        interior_dropped += !edge && img.depth_at(u, v) == 0;
      }
    }
    EXPECT_GT(edges, 600);
    EXPECT_NEAR(static_cast<double>(dropped) / edges, p, 0.06) << p;
    EXPECT_EQ(interior_dropped, 0);
  }
}

using testing::shelf_scene;

Camera shelf_camera(int w = 200, int h = 150) {
  return camera_at(look_at({0.2, -0.35, 0.3}, {0, 0.15, 0.05}), CameraIntrinsics::d415(w, h),
                   "front-right");
}

bool same_image(const DepthImage& a, const DepthImage& b) {
  return a.width == b.width && a.height == b.height &&
         std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0 &&
         a.labels == b.labels;
}

TEST(DepthCamera, DeterministicForSeedAcrossThreadsAndPaths) {
  DepthScene scene = shelf_scene();
  const Camera cam = shelf_camera(203, 151);  // sizes that are not multiples of the 4×4 packet
  const DepthNoise noise;                     // the defaults, all noise on
  const DepthImage reference = render(scene, cam, noise, 42);
  EXPECT_TRUE(same_image(reference, render(scene, cam, noise, 42)));
  EXPECT_FALSE(same_image(reference, render(scene, cam, noise, 43)));
  for (const int threads : {1, 2, 3, 5}) {
    ASSERT_TRUE(scene.set_threads(threads).is_ok());
    EXPECT_EQ(scene.threads(), threads);
    EXPECT_TRUE(same_image(reference, render(scene, cam, noise, 42))) << threads << " threads";
  }
  // The single-ray reference path gives the same frame.
  for (const DepthNoise& n : {noise, DepthNoise::off()}) {
    std::mt19937 rng_a(42), rng_b(42);
    DepthImage packet, single;
    ASSERT_TRUE(render_depth(scene, cam, n, rng_a, packet).is_ok());
    ASSERT_TRUE(render_depth_single_ray(scene, cam, n, rng_b, single).is_ok());
    EXPECT_TRUE(same_image(packet, single)) << "noise " << n.enabled;
  }
  // Successive frames from one rng differ; a different camera name gives a different stream.
  std::mt19937 rng(9);
  DepthImage f1, f2;
  ASSERT_TRUE(render_depth(scene, cam, noise, rng, f1).is_ok());
  ASSERT_TRUE(render_depth(scene, cam, noise, rng, f2).is_ok());
  EXPECT_FALSE(same_image(f1, f2));
  Camera renamed = cam;
  renamed.name = "front-left";
  EXPECT_FALSE(same_image(reference, render(scene, renamed, noise, 42)));
}

// Every kernel ISA Embree offers, forced through the device configuration, against the default.
TEST(DepthCamera, ForcedIsaPathsAgree) {
  const Camera cam = shelf_camera();
  const DepthImage reference = render(shelf_scene(), cam, DepthNoise::off());
  for (const char* isa : {"isa=sse4.2", "isa=avx2", "isa=avx512"}) {
    const DepthImage img = render(shelf_scene({2, isa}), cam, DepthNoise::off());
    int label_mismatch = 0;
    float worst = 0;
    for (std::size_t i = 0; i < img.depth.size(); ++i) {
      if (img.labels[i] != reference.labels[i]) {
        ++label_mismatch;
        continue;
      }
      worst = std::max(worst, std::abs(img.depth[i] - reference.depth[i]));
    }
    EXPECT_EQ(label_mismatch, 0) << isa;
    EXPECT_LT(worst, 1e-6) << isa;
  }
}

TEST(DepthCamera, RenderingAgainAllocatesNothing) {
  const DepthScene scene = shelf_scene();
  const Camera cam = shelf_camera();
  std::mt19937 rng(1);
  DepthImage img;
  ASSERT_TRUE(render_depth(scene, cam, DepthNoise(), rng, img).is_ok());
  g_allocations = 0;
  g_count_allocations = true;
  const Status st = render_depth(scene, cam, DepthNoise(), rng, img);
  g_count_allocations = false;
  EXPECT_TRUE(st.is_ok());
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST(DepthCameraErrors, BadInputGivesMessages) {
  DepthScene scene;
  std::mt19937 rng(1);
  DepthImage img;
  EXPECT_EQ(scene.commit().message(), "DepthScene is not initialised; call init()");
  EXPECT_EQ(render_depth(scene, shelf_camera(), DepthNoise(), rng, img).message(),
            "DepthScene is not initialised; call init()");
  EXPECT_EQ(scene.init({0, ""}).message(), "DepthScene::init: threads = 0 must be >= 1");
  EXPECT_EQ(scene.init({2, "threads=abc"}).message(),
            "DepthScene::init: Embree rejected device configuration 'threads=abc' (error 1)");
  scene = shelf_scene();

  Body empty;
  empty.name = "nothing";
  EXPECT_EQ(scene.add_static(empty).message(),
            "add_static: body 'nothing': empty mesh (0 vertices, 0 triangles)");
  Body broken = box_body("broken", {1, 1, 1}, Isometry3d::Identity(), Label::kObject);
  broken.mesh.triangles[3] = {0, 1, 8};
  EXPECT_EQ(scene.add_dynamic(broken).message(),
            "add_dynamic: body 'broken': triangle 3 has vertex index 8 outside 0..7");
  Body nan_pose = box_body("drifter", {1, 1, 1}, translation(NAN, 0, 0), Label::kObject);
  EXPECT_EQ(scene.add_dynamic(nan_pose).message(),
            "add_dynamic: body 'drifter': pose X_WB is not finite");

  EXPECT_EQ(scene.set_pose(7, Isometry3d::Identity()).message(),
            "set_pose: unknown body id 7 (the scene has 3 bodies)");
  EXPECT_EQ(scene.set_pose(0, Isometry3d::Identity()).message(),
            "set_pose: body 0 ('floor') is static");
  EXPECT_EQ(scene.set_pose(2, translation(0, std::numeric_limits<double>::infinity(), 0)).message(),
            "set_pose: body 2 ('object'): pose X_WB is not finite");
  Isometry3d sheared = Isometry3d::Identity();
  sheared.linear()(0, 1) = 0.1;
  EXPECT_EQ(
      scene.set_pose(2, sheared).message(),
      "set_pose: body 2 ('object'): pose X_WB is not a rigid transform (rotation not orthonormal)");
  EXPECT_TRUE(scene.committed());  // failed calls change nothing
  EXPECT_EQ(scene.set_threads(0).message(), "set_threads: threads = 0 must be >= 1");

  Camera bad = shelf_camera();
  bad.name = "bad";
  bad.X_WCam.translation().x() = NAN;
  EXPECT_EQ(render_depth(scene, bad, DepthNoise(), rng, img).message(),
            "render_depth: camera 'bad': pose X_WCam is not finite");
  Camera zero = shelf_camera(0, 0);
  zero.name = "zero";
  EXPECT_EQ(render_depth_single_ray(scene, zero, DepthNoise(), rng, img).message(),
            "render_depth_single_ray: camera 'zero': image size 0x0 must be positive and at most "
            "16384 a side");
  Camera flat = shelf_camera();
  flat.intrinsics.fx = 0;
  flat.intrinsics.fy = 100;
  EXPECT_EQ(
      render_depth(scene, flat, DepthNoise(), rng, img).message(),
      "render_depth: camera 'front-right': focal lengths fx=0 fy=100 must be finite and positive");
  DepthNoise noise;
  noise.edge_dropout = 1.5;
  EXPECT_EQ(render_depth(scene, shelf_camera(), noise, rng, img).message(),
            "render_depth: depth noise: edge_dropout = 1.5 must be in [0, 1]");
  noise = DepthNoise();
  noise.axial_b = NAN;
  EXPECT_EQ(render_depth(scene, shelf_camera(), noise, rng, img).message(),
            "render_depth: depth noise: axial_b = nan must be finite and >= 0");
  EXPECT_TRUE(img.depth.empty());  // failed renders leave the image alone
}

}  // namespace
}  // namespace pivot::sim
