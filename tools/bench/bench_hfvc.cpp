// HFVC synthesis time per control step: the two published generic cases (FACTS.md) solved
// repeatedly by one HfvcSolver (Ipopt warm-started through ReOptimizeTNLP), and cold (a fresh
// solver per call); and shelf problems through HfvcSynthesizer::synthesize at poses along the
// motion (a box tipped over its back edge by a patch high on its front face; a box pushed on a
// face turned 20° from the motion, which takes the hybrid path). Median and p99 over --calls
// calls each, one core, for each set-up side by side: Ipopt's linear solver (pivot's dense LDLᵀ
// or MUMPS) and its CPU clock (pivot's coarse one or Ipopt's own getrusage reads). See
// docs/benchmarks.md.
//
//   bench_hfvc [--calls N] [--setup K]   (K: one set-up only, 0 = dense with the coarse clock)
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/hfvc_cases.hpp"
#include "pivot/hfvc.hpp"
#include "pivot/hfvc_shelf.hpp"
#include "pivot/ipopt_clock.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Setup {
  const char* name;
  pivot::IpoptLinearSolver linear_solver;
  pivot::IpoptClock clock;
};
constexpr Setup kSetups[] = {
    {"dense, coarse clock", pivot::IpoptLinearSolver::kDense, pivot::IpoptClock::kCoarse},
    {"dense, Ipopt clock", pivot::IpoptLinearSolver::kDense, pivot::IpoptClock::kPrecise},
    {"MUMPS, coarse clock", pivot::IpoptLinearSolver::kMumps, pivot::IpoptClock::kCoarse},
    {"MUMPS, Ipopt clock", pivot::IpoptLinearSolver::kMumps, pivot::IpoptClock::kPrecise},
};

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::floor(p * (v.size() - 1) + 0.5))];
}

void run(const char* name, const Setup& setup, const pivot::HfvcProblem& problem, int calls,
         bool reuse) {
  pivot::set_ipopt_clock(setup.clock);
  std::vector<double> us;
  us.reserve(calls);
  pivot::HfvcSolver solver(setup.linear_solver);
  pivot::HfvcSolution solution;
  int failures = 0, iterations = 0;
  for (int i = 0; i < calls; ++i) {
    const auto t0 = Clock::now();
    pivot::logs::Status status;
    if (reuse) {
      status = solver.solve(problem, solution);
    } else {
      pivot::HfvcSolver fresh(setup.linear_solver);
      status = fresh.solve(problem, solution);
    }
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    failures += status.is_ok() ? 0 : 1;
    iterations += solution.iterations;
  }
  std::printf(
      "%-24s %-5s %-20s median %8.1f us  p99 %8.1f us  mean Ipopt iterations %.1f  failures %d\n",
      name, reuse ? "warm" : "cold", setup.name, percentile(us, 0.5), percentile(us, 0.99),
      double(iterations) / calls, failures);
}

pivot::EnvironmentPlane floor_plane() {
  pivot::EnvironmentPlane p;
  p.normal_W = Eigen::Vector3d::UnitZ();
  p.centre_W = Eigen::Vector3d(0, 0.1, 0);
  p.half_size = Eigen::Vector2d(0.24, 0.1);
  return p;
}

