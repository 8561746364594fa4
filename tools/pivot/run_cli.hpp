// Parsing and running a pivot command line the same way in every pivot binary: `--help` prints
// and exits 0, a usage error is one line naming the program and exits with CLI11's code, a
// CommandError is one "NAME: error: ..." line and exits 1.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <string_view>

#include "commands.hpp"

namespace pivot::tools {

// `text` on one printable line: control characters and bytes that are not UTF-8 become escapes
// (\n, \xNN), so nothing read from a file can break the line or write raw bytes to a terminal.
inline std::string one_line(std::string_view text) {
  std::string out;
  auto escape = [&](unsigned char c) {
    static constexpr char kHex[] = "0123456789abcdef";
    if (c == '\n') return void(out += "\\n");
    if (c == '\r') return void(out += "\\r");
    if (c == '\t') return void(out += "\\t");
    out += "\\x";
    out += kHex[c >> 4];
    out += kHex[c & 15];
  };
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      if (c < 0x20 || c == 0x7f)
        escape(c);
      else
        out += static_cast<char>(c);
      ++i;
      continue;
    }
    // A well-formed UTF-8 sequence passes through whole; anything else is escaped byte by byte.
    const std::size_t n = c >= 0xf0 && c < 0xf5 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 && c < 0xe0 ? 2 : 0;
    bool ok = n > 0 && c < 0xf5 && i + n <= text.size();
    for (std::size_t k = 1; ok && k < n; ++k)
      ok = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
    if (ok) {
      out.append(text.substr(i, n));
      i += n;
    } else {
      escape(c);
      ++i;
    }
  }
  return out;
}

inline int run_cli(CLI::App& app, int argc, char** argv, const char* name) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", name, one_line(e.what()).c_str());
    return e.get_exit_code() ? e.get_exit_code() : 2;
  } catch (const CommandError& e) {
    std::fprintf(stderr, "%s: error: %s\n", name, one_line(e.what()).c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", name, one_line(e.what()).c_str());
    return 1;
  }
  return 0;
}

}  // namespace pivot::tools
