// Data generation end to end, as `pivot datagen` runs it (scene sampling, capture with the noisy
// rig, perception, parameter generation, executions in the contact engine, samples written to
// shards): executions per minute with 1 worker process and with 2 over the same seeds, the median
// of --repeats runs each (alternating), and where one process's time goes, by stage. Every
// execution counts, those rejected before the approach too (they cost no physics; the executed
// ones are counted apart). Beside wall-clock rates, the CPU time the processes used (user + system,
// getrusage), so that a run on a shared machine still gives executions per core-minute. See
// docs/benchmarks.md.
//
//   bench_datagen [--scenes N] [--first-seed S] [--params-per-scene K] [--shard-scenes M]
//                 [--repeats R] [--out DIR]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "pivot/sim/datagen.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace pivot;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double cpu_seconds(int who) {
  rusage u{};
  getrusage(who, &u);
  return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec +
         1e-6 * u.ru_stime.tv_usec;
}

struct Run {
  double seconds = 0, cpu = 0;
  std::uint64_t samples = 0, executed = 0, positives = 0;
  sim::StageSeconds stages;
};

// One timed run into a fresh folder: in this process (workers 1, with the stage times) or with
// `workers` processes.
Run run(const sim::DatagenOptions& base, int workers) {
  sim::DatagenOptions o = base;
  o.workers = workers;
  std::filesystem::remove_all(o.out_dir);
  Run r;
  const double cpu0 = cpu_seconds(workers == 1 ? RUSAGE_SELF : RUSAGE_CHILDREN);
  const auto t0 = Clock::now();
  if (workers == 1) {
    std::vector<sim::ShardSpec> specs;
    if (!sim::plan_shards(o, specs).is_ok()) std::exit(2);
    for (const sim::ShardSpec& spec : specs) {
      sim::ShardResult result;
      const logs::Status s = sim::write_shard(o, spec, result, {}, &r.stages);
      if (!s.is_ok()) {
        std::fprintf(stderr, "bench_datagen: %s\n", s.message().c_str());
        std::exit(1);
      }
      r.samples += result.samples;
      r.positives += result.positives;
    }
  } else {
    sim::DatagenReport report;
    const logs::Status s = sim::generate_dataset(o, report);
    if (!s.is_ok()) {
      std::fprintf(stderr, "bench_datagen: %s\n", s.message().c_str());
      std::exit(1);
    }
    r.samples = report.samples;
    r.positives = report.positives;
  }
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.cpu = cpu_seconds(workers == 1 ? RUSAGE_SELF : RUSAGE_CHILDREN) - cpu0;
  // Executed (not rejected) executions, read back from the shards.
  std::vector<sim::ShardSpec> specs;
  (void)sim::plan_shards(o, specs);
  for (const sim::ShardSpec& spec : specs)
    (void)sim::read_datagen_samples(spec.path, [&](sim::DatagenSample&& x) {
      r.executed += x.end != "rejected";
      return true;
    });
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  sim::DatagenOptions o;
  o.first_seed = 1;
  o.scenes = 20;
  o.shard_scenes = 2;
  o.scene.params_per_scene = 20;
  o.version = "bench";
  o.out_dir = (std::filesystem::temp_directory_path() / "pivot-bench-datagen").string();
  int repeats = 3;
  for (int i = 1; i < argc; ++i) {
    const auto next = [&] { return i + 1 < argc ? argv[++i] : "0"; };
    if (!std::strcmp(argv[i], "--scenes")) {
      o.scenes = std::strtoull(next(), nullptr, 10);
    } else if (!std::strcmp(argv[i], "--first-seed")) {
      o.first_seed = std::strtoull(next(), nullptr, 10);
    } else if (!std::strcmp(argv[i], "--params-per-scene")) {
      o.scene.params_per_scene = std::atoi(next());
    } else if (!std::strcmp(argv[i], "--shard-scenes")) {
      o.shard_scenes = std::strtoull(next(), nullptr, 10);
    } else if (!std::strcmp(argv[i], "--repeats")) {
      repeats = std::max(1, std::atoi(next()));
    } else if (!std::strcmp(argv[i], "--out")) {
      o.out_dir = next();
    } else {
      std::fprintf(stderr,
                   "usage: bench_datagen [--scenes N] [--first-seed S] [--params-per-scene K] "
                   "[--shard-scenes M] [--repeats R] [--out DIR]\n");
      return 2;
    }
  }
  std::vector<double> rate1, rate2, seconds1, seconds2, cpu_rate1, cpu_rate2;
  Run first;
  for (int k = 0; k < repeats; ++k) {
    const Run a = run(o, 1);
    const Run b = run(o, 2);
    if (k == 0) first = a;
    rate1.push_back(60.0 * a.samples / a.seconds);
    rate2.push_back(60.0 * b.samples / b.seconds);
    seconds1.push_back(a.seconds);
    seconds2.push_back(b.seconds);
    cpu_rate1.push_back(60.0 * a.samples / a.cpu);
    cpu_rate2.push_back(60.0 * b.samples / b.cpu);
    std::printf(
        "run %d: 1 process %.1f s (%.0f executions/min, %.0f per CPU-minute), 2 processes %.1f s "
        "(%.0f/min, %.0f per CPU-minute)\n",
        k + 1, a.seconds, rate1.back(), cpu_rate1.back(), b.seconds, rate2.back(),
        cpu_rate2.back());
    if (a.samples != b.samples) {
      std::fprintf(stderr, "bench_datagen: 1 and 2 processes wrote %llu and %llu samples\n",
                   static_cast<unsigned long long>(a.samples),
                   static_cast<unsigned long long>(b.samples));
      return 1;
    }
  }
  std::filesystem::remove_all(o.out_dir);
  const double n = static_cast<double>(first.samples);
  std::printf(
      "%llu scenes (seeds %llu..), %d parameters per scene: %llu executions (%llu past the "
      "approach "
      "check, %.1f%% positive)\n",
      static_cast<unsigned long long>(o.scenes), static_cast<unsigned long long>(o.first_seed),
      o.scene.params_per_scene, static_cast<unsigned long long>(first.samples),
      static_cast<unsigned long long>(first.executed), 100.0 * first.positives / std::max(1.0, n));
  std::printf(
      "median of %d: 1 process %.1f s = %.0f executions/min; 2 processes %.1f s = %.0f "
      "executions/min (%.2fx)\n",
      repeats, median(seconds1), median(rate1), median(seconds2), median(rate2),
      median(rate2) / median(rate1));
  const sim::StageSeconds& s = first.stages;
  const double total = s.scene + s.capture + s.perception + s.parameters + s.execution + s.writing;
  std::printf("one process, by stage (first run, %.1f s accounted):\n", total);
  const std::pair<const char*, double> stages[] = {
      {"scene sampling", s.scene},  {"capture (ray casting, fusion)", s.capture},
      {"perception", s.perception}, {"parameter generation", s.parameters},
      {"executions", s.execution},  {"writing samples", s.writing}};
  for (const auto& [name, t] : stages)
    std::printf("  %-30s %7.2f s  %5.1f%%  %8.2f ms/execution\n", name, t, 100 * t / total,
                n > 0 ? 1e3 * t / n : 0.0);
  return 0;
}
