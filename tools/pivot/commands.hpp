// The pivot subcommands: each registers itself on the CLI11 app and runs when chosen.
#pragma once

#include <stdexcept>
#include <string>

namespace CLI {
class App;
}  // namespace CLI

namespace pivot::sim {
struct Scene;
}  // namespace pivot::sim

namespace pivot::tools {

// Thrown by a subcommand for a user-facing failure; main prints it on one line and exits 1.
struct CommandError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void add_log_commands(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_sim_commands(CLI::App& app);
void add_perceive_command(CLI::App& app);

// Captures `scene`, optionally perceives it (printing the estimate beside the truth), logs it all
// to `out` and writes its debug images into `png_dir` (if not empty).
void write_scene_log(const pivot::sim::Scene& scene, const std::string& out,
                     const std::string& png_dir, bool with_perception);

// Prints what `pivot log info` prints.
void print_log_summary(const std::string& path);

}  // namespace pivot::tools