// A 5 × 5 × 10 cm, 0.3 kg box standing at y = 0.04, tipped about its back bottom edge
// (tip = true), or a 6 × 5 × 5 cm box turned 20° about z pushed 5 cm along +y.
pivot::HfvcTask shelf_task(bool tip, Eigen::Isometry3d& X_WO) {
  using Eigen::Vector3d;
  pivot::HfvcTask task;
  task.object.type = pivot::PrimitiveType::kCuboid;
  task.object.dimensions = tip ? Vector3d(0.05, 0.05, 0.10) : Vector3d(0.06, 0.05, 0.05);
  X_WO = Eigen::Isometry3d::Identity();
  X_WO.translation() = Vector3d(0, 0.04, task.object.dimensions.z() / 2);
  if (!tip) X_WO.linear() = Eigen::AngleAxisd(0.35, Vector3d::UnitZ()).toRotationMatrix();
  task.object.X_WO = X_WO;
  task.mass = tip ? 0.3 : 0.2;
  Eigen::Isometry3d X_WG = X_WO;
  if (tip) {
    const Vector3d edge(0, 0.065, 0);  // rotate 90° about x through the back bottom edge
    X_WG = Eigen::Translation3d(edge) * Eigen::AngleAxisd(-M_PI / 2, Vector3d::UnitX()) *
           Eigen::Translation3d(-edge) * X_WO;
  } else {
    X_WG.translation().y() += 0.05;
  }
  task.X_WG = X_WG;
  const std::vector<pivot::EnvironmentPlane> planes{floor_plane()};
  if (!pivot::find_environment_contacts(task.object, X_WO, X_WG, planes, {}, task.contacts).is_ok())
    std::abort();
  task.p_OH = tip ? Vector3d(0, -0.025, 0.025) : Vector3d(0.015, -0.025, -0.0125);
  task.n_OH = Vector3d::UnitY();
  task.hand_patch_half_size = 0.01;
  return task;
}

void run_shelf(const char* name, const Setup& setup, bool tip, int calls) {
  pivot::set_ipopt_clock(setup.clock);
  Eigen::Isometry3d X_WO;
  const pivot::HfvcTask task = shelf_task(tip, X_WO);
  pivot::HfvcOptions options;
  options.linear_solver = setup.linear_solver;
  pivot::HfvcSynthesizer synthesizer(options);
  if (!synthesizer.set_task(task).is_ok()) std::abort();
  pivot::HfvcCommand command;
  pivot::HfvcStepReport report;
  std::vector<double> us;
  int failures = 0, force_steps = 0, iterations = 0;
  for (int i = 0; i < calls; ++i) {
    // Poses along the first part of the motion, so that every call differs.
    const double s = 0.3 * (i % 100) / 100.0;
    Eigen::Isometry3d X = X_WO;
    X.translation() += s * (task.X_WG.translation() - X_WO.translation());
    X.linear() = Eigen::Quaterniond(X_WO.linear())
                     .slerp(s, Eigen::Quaterniond(task.X_WG.linear()))
                     .toRotationMatrix();
    const auto t0 = Clock::now();
    const pivot::logs::Status status = synthesizer.synthesize(X, command, report);
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    failures += status.is_ok() ? 0 : 1;
    force_steps += report.n_force;
    iterations += report.iterations;
  }
  std::printf(
      "%-24s shelf %-20s median %8.1f us  p99 %8.1f us  force steps %d/%d  mean Ipopt "
      "iterations %.1f  failures %d\n",
      name, setup.name, percentile(us, 0.5), percentile(us, 0.99), force_steps, calls,
      double(iterations) / calls, failures);
}

}  // namespace

int main(int argc, char** argv) {
  int calls = 2000;
  int only = -1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--calls") && i + 1 < argc) {
      calls = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--setup") && i + 1 < argc) {
      only = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: bench_hfvc [--calls N] [--setup K]\n");
      return 2;
    }
  }
  std::vector<Setup> setups(std::begin(kSetups), std::end(kSetups));
  if (only >= 0 && only < static_cast<int>(setups.size())) setups = {kSetups[only]};
  using namespace pivot::test_cases;
  for (const Setup& setup : setups)
    run("case 1 flip (2D)", setup, flip_against_corner(), calls, true);
  for (const Setup& setup : setups) run("case 2 tilt (3D)", setup, tilt_about_edge(), calls, true);
  for (const Setup& setup : setups)
    run("case 1 flip (2D)", setup, flip_against_corner(), calls / 10, false);
  for (const Setup& setup : setups)
    run("case 2 tilt (3D)", setup, tilt_about_edge(), calls / 10, false);
  for (const Setup& setup : setups) run_shelf("tip over the back edge", setup, true, calls);
  for (const Setup& setup : setups) run_shelf("push a turned box", setup, false, calls);
  pivot::set_ipopt_clock(pivot::IpoptClock::kCoarse);
  return 0;
}
