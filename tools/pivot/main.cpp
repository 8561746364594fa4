// pivot: one command line for the whole system (`pivot --help`).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string_view>

#include "commands.hpp"
#include "run_cli.hpp"

namespace {

// Runs `binary` from pivot's own folder with the same arguments; returns only on failure.
int run_sibling(const char* binary, char** argv) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::string path = (ec ? std::filesystem::path(argv[0]) : self).parent_path() / binary;
  argv[0] = const_cast<char*>(path.c_str());
  execv(path.c_str(), argv);
  std::fprintf(stderr, "pivot: error: cannot run %s: %s (it is built with pivot)\n", path.c_str(),
               std::strerror(errno));
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  // Commands in binaries of their own, so that `pivot` links neither libtorch nor Fast DDS.
  if (argc > 1) {
    const std::string_view command = argv[1];
    if (command == "train") return run_sibling("pivot-train", argv);
    if (command == "serve" || command == "score") return run_sibling("pivot-dds", argv);
    // The task loop scored by a server needs the DDS client: the same command in pivot-run.
    if (command == "run")
      for (int i = 2; i < argc; ++i)
        if (std::string_view(argv[i]) == "--server") return run_sibling("pivot-run", argv);
  }
  CLI::App app{
      "pivot: contact-rich manipulation in tight spaces (perception, HFVC skills, planner, "
      "simulator, logs)"};
  app.require_subcommand(1);
  pivot::tools::add_demo_command(app);
  pivot::tools::add_log_commands(app);
  pivot::tools::add_replay_commands(app);
  pivot::tools::add_sim_commands(app);
  pivot::tools::add_perceive_command(app);
  pivot::tools::add_skill_command(app);
  pivot::tools::add_datagen_command(app);
  pivot::tools::add_run_command(app);
  // Listed for --help; run_sibling() hands them over before parsing.
  app.add_subcommand("train", "Train the precondition model (libtorch; runs pivot-train)");
  app.add_subcommand("serve", "Serve the precondition model over Fast DDS (runs pivot-dds)");
  app.add_subcommand("score", "Score a scene with a model or a server (runs pivot-dds)");
  // CLI11 would report a mistyped command as a missing one; name it instead.
  if (argc > 1 && argv[1][0] != '-') {
    try {
      (void)app.get_subcommand(argv[1]);
    } catch (const CLI::OptionNotFound&) {
      std::fprintf(stderr, "pivot: unknown command '%s' (see --help)\n", argv[1]);
      return 2;
    }
  }
  return pivot::tools::run_cli(app, argc, argv, "pivot");
}
