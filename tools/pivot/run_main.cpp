// pivot-run: `pivot run --server` in a binary of its own, so that `pivot` itself never links Fast
// DDS. `pivot run ... --server ...` runs this binary with the same arguments.
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "run_cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pivot run: the task loop scored by a precondition server (Fast DDS)"};
  app.name("pivot");
  app.require_subcommand(1);
  pivot::tools::add_run_command(app);
  return pivot::tools::run_cli(app, argc, argv, "pivot");
}
