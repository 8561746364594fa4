// Depth rendering throughput of the default rig: three D415 cameras (front, front-left,
// front-right) at 640×480 looking into a shelf holding one box. Times the 16-ray packet path on 1
// and 2 threads against the single-ray reference loop, noise off and on, in one run: per rig frame
// the object is moved (set_pose + commit) and the three cameras rendered. Medians of repeated
// frames, steady_clock. Goal: 60 million rays/s on 2 cores, a rig frame under 20 ms.
//
//   bench_depth [--frames N] [--width W --height H]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "pivot/sim/depth_camera.hpp"

namespace {

using namespace pivot::sim;
using Clock = std::chrono::steady_clock;
using Eigen::Isometry3d;
using Eigen::Vector3d;

// Shelf dimensions (metres): inner length along x, depth along y, height along z, wall thickness.
constexpr double kLength = 0.475, kDepth = 0.19, kHeight = 0.315, kWall = 0.015;

Body box(const std::string& name, const Vector3d& size, const Vector3d& centre, Label label) {
  Body b;
  b.name = name;
  b.label = label;
  b.mesh = make_box_mesh(size);
  b.X_WB.translation() = centre;
  return b;
}

// The shelf in its own frame S = W: origin at the centre of the floor's top, y into the shelf.
std::vector<Body> shelf() {
  const double outer = kLength + 2 * kWall;
  return {
      box("floor", {outer, kDepth + kWall, kWall}, {0, (kDepth + kWall) / 2, -kWall / 2},
          Label::kShelfBottom),
      box("back", {outer, kWall, kHeight}, {0, kDepth + kWall / 2, kHeight / 2}, Label::kShelfWall),
      box("left", {kWall, kDepth, kHeight}, {-(kLength + kWall) / 2, kDepth / 2, kHeight / 2},
          Label::kShelfWall),
      box("right", {kWall, kDepth, kHeight}, {(kLength + kWall) / 2, kDepth / 2, kHeight / 2},
          Label::kShelfWall),
      box("top", {outer, kDepth + kWall, kWall}, {0, (kDepth + kWall) / 2, kHeight + kWall / 2},
          Label::kShelfWall),
  };
}

// The object lying on the floor, yawed, slid along x by `slide`.
Isometry3d object_pose(double slide) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI / 2 + 0.2, Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Vector3d(slide, kDepth / 2, 0.045 / 2);
  return X;
}

std::vector<Camera> rig(int width, int height) {
  const CameraIntrinsics k = CameraIntrinsics::d415(width, height);
  const Vector3d target(0, kDepth / 2, 0.08);
  return {Camera{"front", k, look_at({0, -0.45, 0.30}, target)},
          Camera{"front-left", k, look_at({-0.30, -0.38, 0.30}, target)},
          Camera{"front-right", k, look_at({0.30, -0.38, 0.30}, target)}};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void die(const pivot::logs::Status& st) {
  if (st.is_ok()) return;
  std::fprintf(stderr, "bench_depth: %s\n", st.message().c_str());
  std::exit(1);
}

struct Row {
  const char* path;
  int threads;
  bool noise;
  double commit_ms, render_ms;
};

// `frames` rig frames (after one warm-up): move the object, commit, render every camera.
Row run(DepthScene& scene, int object, const std::vector<Camera>& cams, bool packets, int threads,
        bool noisy, int frames) {
  die(scene.set_threads(threads));
  const DepthNoise noise = noisy ? DepthNoise() : DepthNoise::off();
  std::mt19937 rng(1);
  std::vector<DepthImage> images(cams.size());
  std::vector<double> commit_ms, render_ms;
  for (int f = -1; f < frames; ++f) {
    auto t0 = Clock::now();
    die(scene.set_pose(object, object_pose(0.002 * (f % 20))));
    die(scene.commit());
    const double c = ms_since(t0);
    t0 = Clock::now();
    for (std::size_t i = 0; i < cams.size(); ++i) {
      die(packets ? render_depth(scene, cams[i], noise, rng, images[i])
                  : render_depth_single_ray(scene, cams[i], noise, rng, images[i]));
    }
    const double r = ms_since(t0);
    if (f >= 0) {
      commit_ms.push_back(c);
      render_ms.push_back(r);
    }
  }
  return {packets ? "packet16" : "single-ray", threads, noisy, median(commit_ms),
          median(render_ms)};
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 25, width = 640, height = 480;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames"))
      frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--width"))
      width = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--height"))
      height = std::atoi(argv[i + 1]);
  }
  if (frames < 1 || width < 1 || height < 1) {
    std::fprintf(stderr, "usage: bench_depth [--frames N>0] [--width W] [--height H]\n");
    return 2;
  }
  DepthScene scene;
  die(scene.init());
  for (const Body& b : shelf()) die(scene.add_static(b));
  BodyId object = -1;
  die(scene.add_dynamic(box("object", {0.09, 0.18, 0.045}, {0, 0, 0}, Label::kObject), &object));
  die(scene.set_pose(object, object_pose(0)));
  die(scene.commit());
  const std::vector<Camera> cams = rig(width, height);
  const double rays = static_cast<double>(cams.size()) * width * height;

  std::printf(
      "bench_depth: %zu cameras %dx%d (%.0f rays per rig frame), %d frames, median per frame\n",
      cams.size(), width, height, rays, frames);
  std::printf("%-11s %7s %5s %10s %10s %9s %8s\n", "path", "threads", "noise", "commit ms",
              "render ms", "Mrays/s", "vs ref");
  std::vector<Row> rows;
  for (const bool noisy : {false, true}) {
    rows.push_back(run(scene, object, cams, false, 1, noisy, std::max(3, frames / 4)));
    rows.push_back(run(scene, object, cams, true, 1, noisy, frames));
    rows.push_back(run(scene, object, cams, true, 2, noisy, frames));
  }
  for (const Row& r : rows) {
    const Row& ref = rows[r.noise ? 3 : 0];
    std::printf("%-11s %7d %5s %10.3f %10.2f %9.1f %7.2fx\n", r.path, r.threads,
                r.noise ? "on" : "off", r.commit_ms, r.render_ms, rays / (r.render_ms * 1e3),
                ref.render_ms / r.render_ms);
  }
  std::printf("static BVH builds: %d (the shelf is never rebuilt)\n", scene.static_builds());
  return 0;
}
