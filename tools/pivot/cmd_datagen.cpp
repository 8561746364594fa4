// `pivot datagen`: precondition training data from the simulator's own skill executions, in
// deterministic, resumable shards of seeds (sim/datagen.hpp, docs/datagen.md), and
// `pivot datagen stats`: the dataset's Figure 8 and 9 statistics, as a table and PNG plots.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "pivot/sim/datagen.hpp"
#include "pivot/sim/datagen_stats.hpp"

namespace pivot::tools {

namespace {

std::string duration_text(double seconds) {
  char buf[32];
  if (!std::isfinite(seconds)) return "?";
  const long s = std::lround(seconds);
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ld h %02ld min", s / 3600, s / 60 % 60);
  else if (s >= 60)
    std::snprintf(buf, sizeof buf, "%ld min %02ld s", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld s", s);
  return buf;
}

// The progress line on a terminal: rewritten in place, wall-clock rate and ETA (display only).
class ProgressLine {
 public:
  void operator()(const sim::DatagenProgress& p) {
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = p.scenes_run > 0 && t > 0 ? p.scenes_run / t : 0.0;
    const double eta = rate > 0 ? (p.scenes_total - p.scenes_done) / rate : NAN;
    std::fprintf(stderr,
                 "\rdatagen: %llu/%llu scenes, %llu/%llu shards, %llu samples, %.1f samples/s, "
                 "success %.1f%%, ETA %s   ",
                 static_cast<unsigned long long>(p.scenes_done),
                 static_cast<unsigned long long>(p.scenes_total),
                 static_cast<unsigned long long>(p.shards_done),
                 static_cast<unsigned long long>(p.shards_total),
                 static_cast<unsigned long long>(p.samples), t > 0 ? p.samples_run / t : 0.0,
                 p.samples ? 100.0 * p.positives / p.samples : 0.0, duration_text(eta).c_str());
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

const char* state_name(sim::ShardResult::State s) {
  switch (s) {
    case sim::ShardResult::State::kWritten:
      return "written";
    case sim::ShardResult::State::kAlreadyComplete:
      return "already complete";
    case sim::ShardResult::State::kBusy:
      return "busy";
  }
  return "?";
}

void run_datagen(const sim::DatagenOptions& o, bool quiet) {
  sim::DatagenReport report;
  ProgressLine line;
  const bool tty = !quiet && isatty(2);
  sim::ProgressCallback progress;
  if (tty) progress = [&line](const sim::DatagenProgress& p) { line(p); };
  const logs::Status s = sim::generate_dataset(o, report, progress);
  if (tty) std::fprintf(stderr, "\n");
  int written = 0, complete = 0, busy = 0;
  for (const sim::ShardResult& r : report.shards) {
    written += r.state == sim::ShardResult::State::kWritten;
    complete += r.state == sim::ShardResult::State::kAlreadyComplete;
    busy += r.state == sim::ShardResult::State::kBusy;
    if (!quiet || !r.note.empty())
      std::printf("%s: %s, %llu samples%s%s\n", r.spec.path.c_str(), state_name(r.state),
                  static_cast<unsigned long long>(r.samples), r.note.empty() ? "" : "; ",
                  r.note.c_str());
  }
  if (!s.is_ok()) throw CommandError(s.message());
  const double n = report.samples ? static_cast<double>(report.samples) : 1.0;
  std::printf(
      "datagen: %zu shards in %s (%d written, %d already complete, %d busy): %llu scenes (%llu "
      "skipped), %llu samples, %.1f%% positive (strict %.1f%%), %llu execution errors\n",
      report.shards.size(), o.out_dir.c_str(), written, complete, busy,
      static_cast<unsigned long long>(report.scenes),
      static_cast<unsigned long long>(report.skipped_scenes),
      static_cast<unsigned long long>(report.samples), 100.0 * report.positives / n,
      100.0 * report.strict_positives / n, static_cast<unsigned long long>(report.errors));
  if (busy)
    throw CommandError("datagen: " + std::to_string(busy) +
                       " shards are being written by another process; run again when it is done");
}

}  // namespace

void add_datagen_command(CLI::App& app) {
  struct Args {
    sim::DatagenOptions options;
    bool no_arm = false, quiet = false;
    std::vector<std::string> datasets;
    std::string plots_dir;
  };
  auto a = std::make_shared<Args>();
  sim::DatagenOptions& o = a->options;
  CLI::App* cmd = app.add_subcommand(
      "datagen",
      "Generate precondition training data from skill executions in the simulator, in "
      "deterministic, resumable shards of seeds (docs/datagen.md)");
  cmd->add_option("--out,-o", o.out_dir, "folder of the shards (created)");
  cmd->add_option("--first-seed", o.first_seed, "first scene seed")->capture_default_str();
  cmd->add_option("--scenes", o.scenes, "number of scenes (seeds first-seed, first-seed + 1, ...)");
  cmd->add_option("--shard-scenes", o.shard_scenes, "scenes per shard")->capture_default_str();
  cmd->add_option("--shard", o.shards,
                  "write only this shard (0-based index; repeatable; a Slurm array index)");
  cmd->add_option("--workers,-j", o.workers, "worker processes")->capture_default_str();
  cmd->add_option("--params-per-scene", o.scene.params_per_scene,
                  "parameters executed per scene, a seeded sample (0: all)")
      ->capture_default_str();
  cmd->add_flag(
      "--executed-only", o.executed_only,
      "leave out parameters rejected before the approach (default: record them, label 0)");
  cmd->add_option("--scale-min", o.scene.sampler.scale_min, "object scale per principal axis, low")
      ->capture_default_str();
  cmd->add_option("--scale-max", o.scene.sampler.scale_max, "object scale per principal axis, high")
      ->capture_default_str();
  cmd->add_option("--object-points", o.scene.object_points, "object points kept per scene (0: all)")
      ->capture_default_str();
  cmd->add_option("--env-points", o.scene.env_points, "environment points kept per scene (0: all)")
      ->capture_default_str();
  cmd->add_option("--position-noise", o.scene.position_noise,
                  "std. dev. of the fed-back object position (m)")
      ->capture_default_str();
  cmd->add_option("--rotation-noise", o.scene.rotation_noise,
                  "std. dev. of the fed-back object rotation (rad)")
      ->capture_default_str();
  cmd->add_option("--time-limit", o.scene.execution.time_limit, "seconds of HFVC execution at most")
      ->capture_default_str();
  cmd->add_flag("--truth", o.scene.truth, "use the true object and shelf instead of perception");
  cmd->add_flag("--no-arm", a->no_arm, "do not move the Panda (the fingertip alone)");
  cmd->add_flag("--quiet,-q", a->quiet, "no progress line, no per-shard lines");

  CLI::App* stats = cmd->add_subcommand(
      "stats",
      "Success ratio and mean ADD per object, parameter type and wall (Figure 8), ADD "
      "histograms (Figure 9), from a dataset");
  stats->add_option("datasets", a->datasets, "shards, merged logs or folders of them")->required();
  stats->add_option("--plots-dir", a->plots_dir, "write fig8_*.png and fig9_*.png here");
  stats->callback([a] {
    sim::DatagenStats st;
    if (const logs::Status s = sim::dataset_stats(a->datasets, st); !s.is_ok())
      throw CommandError("datagen stats: " + s.message());
    std::fputs(sim::stats_table(st).c_str(), stdout);
    if (a->plots_dir.empty()) return;
    std::vector<std::string> written;
    if (const logs::Status s = sim::write_stats_plots(st, a->plots_dir, &written); !s.is_ok())
      throw CommandError("datagen stats: " + s.message());
    std::printf("wrote %zu plots into %s\n", written.size(), a->plots_dir.c_str());
  });
  cmd->require_subcommand(0, 1);
  cmd->callback([a, stats] {
    if (stats->parsed()) return;
    if (a->options.out_dir.empty()) throw CommandError("datagen: --out is required");
    if (a->options.scenes == 0) throw CommandError("datagen: --scenes must be 1 or more");
    if (!(a->options.scene.execution.time_limit > 0 && a->options.scene.execution.time_limit <= 60))
      throw CommandError("datagen: --time-limit must be in (0, 60] s");
    a->options.scene.with_arm = !a->no_arm;
    a->options.version = PIVOT_VERSION;
    run_datagen(a->options, a->quiet);
  });
}

}  // namespace pivot::tools
