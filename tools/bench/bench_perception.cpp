// Perception over simulated scenes against their ground truth: position, rotation (symmetry-aware)
// and dimension errors, shape choice, segmentation IoU, and time per scene. See docs/benchmarks.md.
// One PerceptionWorkspace serves every scene. --tsdf perceives from the cameras' depth images
// (TSDF fusion inside the shelf's outer box, then perception) instead of the simulator's fused
// cloud; its time includes the fusion. --list-wrong prints the scenes whose shape was wrong.
//
// --compare-fresh also times each scene with a fresh workspace (allocating), side by side.
//
// --variant NAME[,NAME...] perceives the same scenes as a real rig would give them (issue 21's
// stress set, sim::SensorStress and the scene's own options) and prints one table row per variant:
// shape right, position / rotation / dimension median and p90, refusals, estimates that cannot fit
// in the shelf, the confidence's ROC area (right against wrong estimates) and time median and p90.
// Names: baseline, noise1.5, noise2, noise2.5 (mm at 0.5 m), flying10, flying35 (% of edge pixels),
// extrinsic (2 mm / 0.2 deg per camera), tilt1, tilt2 (deg), top (a top board), raw (no voxel
// reduction), raw500k (640x480 cameras, no reduction), thin (a 9 mm box lying flat), all.
//
//   bench_perception [--scenes N] [--first-seed S] [--no-noise] [--tsdf] [--list-wrong]
//                    [--compare-fresh] [--variant NAMES [--confidence-features] [--list-scenes]]
#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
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

// --confidence-features: per variant, the ROC area of each candidate confidence feature.
bool g_confidence_features = false;
// --list-scenes: per variant, one line per perceived scene.
bool g_list_scenes = false;

struct Variant {
  std::string name;
  pivot::sim::SensorStress stress;
  bool top_board = false, thin = false;
  double voxel_size = 0.003;
  int width = 320, height = 240;
};

bool make_variant(const std::string& name, Variant& v) {
  v = Variant{};
  v.name = name;
  constexpr double kDeg = M_PI / 180;
  if (name == "baseline") return true;
  if (name == "noise1.5") return v.stress.axial_sigma_at_half_metre = 0.0015, true;
  if (name == "noise2") return v.stress.axial_sigma_at_half_metre = 0.002, true;
  if (name == "noise2.5") return v.stress.axial_sigma_at_half_metre = 0.0025, true;
  if (name == "flying10") return v.stress.flying_pixels = 0.10, true;
  if (name == "flying35") return v.stress.flying_pixels = 0.35, true;
  if (name == "extrinsic") {
    v.stress.extrinsic_position = 0.002;
    v.stress.extrinsic_rotation = 0.2 * kDeg;
    return true;
  }
  if (name == "tilt1") return v.stress.tilt = 1 * kDeg, true;
  if (name == "tilt2") return v.stress.tilt = 2 * kDeg, true;
  if (name == "top") return v.top_board = true, true;
  if (name == "raw") return v.voxel_size = 0, true;
  if (name == "raw500k") {
    v.voxel_size = 0;
    v.width = 640;
    v.height = 480;
    return true;
  }
  if (name == "thin") return v.thin = true, true;
  if (name == "all") {  // every stress at its goal level at once
    v.stress.axial_sigma_at_half_metre = 0.0025;
    v.stress.flying_pixels = 0.35;
    v.stress.extrinsic_position = 0.002;
    v.stress.extrinsic_rotation = 0.2 * kDeg;
    v.stress.tilt = 2 * kDeg;
    v.top_board = true;
    return true;
  }
  return false;
}

