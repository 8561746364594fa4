// The pivot subcommands: each registers itself on the CLI11 app and runs when chosen.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace CLI {
class App;
}  // namespace CLI

namespace pivot::sim {
struct Scene;
}  // namespace pivot::sim

namespace pivot::logs {
class Recorder;
}  // namespace pivot::logs

namespace pivot::tools {

// Thrown by a subcommand for a user-facing failure; main prints it on one line and exits 1.
struct CommandError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void add_log_commands(CLI::App& app);
// `pivot replay` and `pivot log diff` (cmd_replay.cpp); after add_log_commands.
void add_replay_commands(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_sim_commands(CLI::App& app);
void add_perceive_command(CLI::App& app);
void add_train_command(CLI::App& app);  // cmd_train.cpp

// Captures `scene`, optionally perceives it (printing the estimate beside the truth), optionally
// pushes its object in the contact engine (push_seconds > 0), logs it all to `out` and writes its
// debug images into `png_dir` (if not empty).
// With `with_skill` (and perception), it then executes the best-looking HFVC skill parameter and
// logs the execution from t = 1 s.
void write_scene_log(const pivot::sim::Scene& scene, const std::string& out,
                     const std::string& png_dir, bool with_perception, double push_seconds = 0,
                     bool with_skill = false);

// `pivot sim push` (cmd_push.cpp), and the push itself: the fingertip pushes the scene's first
// object into the shelf at `speed` m/s for `duration` s; every control step is logged from t0_ns,
// and the end state is drawn into png_dir (if not empty).
void add_push_command(CLI::App& sim);
void push_object(const pivot::sim::Scene& scene, pivot::logs::Recorder& rec, std::uint64_t t0_ns,
                 double speed, double duration, const std::string& png_dir = "");

void add_skill_command(CLI::App& app);    // cmd_skill.cpp; skill_run.hpp has its pieces
void add_datagen_command(CLI::App& app);  // cmd_datagen.cpp

// `pivot run` (cmd_run.cpp): the closed task loop, also the main job's last stage.
struct TaskCommandArgs {
  std::string task_file, save_task, mode = "full", model, out = "run.mcap", png_dir;
  std::uint64_t seed = 1;
  int threads = 1, max_skills = 10;
  double budget = 30, softmax_temperature = 0.1, path_cost_weight = 0.0;
  bool truth = false, goal_topples = false;
  // --server: score with a running `pivot serve` (only in pivot-run, which links Fast DDS).
  bool server = false;
  int domain = 0;
  std::string transport = "udp";
  double server_wait = 10, server_timeout = 10;
};
void add_run_command(CLI::App& app);
// Runs the task the arguments name and prints its rounds and outcome (a failed task is not an
// error: the loop ran). Throws CommandError for bad input.
void run_task_command(const TaskCommandArgs& args);

// The scene a command runs on: the scene file when one is named, else one sampled from `seed`.
void scene_from_file_or_seed(const std::string& scene_file, std::uint64_t seed,
                             pivot::sim::Scene& out);
// Opens `path` (creating its folder) and writes the run's identity on /run/info at log time 0, as
// every log pivot writes starts: `command`, `seed`, version, this process's full command line, the
// model EngineScorer loaded last (path, SHA-256, kernel path) if any, and the build (compiler,
// build type, git commit); docs/logs.md.
void open_run_log(pivot::logs::Recorder& rec, const std::string& path, const std::string& command,
                  std::uint64_t seed);

// Prints what `pivot log info` prints.
void print_log_summary(const std::string& path);

}  // namespace pivot::tools
