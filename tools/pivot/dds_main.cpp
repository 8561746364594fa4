// pivot-dds: `pivot-dds serve` and `pivot-dds score`, the precondition server's command line. A
// binary of its own so that `pivot` links neither Fast DDS nor libtorch; `pivot serve ...` and
// `pivot score ...` run it with the same arguments.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "run_cli.hpp"

namespace pivot::tools {
void add_serve_command(CLI::App& app);  // tools/pivot/cmd_serve.cpp
void add_score_command(CLI::App& app);  // tools/pivot/cmd_serve.cpp
}  // namespace pivot::tools

int main(int argc, char** argv) {
  CLI::App app{"pivot-dds: serve the precondition model over DDS, and score scenes against it"};
  app.require_subcommand(1);
  pivot::tools::add_serve_command(app);
  pivot::tools::add_score_command(app);
  return pivot::tools::run_cli(app, argc, argv, "pivot-dds");
}
