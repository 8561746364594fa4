// pivot-train: `pivot train` in a binary of its own, so that `pivot` itself (and every runtime path
// it serves) never links libtorch. `pivot train ...` runs this binary with the same arguments.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "run_cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pivot train: train the precondition model (libtorch)"};
  app.name("pivot");
  app.require_subcommand(1);
  pivot::tools::add_train_command(app);
  return pivot::tools::run_cli(app, argc, argv, "pivot");
}
