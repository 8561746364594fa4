// HFVC synthesis time per control step: the two published generic cases (FACTS.md) solved
// repeatedly by one HfvcSolver (Ipopt warm-started through ReOptimizeTNLP), and cold (a fresh
// solver per call). Median and p99 over --calls calls each, one core. See docs/benchmarks.md.
//
//   bench_hfvc [--calls N]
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

namespace {

using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::floor(p * (v.size() - 1) + 0.5))];
}

void run(const char* name, const pivot::HfvcProblem& problem, int calls, bool reuse) {
  std::vector<double> us;
  us.reserve(calls);
  pivot::HfvcSolver solver;
  pivot::HfvcSolution solution;
  int failures = 0, iterations = 0;
  for (int i = 0; i < calls; ++i) {
    const auto t0 = Clock::now();
    pivot::logs::Status status;
    if (reuse) {
      status = solver.solve(problem, solution);
    } else {
      status = pivot::solve_hfvc(problem, solution);
    }
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    failures += status.is_ok() ? 0 : 1;
    iterations += solution.iterations;
  }
  std::printf("%-24s %-5s median %8.1f us  p99 %8.1f us  mean Ipopt iterations %.1f  failures %d\n",
              name, reuse ? "warm" : "cold", percentile(us, 0.5), percentile(us, 0.99),
              double(iterations) / calls, failures);
}

}  // namespace

int main(int argc, char** argv) {
  int calls = 2000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--calls") && i + 1 < argc) {
      calls = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: bench_hfvc [--calls N]\n");
      return 2;
    }
  }
  using namespace pivot::test_cases;
  run("case 1 flip (2D)", flip_against_corner(), calls, true);
  run("case 2 tilt (3D)", tilt_about_edge(), calls, true);
  run("case 1 flip (2D)", flip_against_corner(), calls / 10, false);
  run("case 2 tilt (3D)", tilt_about_edge(), calls / 10, false);
  return 0;
}
