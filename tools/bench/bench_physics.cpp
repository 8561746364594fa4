// The contact engine on the reference scene (a sugar box pushed along a shelf floor into a side
// wall by a 1 cm fingertip at 2 cm/s, 2 ms solver steps): solver steps per second, floor contacts
// while sliding, creep under a static load below the friction limit, the friction limit in every
// direction, and how the cost grows with objects and contacts. See docs/benchmarks.md.
//
//   bench_physics [--repeats N] [--reference-only]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <numbers>
#include <string>
#include <vector>

#include "pivot/sim/physics.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace pivot::sim;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

Eigen::Isometry3d at(const Eigen::Isometry3d& X_WS, double x, double y, double z) {
  return X_WS * Eigen::Translation3d(x, y, z);
}

// The reference shelf (no yaw or offset) with `n` sugar boxes lying flat in a row along S x, the
// last one 0.03 m from the right wall's inner face, and the fingertip behind the first.
struct Reference {
  PhysicsModel model;
  std::vector<int> boxes;
  int floor = -1;
};

Reference reference_scene(int n, bool arm) {
  Scene scene;
  scene.shelf.variant = ShelfVariant::kBackWall;
  const CatalogueEntry* sugar = find_catalogue_entry("sugar_box");
  const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
  const double w = sugar->dimensions.x(), right = scene.shelf.inner_length / 2;
  for (int i = 0; i < n; ++i) {
    SceneObject o;
    o.name = "sugar_box_" + std::to_string(i);
    o.shape = ObjectShape::kCuboid;
    o.dimensions = sugar->dimensions;
    o.mass = sugar->mass;
    const double x = right - 0.03 - w / 2 - (n - 1 - i) * (w + 0.002);
    o.X_WO = at(X_WS, x, 0.10, o.dimensions.z() / 2);
    scene.objects.push_back(o);
  }
  if (arm) scene.robot.urdf = "panda.urdf", scene.robot.q = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};
  Reference r;
  PhysicsOptions options;
  options.inertia = true;
  options.arm_follows = arm;
  FingertipSpec tip;  // 1 cm sphere
  const double x0 = right - 0.03 - n * w - (n - 1) * 0.002 - tip.radius - 1e-4;
  Eigen::Isometry3d X_WF = at(X_WS, x0, 0.10, 0.02);
  X_WF.linear() =
      (Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX())).toRotationMatrix();
  if (!build_physics_model(scene, options, &tip, X_WF, r.model).is_ok()) std::abort();
  for (int g = 0; g < static_cast<int>(r.model.geometries().size()); ++g) {
    if (r.model.geometries()[g].material == Material::kShelfBottom) r.floor = g;
    if (r.model.geometries()[g].body >= 0 && r.model.geometries()[g].material == Material::kObject)
      r.boxes.push_back(r.model.geometries()[g].body);
  }
  return r;
}

// CPU time of this thread (s): unlike wall time, not inflated while other processes hold the core.
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct PushResult {
  double steps_per_s = 0;
  double steps_per_cpu_s = 0;  // per second of this thread's CPU time
  int min_floor = 1 << 30, max_floor = 0;
  double mean_contacts = 0;
  double mean_iterations = 0;
  std::uint64_t unconverged = 0;
};

