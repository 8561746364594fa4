// Debug-image rendering and whole-scene capture times on a sampled scene, medians of repeats.
//
//   bench_render [--trials K] [--seed N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "pivot/sim/capture.hpp"
#include "pivot/sim/render.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double median_ms(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2] * 1e3;
}

template <typename F>
double time_ms(int trials, F&& fn) {
  std::vector<double> s;
  for (int t = 0; t < trials; ++t) {
    const auto a = Clock::now();
    fn();
    s.push_back(std::chrono::duration<double>(Clock::now() - a).count());
  }
  return median_ms(s);
}

void ok(const pivot::logs::Status& s) {
  if (!s.is_ok()) std::fprintf(stderr, "bench_render: %s\n", s.message().c_str()), std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pivot::sim;
  int trials = 20;
  std::uint64_t seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--trials")
      trials = std::atoi(argv[i + 1]);
    else if (a == "--seed")
      seed = std::strtoull(argv[i + 1], nullptr, 10);
    else
      return std::fprintf(stderr, "bench_render: unknown option %s\n", a.c_str()), 2;
  }
  Scene scene;
  ok(sample_scene(seed, {}, scene));
  std::printf("bench_render: scene seed %llu, %zu cameras, median of %d trials\n",
              static_cast<unsigned long long>(seed), scene.cameras.size(), trials);
  for (int w : {320, 640}) {
    const CameraIntrinsics k = CameraIntrinsics::d415(w, w * 3 / 4);
    scene.cameras = default_camera_rig(scene.shelf, k);
    SceneCapture cap;
    const double capture = time_ms(trials, [&] { ok(capture_scene(scene, {}, cap)); });
    std::vector<RgbaImage> images;
    const double debug = time_ms(trials, [&] { ok(render_debug_images(scene, cap, images)); });
    pivot::logs::Status st;
    auto renderer = Renderer::create(k.width, k.height, st);
    ok(st);
    MarkerList none;
    RgbaImage img;
    const double bodies =
        time_ms(trials, [&] { ok(renderer->render(scene.cameras[0], cap.bodies, none, img)); });
    std::printf(
        "  %dx%d: capture (3 cameras: ray casting, fusion, crop, voxels) %.1f ms; debug images (3, "
        "with %zu-point cloud) %.1f ms; "
        "one render of the bodies alone %.2f ms\n",
        k.width, k.height, capture, cap.fused.size(), debug, bodies);
  }
  return 0;
}
