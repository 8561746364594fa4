// Parsing and running a pivot command line the same way in every pivot binary: `--help` prints
// and exits 0, a usage error is one line naming the program and exits with CLI11's code, a
// CommandError is one "NAME: error: ..." line and exits 1.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "commands.hpp"

namespace pivot::tools {

inline int run_cli(CLI::App& app, int argc, char** argv, const char* name) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", name, e.what());
    return e.get_exit_code() ? e.get_exit_code() : 2;
  } catch (const CommandError& e) {
    std::fprintf(stderr, "%s: error: %s\n", name, e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", name, e.what());
    return 1;
  }
  return 0;
}

}  // namespace pivot::tools
