// pivot: one command line for the whole system (`pivot --help`).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "pivot: contact-rich manipulation in tight spaces (perception, HFVC skills, planner, "
      "simulator, logs)"};
  app.require_subcommand(1);
  pivot::tools::add_demo_command(app);
  pivot::tools::add_log_commands(app);
  pivot::tools::add_sim_commands(app);
  pivot::tools::add_perceive_command(app);
  // CLI11 would report a mistyped command as a missing one; name it instead.
  if (argc > 1 && argv[1][0] != '-') {
    try {
      (void)app.get_subcommand(argv[1]);
    } catch (const CLI::OptionNotFound&) {
      std::fprintf(stderr, "pivot: unknown command '%s' (see --help)\n", argv[1]);
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "pivot: %s (see --help)\n", e.what());
    return e.get_exit_code() ? e.get_exit_code() : 2;
  } catch (const pivot::tools::CommandError& e) {
    std::fprintf(stderr, "pivot: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pivot: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
