// Perception over simulated scenes against their ground truth: position, rotation (symmetry-aware)
// and dimension errors, shape choice, segmentation IoU, and time per scene. See docs/benchmarks.md.
// One PerceptionWorkspace serves every scene. --tsdf perceives from the cameras' depth images
// (TSDF fusion inside the shelf's outer box, then perception) instead of the simulator's fused
// cloud; its time includes the fusion. --list-wrong prints the scenes whose shape was wrong.
//
// --compare-fresh also times each scene with a fresh workspace (allocating), side by side.
//
//   bench_perception [--scenes N] [--first-seed S] [--no-noise] [--tsdf] [--list-wrong]
//                    [--compare-fresh]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "pivot/perception.hpp"
#include "pivot/perception_log.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/shapes.hpp"
#include "pivot/tsdf.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(
      std::min<double>(v.size() - 1, std::floor(p * (v.size() - 1) + 0.5)))];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pivot;
  int scenes = 500;
  std::uint64_t first = 1000;
  bool noise = true, tsdf = false, list_wrong = false, compare_fresh = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scenes" && i + 1 < argc)
      scenes = std::atoi(argv[++i]);
    else if (a == "--first-seed" && i + 1 < argc)
      first = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--no-noise")
      noise = false;
    else if (a == "--tsdf")
      tsdf = true;
    else if (a == "--list-wrong")
      list_wrong = true;
    else if (a == "--compare-fresh")
      compare_fresh = true;
    else
      return std::fprintf(stderr, "bench_perception: unknown option %s\n", a.c_str()), 2;
  }
  std::vector<double> pos, rot, dim, iou, ms, points, fresh_ms;
  int right_shape = 0, failed = 0;
  std::map<std::string, int> failures;
  std::map<std::string, std::vector<double>> dim_by_object;
  PerceptionWorkspace workspace;
  PerceptionResult r;
  std::vector<DepthFrame> frames;
  const auto start = Clock::now();
  for (int k = 0; k < scenes; ++k) {
    sim::Scene scene;
    if (!sim::sample_scene(first + static_cast<std::uint64_t>(k), {}, scene).is_ok()) continue;
    scene.depth_noise = noise;
    sim::SceneCapture cap;
    if (!sim::capture_scene(scene, {}, cap).is_ok()) continue;
    TsdfOptions fusion;
    if (tsdf) {
      frames.clear();
      for (std::size_t c = 0; c < scene.cameras.size(); ++c) {
        const sim::CameraIntrinsics& in = scene.cameras[c].intrinsics;
        frames.push_back(
            DepthFrame{PinholeIntrinsics{in.width, in.height, in.fx, in.fy, in.cx, in.cy},
                       cap.depth[c].depth, scene.cameras[c].X_WCam});
      }
      // The shelf's boards' box and a margin, as the simulator crops its fused cloud.
      for (const sim::Body& b : sim::shelf_bodies(scene.shelf))
        for (const Eigen::Vector3f& v : b.mesh.vertices)
          fusion.bounds_W.extend(b.X_WB * v.cast<double>());
      fusion.bounds_W.min().array() -= 0.03;
      fusion.bounds_W.max().array() += 0.03;
    }
    const auto t0 = Clock::now();
    const logs::Status st = tsdf ? perceive_depth(frames, fusion, {}, workspace, r)
                                 : perceive(cap.fused.positions, {}, workspace, r);
    ms.push_back(std::chrono::duration<double>(Clock::now() - t0).count() * 1e3);
    if (compare_fresh && !tsdf) {
      PerceptionResult fresh;
      const auto t1 = Clock::now();
      (void)perceive(cap.fused.positions, {}, fresh);
      fresh_ms.push_back(std::chrono::duration<double>(Clock::now() - t1).count() * 1e3);
    }
    const std::size_t cloud_size = tsdf ? workspace.fused_points_W.size() : cap.fused.size();
    points.push_back(static_cast<double>(cloud_size));
    if (!st.is_ok()) {
      ++failed;
      ++failures[st.message().substr(0, 60)];
      continue;
    }
    const sim::SceneObject& o = scene.objects[0];
    const PrimitiveError e = compare_primitives(r.object, sim::true_primitive(o));
    right_shape += e.type_matches;
    if (list_wrong && !e.type_matches)
      std::printf("  wrong shape: seed %llu, %s, residuals cuboid %.2f / cylinder %.2f mm\n",
                  static_cast<unsigned long long>(first + static_cast<std::uint64_t>(k)),
                  o.name.c_str(), r.diagnostics.cuboid_residual * 1e3,
                  r.diagnostics.cylinder_residual * 1e3);
    if (list_wrong && !e.type_matches)
      std::printf("    truth    %s\n    cuboid   %s\n    cylinder %s\n",
                  describe(sim::true_primitive(o)).c_str(), describe(r.cuboid_fit).c_str(),
                  describe(r.cylinder_fit).c_str());
    pos.push_back(e.position_error * 1e3);
    rot.push_back(e.rotation_error * 180 / M_PI);
    dim.push_back(e.max_dimension_error * 1e3);
    dim_by_object[o.name].push_back(e.max_dimension_error * 1e3);
    if (!tsdf) {
      // Segmentation IoU of the object's points against the simulator's labels (fused cloud only).
      std::size_t truth = 0, inter = 0;
      std::vector<char> est(cap.fused.size(), 0);
      for (int i : r.object_indices) est[static_cast<std::size_t>(i)] = 1;
      std::size_t est_n = r.object_indices.size();
      for (std::size_t i = 0; i < cap.fused.size(); ++i) {
        const bool t = cap.fused.labels[i] == sim::Label::kObject;
        truth += t;
        inter += t && est[i];
      }
      iou.push_back(truth + est_n - inter
                        ? static_cast<double>(inter) / static_cast<double>(truth + est_n - inter)
                        : 1.0);
    }
    if ((k + 1) % 50 == 0) {
      const double el = std::chrono::duration<double>(Clock::now() - start).count();
      std::fprintf(stderr, "\r%d/%d scenes, %.1f scenes/s, ETA %.0f s   ", k + 1, scenes,
                   (k + 1) / el, (scenes - k - 1) / ((k + 1) / el));
    }
  }
  std::fprintf(stderr, "\n");
  const int ok = static_cast<int>(pos.size());
  std::printf(
      "bench_perception: %d scenes (seeds %llu..), noise %s, input %s; %d perceived, %d refused\n",
      scenes, static_cast<unsigned long long>(first), noise ? "on" : "off",
      tsdf ? "depth images (TSDF)" : "fused cloud", ok, failed);
  for (const auto& [why, n] : failures) std::printf("  refused %d x: %s\n", n, why.c_str());
  std::printf("  position error    median %.1f mm, p95 %.1f mm\n", percentile(pos, 0.5),
              percentile(pos, 0.95));
  std::printf("  rotation error    median %.2f deg, p95 %.2f deg\n", percentile(rot, 0.5),
              percentile(rot, 0.95));
  std::printf("  dimension error   median %.1f mm, p95 %.1f mm (largest of the three)\n",
              percentile(dim, 0.5), percentile(dim, 0.95));
  std::printf("  shape choice      %.1f%% right\n", ok ? 100.0 * right_shape / ok : 0.0);
  if (!tsdf)  // the fused TSDF cloud carries no simulator labels
    std::printf("  segmentation IoU  median %.3f, p5 %.3f\n", percentile(iou, 0.5),
                percentile(iou, 0.05));
  std::printf("  time per scene    median %.1f ms, p95 %.1f ms (median cloud %.0f points)\n",
              percentile(ms, 0.5), percentile(ms, 0.95), percentile(points, 0.5));
  if (!fresh_ms.empty()) {
    std::vector<double> ratio(ms.size());
    for (std::size_t i = 0; i < ms.size(); ++i) ratio[i] = fresh_ms[i] / ms[i];
    std::printf("  fresh workspace   median %.1f ms; fresh / reused per scene: median %.2f\n",
                percentile(fresh_ms, 0.5), percentile(ratio, 0.5));
  }
  for (const auto& [name, v] : dim_by_object)
    std::printf("    %-16s n=%3zu  dimension error median %.1f mm\n", name.c_str(), v.size(),
                percentile(v, 0.5));
  return 0;
}
