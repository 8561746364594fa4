// Pick-and-place over sampled shelf scenes: per scene the grasps, placements and parameters left
// after the geometric filters and after the arm's reachability/collision predicate (and the time
// generation takes), then --per-scene parameters drawn with a seeded RNG executed in the contact
// engine, with how each ended. Each scene is perceived from its simulated cameras, or taken from
// its truth with --truth. See docs/pick_place.md.
//
//   bench_pick_place [--scenes N] [--per-scene K] [--first-seed S] [--truth] [--detail]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "pivot/perception.hpp"
#include "pivot/pick_place.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/pick_place.hpp"
#include "pivot/sim/skill_robot.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace pivot;

struct Options {
  int scenes = 10, per_scene = 20;
  std::uint64_t first_seed = 1;
  bool truth = false, detail = false;
};

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const bool more = i + 1 < argc;
    if (!std::strcmp(argv[i], "--scenes") && more) {
      o.scenes = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--per-scene") && more) {
      o.per_scene = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--first-seed") && more) {
      o.first_seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (!std::strcmp(argv[i], "--truth")) {
      o.truth = true;
    } else if (!std::strcmp(argv[i], "--detail")) {
      o.detail = true;
    } else {
      std::fprintf(stderr,
                   "usage: bench_pick_place [--scenes N] [--per-scene K] [--first-seed S] "
                   "[--truth] [--detail]\n");
      return 2;
    }
  }
  std::map<std::string, int> ends;
  int executed = 0, succeeded = 0, skipped = 0;
  double generate_s = 0, execute_s = 0, sim_s = 0;
  std::printf("%6s %-24s %-8s %7s %10s %10s %10s %8s\n", "seed", "object", "shape", "grasps",
              "placements", "geometric", "reachable", "gen_s");
  for (int s = 0; s < o.scenes; ++s) {
    const std::uint64_t seed = o.first_seed + s;
    sim::Scene scene;
    if (!sim::sample_scene(seed, {}, scene).is_ok()) {
      ++skipped;
      continue;
    }
    ObjectPrimitive object;
    std::vector<EnvironmentPlane> planes;
    if (o.truth) {
      object = sim::true_primitive(scene.objects[0]);
      planes = sim::shelf_planes(scene.shelf);
    } else {
      sim::SceneCapture cap;
      PerceptionResult r;
      if (!sim::capture_scene(scene, {}, cap).is_ok() ||
          !perceive(cap.fused.positions, {}, r).is_ok()) {
        ++skipped;
        continue;
      }
      object = r.object;
      planes = r.planes;
    }
    const PickPlaceOptions options;
    std::vector<Grasp> grasps;
    std::vector<Eigen::Isometry3d> placements;
    std::vector<PickPlaceParameter> geometric, parameters;
    const Clock::time_point t0 = Clock::now();
    const bool ok =
        generate_grasps(object, planes, options, grasps).is_ok() &&
        generate_placements(object, planes, options, placements).is_ok() &&
        generate_pick_place_parameters(object, planes, options, {}, geometric).is_ok() &&
        generate_pick_place_parameters(object, planes, options,
                                       sim::pick_place_reachability(scene, object), parameters)
            .is_ok();
    const double gen = seconds_since(t0);
    generate_s += gen;
    if (!ok) {
      ++skipped;
      continue;
    }
    std::printf("%6llu %-24s %-8s %7zu %10zu %10zu %10zu %8.2f\n",
                static_cast<unsigned long long>(seed), scene.objects[0].name.c_str(),
                object.type == PrimitiveType::kCuboid ? "cuboid" : "cylinder", grasps.size(),
                placements.size(), geometric.size(), parameters.size(), gen);
    std::mt19937_64 rng(seed);
    std::shuffle(parameters.begin(), parameters.end(), rng);
    for (int k = 0; k < o.per_scene && k < static_cast<int>(parameters.size()); ++k) {
      sim::PickPlaceResult r;
      const Clock::time_point t1 = Clock::now();
      const logs::Status st = sim::execute_pick_place(scene, object, parameters[k], {}, r);
      execute_s += seconds_since(t1);
      if (!st.is_ok()) {
        std::printf("  error: %s\n", st.message().c_str());
        continue;
      }
      ++executed;
      succeeded += r.success ? 1 : 0;
      ends[r.end]++;
      sim_s += r.duration;
      if (o.detail)
        std::printf("    %llu #%d grasp %d place %d width %.3f: %s (%s)\n",
                    static_cast<unsigned long long>(seed), k, parameters[k].grasp_index,
                    parameters[k].placement_index, parameters[k].width, r.end.c_str(),
                    r.reason.c_str());
    }
  }
  std::printf("\n%d executions on %d scenes (%d skipped, %s): %d placed (%.1f %%)\n", executed,
              o.scenes - skipped, skipped, o.truth ? "true primitives" : "perceived", succeeded,
              executed ? 100.0 * succeeded / executed : 0.0);
  for (const auto& [end, n] : ends) std::printf("  %-12s %5d\n", end.c_str(), n);
  std::printf("generation %.2f s in all; execution %.2f s wall for %.1f s simulated\n", generate_s,
              execute_s, sim_s);
  return 0;
}