// Pushes at 2 cm/s for `seconds`, timing solver steps only.
PushResult push(int n, double seconds, bool arm) {
  Reference r = reference_scene(n, arm);
  PhysicsData d(r.model);
  const Eigen::Vector3d v = r.model.geometries()[r.floor].X_BG.linear().col(0) * 0.02;
  if (!set_command(r.model, d, HfvcCommand::velocity(v)).is_ok()) std::abort();
  const int steps = static_cast<int>(seconds / r.model.options().control_dt);
  PushResult out;
  long contacts = 0, iterations = 0;
  const auto t0 = Clock::now();
  const double cpu0 = thread_cpu_seconds();
  for (int i = 0; i < steps; ++i) {
    if (!step(r.model, d).is_ok()) std::abort();
    contacts += static_cast<long>(d.contacts.size());
    iterations += d.diagnostics.last_iterations;
    // Floor contacts of the first box while it slides along the floor (before the wall).
    const double speed = d.V_WB[r.boxes[0]].head<3>().norm();
    if (speed > 0.01 && i > 50) {
      int floor = 0;
      for (const Contact& c : d.contacts)
        floor += c.geometry_a == r.floor && c.body_b == r.boxes[0];
      out.min_floor = std::min(out.min_floor, floor),
      out.max_floor = std::max(out.max_floor, floor);
    }
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double cpu = thread_cpu_seconds() - cpu0;
  out.steps_per_s = steps * r.model.options().substeps / s;
  out.steps_per_cpu_s = steps * r.model.options().substeps / cpu;
  out.mean_contacts = static_cast<double>(contacts) / steps;
  out.mean_iterations = static_cast<double>(iterations) / steps;
  out.unconverged = d.diagnostics.unconverged_steps;
  return out;
}

// A resting box under a horizontal force `ratio`·μmg in direction `angle`: displacement after
// `seconds`.
double loaded_box(double ratio, double angle, double seconds) {
  PhysicsOptions o;
  o.inertia = true;
  PhysicsModel m(o);
  int box;
  if (!m.add_static_box("floor", Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.05)), {2, 2, 0.1},
                        Material::kShelfBottom)
           .is_ok() ||
      !m.add_box("sugar_box", {0.0927, 0.1763, 0.0451}, 0.514,
                 Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.02255)), &box)
           .is_ok())
    std::abort();
  PhysicsData d(m);
  const double F = ratio * 0.5 * 0.514 * 9.81;
  d.external_wrench_W[box].head<2>() = F * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  const int steps = static_cast<int>(seconds / o.control_dt);
  for (int i = 0; i < steps; ++i)
    if (!step(m, d).is_ok()) std::abort();
  return d.X_WB[box].translation().head<2>().norm();
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5;
  bool reference_only = false;  // the engine-only reference rate, nothing else
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--reference-only") {
      reference_only = true;
    } else {
      std::fprintf(stderr, "usage: bench_physics [--repeats N] [--reference-only]\n");
      return 2;
    }
  }
  std::printf("reference scene: sugar box pushed at 2 cm/s into the side wall, 2 ms steps, 7 s\n");
  for (const bool arm : {false, true}) {
    if (arm && reference_only) return 0;
    std::vector<double> rates, cpu_rates;
    PushResult last;
    for (int k = 0; k < repeats; ++k) {
      last = push(1, 7.0, arm);
      rates.push_back(last.steps_per_s), cpu_rates.push_back(last.steps_per_cpu_s);
    }
    std::printf(
        "  %-22s %9.0f solver steps/s (median of %d; %.0f per CPU second), %.1f contacts/step, "
        "floor contacts while sliding %d..%d, %.1f sweeps/step, %llu unconverged\n",
        arm ? "with arm IK + torques" : "engine only", median(rates), repeats, median(cpu_rates),
        last.mean_contacts, last.min_floor, last.max_floor, last.mean_iterations,
        static_cast<unsigned long long>(last.unconverged));
  }
  std::printf("scaling (engine only, boxes in a row, pushed 5 s):\n");
  for (const int n : {1, 2, 3, 4}) {
    std::vector<double> rates;
    PushResult last;
    for (int k = 0; k < repeats; ++k) rates.push_back((last = push(n, 5.0, false)).steps_per_s);
    std::printf(
        "  %d object(s): %9.0f steps/s, %.1f contacts/step, %.1f sweeps/step, %llu "
        "unconverged\n",
        n, median(rates), last.mean_contacts, last.mean_iterations,
        static_cast<unsigned long long>(last.unconverged));
  }
  const double creep = loaded_box(0.9, 0.3, 10.0) / 10.0;
  std::printf("creep under 0.9 mu m g for 10 s: %.2e mm/s\n", creep * 1e3);
  std::printf("friction limit by direction (bisection of F / mu m g to 1e-3):\n");
  double lo_all = 1e9, hi_all = 0;
  for (int k = 0; k < 8; ++k) {
    const double angle = k * std::numbers::pi / 8;
    double lo = 0.8, hi = 1.2;
    while (hi - lo > 1e-3) {
      const double mid = 0.5 * (lo + hi);
      (loaded_box(mid, angle, 0.3) > 1e-5 ? hi : lo) = mid;
    }
    lo_all = std::min(lo_all, 0.5 * (lo + hi)), hi_all = std::max(hi_all, 0.5 * (lo + hi));
    std::printf("  %5.1f deg: %.4f\n", angle * 180 / std::numbers::pi, 0.5 * (lo + hi));
  }
  std::printf("  spread over directions: %.2f%%\n", 100 * (hi_all - lo_all) / lo_all);
  return 0;
}