// Replaces the scene's object by a box 9 mm thick lying flat where it stood, turned at random.
void make_thin_box(std::uint64_t seed, pivot::sim::Scene& scene) {
  using namespace pivot::sim;
  std::mt19937_64 g(seed * 31 + 7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SceneObject& o = scene.objects[0];
  const CatalogueEntry* e = find_catalogue_entry("gelatin_box");
  o.name = e->name;
  o.shape = ObjectShape::kCuboid;
  o.dimensions = Eigen::Vector3d(0.07 + 0.08 * u(g), 0.05 + 0.05 * u(g), 0.009);
  o.scale = o.dimensions.cwiseQuotient(e->dimensions);
  const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
  Eigen::Vector3d p_S = X_WS.inverse() * o.X_WO.translation();
  p_S.z() = 0.0045;
  o.X_WO =
      X_WS * Eigen::Translation3d(p_S) * Eigen::AngleAxisd(M_PI * u(g), Eigen::Vector3d::UnitZ());
}

// The scene's depth images as TSDF frames, with the poses the rig believes, and the fusion box:
// the shelf's boards (in the capture's frame) and a margin, as the simulator crops its cloud.
void tsdf_input(const pivot::sim::Scene& scene, const pivot::sim::SceneCapture& cap,
                std::vector<pivot::DepthFrame>& frames, pivot::TsdfOptions& fusion) {
  using namespace pivot;
  frames.clear();
  for (std::size_t c = 0; c < scene.cameras.size(); ++c) {
    const sim::CameraIntrinsics& in = scene.cameras[c].intrinsics;
    frames.push_back(DepthFrame{PinholeIntrinsics{in.width, in.height, in.fx, in.fy, in.cx, in.cy},
                                cap.depth[c].depth, cap.believed_X_WCam[c]});
  }
  for (const sim::Body& b : sim::shelf_bodies(scene.shelf))
    for (const Eigen::Vector3f& q : b.mesh.vertices)
      fusion.bounds_W.extend(cap.X_WtiltW * (b.X_WB * q.cast<double>()));
  fusion.bounds_W.min().array() -= 0.03;
  fusion.bounds_W.max().array() += 0.03;
}

// Area under the ROC curve of `score` separating positives from negatives (ties count half).
double roc_area(const std::vector<double>& score, const std::vector<char>& positive) {
  double pairs = 0, wins = 0;
  for (std::size_t i = 0; i < score.size(); ++i)
    for (std::size_t j = 0; j < score.size(); ++j)
      if (positive[i] && !positive[j]) {
        pairs += 1;
        wins += score[i] > score[j] ? 1.0 : score[i] == score[j] ? 0.5 : 0.0;
      }
  return pairs > 0 ? wins / pairs : NAN;
}

// Whether a box of these sides can stand in the shelf's interior (sides against sorted extents).
bool fits_in_shelf(const pivot::ObjectPrimitive& o, const pivot::sim::Shelf& shelf) {
  std::array<double, 3> a = {o.dimensions.x(), o.dimensions.y(), o.dimensions.z()};
  std::array<double, 3> b = {shelf.inner_length, shelf.depth, shelf.height};
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  for (int k = 0; k < 3; ++k)
    if (a[k] > b[k] + 0.005) return false;
  return true;
}

// One stress variant over the scenes: a table row.
void run_variant(const Variant& v, int scenes, std::uint64_t first, bool noise, bool tsdf) {
  using namespace pivot;
  std::vector<double> pos, rot, dim, ms, points, confidence, share, product;
  std::vector<char> right;
  int right_shape = 0, failed = 0, too_large = 0;
  std::map<std::string, int> failures;
  PerceptionWorkspace workspace;
  PerceptionResult r;
  const auto start = Clock::now();
  for (int k = 0; k < scenes; ++k) {
    const std::uint64_t seed = first + static_cast<std::uint64_t>(k);
    sim::Scene scene;
    if (!sim::sample_scene(seed, {}, scene).is_ok()) continue;
    scene.depth_noise = noise;
    scene.shelf.top_board = v.top_board;
    if (v.thin) make_thin_box(seed, scene);
    if (v.width != 320)
      scene.cameras =
          sim::default_camera_rig(scene.shelf, sim::CameraIntrinsics::d415(v.width, v.height));
    sim::CaptureOptions capture;
    capture.voxel_size = v.voxel_size;
    capture.stress = v.stress;
    sim::SceneCapture cap;
    if (const logs::Status st = sim::capture_scene(scene, capture, cap); !st.is_ok()) {
      std::fprintf(stderr, "seed %llu: %s\n", static_cast<unsigned long long>(seed),
                   st.message().c_str());
      continue;
    }
    std::vector<DepthFrame> frames;
    TsdfOptions fusion;
    if (tsdf) tsdf_input(scene, cap, frames, fusion);
    const auto t0 = Clock::now();
    const logs::Status st = tsdf ? perceive_depth(frames, fusion, {}, workspace, r)
                                 : perceive(cap.fused.positions, {}, workspace, r);
    ms.push_back(std::chrono::duration<double>(Clock::now() - t0).count() * 1e3);
    points.push_back(
        static_cast<double>(tsdf ? workspace.fused_points_W.size() : cap.fused.size()));
    if (!st.is_ok()) {
      ++failed;
      // Grouped by the message without its numbers.
      std::string why;
      for (char ch : st.message().substr(0, 70))
        if (!std::isdigit(static_cast<unsigned char>(ch))) why += ch;
      ++failures[why];
      continue;
    }
    ObjectPrimitive truth = sim::true_primitive(scene.objects[0]);
    truth.X_WO = cap.X_WtiltW * truth.X_WO;
    const PrimitiveError e = compare_primitives(r.object, truth);
    right_shape += e.type_matches;
    too_large += !fits_in_shelf(r.object, scene.shelf);
    pos.push_back(e.position_error * 1e3);
    if (e.type_matches) {
      rot.push_back(e.rotation_error * 180 / M_PI);
      dim.push_back(e.max_dimension_error * 1e3);
    }
    if (g_list_scenes)
      std::printf(
          "|   seed %llu %s: shape %d, position %.1f mm, rotation %.2f deg, dimension %.1f mm |\n",
          static_cast<unsigned long long>(seed), scene.objects[0].name.c_str(), e.type_matches,
          e.position_error * 1e3, e.rotation_error * 180 / M_PI, e.max_dimension_error * 1e3);
    confidence.push_back(r.object.confidence);
    share.push_back(r.diagnostics.inlier_share);
    product.push_back(r.diagnostics.inlier_share * r.diagnostics.shape_margin);
    right.push_back(e.type_matches && e.position_error <= 0.008 && e.max_dimension_error <= 0.008 &&
                    e.rotation_error <= 5 * M_PI / 180);
    if ((k + 1) % 25 == 0) {
      const double el = std::chrono::duration<double>(Clock::now() - start).count();
      std::fprintf(stderr, "\r%s: %d/%d scenes, %.1f scenes/s, ETA %.0f s   ", v.name.c_str(),
                   k + 1, scenes, (k + 1) / el, (scenes - k - 1) / ((k + 1) / el));
    }
  }
  std::fprintf(stderr, "\n");
  const int ok = static_cast<int>(pos.size());
  std::printf(
      "| %-9s | %5.1f %% | %5.1f / %6.1f | %5.2f / %6.2f | %5.1f / %6.1f | %3d | %3d | %5.3f | "
      "%6.1f / %6.1f | %7.0f |\n",
      v.name.c_str(), ok ? 100.0 * right_shape / ok : 0.0, percentile(pos, 0.5),
      percentile(pos, 0.9), percentile(rot, 0.5), percentile(rot, 0.9), percentile(dim, 0.5),
      percentile(dim, 0.9), failed, too_large, roc_area(confidence, right), percentile(ms, 0.5),
      percentile(ms, 0.9), percentile(points, 0.5));
  for (const auto& [why, n] : failures) std::printf("|   refused %d x: %s |\n", n, why.c_str());
  if (g_confidence_features)
    std::printf("|   ROC area: margin %.3f, inlier share %.3f, product %.3f; %zu wrong of %zu |\n",
                roc_area(confidence, right), roc_area(share, right), roc_area(product, right),
                static_cast<std::size_t>(std::count(right.begin(), right.end(), 0)), right.size());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pivot;
  int scenes = 500;
  std::uint64_t first = 1000;
  bool noise = true, tsdf = false, list_wrong = false, compare_fresh = false;
  std::vector<Variant> variants;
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
    else if (a == "--confidence-features")
      g_confidence_features = true;
    else if (a == "--list-scenes")
      g_list_scenes = true;
    else if (a == "--variant" && i + 1 < argc) {
      const std::string list = argv[++i];
      for (std::size_t b = 0; b <= list.size();) {
        const std::size_t e = std::min(list.find(',', b), list.size());
        Variant v;
        if (!make_variant(list.substr(b, e - b), v))
          return std::fprintf(stderr, "bench_perception: unknown variant %s\n",
                              list.substr(b, e - b).c_str()),
                 2;
        variants.push_back(v);
        b = e + 1;
      }
    } else
      return std::fprintf(stderr, "bench_perception: unknown option %s\n", a.c_str()), 2;
  }
  if (!variants.empty()) {
    std::printf("bench_perception: %d scenes (seeds %llu..), noise %s, %s\n", scenes,
                static_cast<unsigned long long>(first), noise ? "on" : "off",
                tsdf ? "depth images (TSDF)" : "fused cloud");
    std::printf(
        "| variant | shape right | position mm median / p90 | rotation deg median / p90 | "
        "dimension mm median / p90 | refused | larger than the shelf | confidence ROC area | "
        "time ms median / p90 | points |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Variant& v : variants) run_variant(v, scenes, first, noise, tsdf);
    return 0;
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
    if (tsdf) tsdf_input(scene, cap, frames, fusion);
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
