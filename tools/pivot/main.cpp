// pivot: one command line for the whole system (`pivot --help`).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"pivot: contact-rich manipulation in tight spaces (perception, HFVC skills, planner, simulator, logs)"};
  app.require_subcommand(1);
  pivot::tools::add_demo_command(app);
  pivot::tools::add_log_commands(app);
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
