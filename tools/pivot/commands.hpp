// The pivot subcommands: each registers itself on the CLI11 app and runs when chosen.
#pragma once

#include <stdexcept>
#include <string>

namespace CLI {
class App;
}  // namespace CLI

namespace pivot::tools {

// Thrown by a subcommand for a user-facing failure; main prints it on one line and exits 1.
struct CommandError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void add_log_commands(CLI::App& app);
void add_demo_command(CLI::App& app);

// Prints what `pivot log info` prints.
void print_log_summary(const std::string& path);

}  // namespace pivot::tools
