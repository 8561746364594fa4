// `pivot replay LOG` reruns the command a log's /run/info records and compares the new log with the
// old one, message by message per topic; `pivot log diff A B` is the comparison alone
// (docs/logs.md, "Replay").
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "build_info.hpp"
#include "commands.hpp"
#include "pivot/RunInfo.pb.h"
#include "pivot/logs/log_diff.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "run_cli.hpp"

extern char** environ;

namespace pivot::tools {

namespace {

namespace fs = std::filesystem;

// "ABS[,REL]": two finite, non-negative numbers.
logs::Tolerance parse_tolerance(const std::string& text) {
  logs::Tolerance t;
  const std::size_t comma = text.find(',');
  auto number = [&](const std::string& s, double& out) {
    std::size_t used = 0;
    try {
      out = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size() || !std::isfinite(out) || out < 0)
      throw CommandError("--tolerance: expected ABS[,REL], non-negative numbers, got '" + text +
                         "'");
  };
  number(text.substr(0, comma), t.abs);
  if (comma != std::string::npos) number(text.substr(comma + 1), t.rel);
  return t;
}

std::string seconds(std::uint64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9f", static_cast<double>(ns) * 1e-9);
  return buf;
}

// Prints the per-topic summary and the first divergence; true when the logs agree.
bool print_diff(const logs::DiffReport& r, const std::string& a, const std::string& b) {
  for (const auto& [topic, t] : r.topics) {
    std::printf(
        "  %-28s %7llu equal %7llu differing %7llu missing %7llu extra\n", one_line(topic).c_str(),
        static_cast<unsigned long long>(t.equal), static_cast<unsigned long long>(t.differing),
        static_cast<unsigned long long>(t.missing), static_cast<unsigned long long>(t.extra));
  }
  if (!r.first) return true;
  const logs::Divergence& d = *r.first;
  std::fflush(stdout);
  std::printf("first divergence: %s message %llu at %s s, %s: %s (%s) vs %s (%s)\n",
              one_line(d.topic).c_str(), static_cast<unsigned long long>(d.index),
              seconds(d.log_time).c_str(), one_line(d.field).c_str(), one_line(d.a).c_str(),
              one_line(a).c_str(), one_line(d.b).c_str(), one_line(b).c_str());
  std::fflush(stdout);
  return false;
}

// The run identity of a log: its first /run/info message. Errors name the log and what to do.
pivot::RunInfo read_run_info(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw CommandError(path + ": no such file");
  logs::McapReader reader;
  if (const logs::Status s = reader.open(path); !s.is_ok())
    throw CommandError(path + ": " + s.message() + "; to replay it, `pivot log recover " + path +
                       " FIXED.mcap` first and replay FIXED.mcap");
  logs::ReadMessagesOptions only;
  only.topics = {"/run/info"};
  bool found = false, parsed = false;
  pivot::RunInfo info;
  const logs::Status s = reader.read_messages(only, [&](const logs::MessageEvent& e) {
    found = true;
    parsed = info.ParseFromArray(e.message.data.data(), static_cast<int>(e.message.data.size()));
    return false;
  });
  if (!s.is_ok()) throw CommandError(path + ": " + s.message());
  if (!found)
    throw CommandError(path + " has no /run/info: it does not say which command wrote it");
  if (!parsed) throw CommandError(path + ": /run/info does not decode as pivot.RunInfo");
  return info;
}

// Commands that write one log given by --out/-o (`sim` takes a second word).
bool replayable(const std::vector<std::string>& argv) {
  if (argv.size() < 2) return false;
  const std::string& c = argv[1];
  if (c == "sim") return argv.size() > 2 && (argv[2] == "push" || argv[2] == "scene");
  return c == "run" || c == "skill" || c == "demo" || c == "perceive";
}

// The recorded arguments with the log written to `out` and the side outputs (debug images, saved
// scene and task files) left out, so that the rerun touches nothing of the original's.
std::vector<std::string> rerun_arguments(const std::vector<std::string>& argv,
                                         const std::string& out) {
  const std::vector<std::string> outs = {"--out", "-o"};
  const std::vector<std::string> dropped = {"--png-dir", "--save-scene", "--save-task"};
  // 1: `arg` is one of `names` and its value follows; 2: the value is attached (--out=F, -oF).
  auto named = [](const std::string& arg, const std::vector<std::string>& names) {
    for (const std::string& n : names) {
      if (arg == n) return 1;
      const bool attached =
          n.size() == 2 ? arg.size() > 2 && arg.rfind(n, 0) == 0 : arg.rfind(n + "=", 0) == 0;
      if (attached) return 2;
    }
    return 0;
  };
  std::vector<std::string> args;
  bool wrote_out = false;
  for (std::size_t i = 1; i < argv.size(); ++i) {
    if (const int k = named(argv[i], outs)) {
      args.push_back("--out");
      args.push_back(out);
      wrote_out = true;
      i += k == 1 ? 1 : 0;
    } else if (const int k2 = named(argv[i], dropped)) {
      i += k2 == 1 ? 1 : 0;
    } else {
      args.push_back(argv[i]);
    }
  }
  if (!wrote_out) args.insert(args.end(), {"--out", out});
  return args;
}

std::string joined(const std::vector<std::string>& args) {
  std::string s;
  for (const std::string& a : args) s += (s.empty() ? "" : " ") + a;
  return s;
}

// Runs this pivot binary with `args`, its standard output discarded (errors still show); returns
// the exit status (128 + signal when killed).
int run_self(const std::vector<std::string>& args) {
  std::error_code ec;
  const std::string self = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw CommandError("replay: cannot find the pivot binary: " + ec.message());
  std::vector<std::string> all = {self};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  std::fflush(stdout);
  pid_t pid = 0;
  const int err = posix_spawn(&pid, self.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err) throw CommandError("replay: cannot run " + self + ": " + std::strerror(err));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw CommandError(std::string("replay: waitpid: ") + std::strerror(errno));
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string build_text(const pivot::RunInfo& i) {
  std::string s = i.compiler().empty() ? "unknown compiler" : i.compiler();
  s += ", " + (i.build_type().empty() ? std::string("no build type") : i.build_type());
  s += ", commit " +
       (i.git_commit().empty() ? std::string("unknown") : i.git_commit().substr(0, 12));
  if (!i.inference_isa().empty()) s += ", inference " + i.inference_isa();
  return s;
}

struct ReplayArgs {
  std::string log, out, tolerance;
  bool force = false;
};

// The /run/info fields that say where and how a log was made rather than what the run did (the
// command line differs in its output path at least): left out of the comparison. replay checks
// the version before the rerun and prints the build's differences.
logs::DiffOptions diff_options(const std::string& tolerance) {
  logs::DiffOptions o;
  if (!tolerance.empty()) o.tolerance = parse_tolerance(tolerance);
  o.ignore["/run/info"] = {"argv",     "version",    "model_path", "inference_isa",
                           "compiler", "build_type", "git_commit"};
  return o;
}

void replay(const ReplayArgs& a) {
  const logs::DiffOptions options = diff_options(a.tolerance);
  const pivot::RunInfo old = read_run_info(a.log);
  const std::vector<std::string> argv(old.argv().begin(), old.argv().end());
  if (argv.empty())
    throw CommandError(a.log + ": its /run/info records no command line (written by pivot " +
                       (old.version().empty() ? "of an unknown version" : old.version()) +
                       " before logs recorded theirs): rerun '" + old.command() + "' by hand");
  if (!replayable(argv))
    throw CommandError(a.log + ": unknown command '" + joined({argv.begin() + 1, argv.end()}) +
                       "' in /run/info (replay reruns sim push, sim scene, skill, run, demo, "
                       "perceive)");
  const std::string version = build_info().version;
  if (old.version() != version) {
    const std::string what = a.log + " was written by pivot " +
                             (old.version().empty() ? "of an unknown version" : old.version()) +
                             ", this is pivot " + version;
    if (!options.tolerance && !a.force)
      throw CommandError(what +
                         ": another version's log differs by design (--tolerance or --force "
                         "compares anyway)");
    std::fprintf(stderr, "pivot replay: warning: %s\n", one_line(what).c_str());
  }
  // The rerun writes a temporary name, renamed when it completes.
  std::string out = a.out;
  if (out.empty())
    out = (fs::path(a.log).parent_path() / fs::path(a.log).stem()).string() + ".replay.mcap";
  if (fs::weakly_canonical(out) == fs::weakly_canonical(a.log))
    throw CommandError("replay: --out must differ from LOG (the input is never overwritten)");
  const std::string partial = out + ".partial";
  std::error_code ec;
  fs::remove(partial, ec);
  const std::vector<std::string> args = rerun_arguments(argv, partial);
  std::printf("replaying %s: pivot %s\n", one_line(a.log).c_str(), one_line(joined(args)).c_str());
  if (const int rc = run_self(args); rc != 0) {
    fs::remove(partial, ec);
    throw CommandError("replay: the rerun exited with " + std::to_string(rc) + "; nothing written");
  }
  fs::rename(partial, out, ec);
  if (ec) throw CommandError("replay: renaming " + partial + " to " + out + ": " + ec.message());
  const pivot::RunInfo now = read_run_info(out);
  if (build_text(old) != build_text(now))
    std::printf("note: logged by %s; replayed by %s\n", one_line(build_text(old)).c_str(),
                one_line(build_text(now)).c_str());
  logs::DiffReport r;
  if (const logs::Status s = logs::diff_logs(a.log, out, options, r); !s.is_ok())
    throw CommandError("replay: " + s.message());
  const bool same = print_diff(r, a.log, out);
  if (!same) throw CommandError(a.log + ": the replay " + out + " diverged");
  std::printf("%s: replay %s %s\n", one_line(a.log).c_str(), one_line(out).c_str(),
              options.tolerance ? "agrees within the tolerance" : "is identical, bit for bit");
}

}  // namespace

void add_replay_commands(CLI::App& app) {
  auto a = std::make_shared<ReplayArgs>();
  CLI::App* replay_command = app.add_subcommand(
      "replay", "Rerun the command a log records and compare the new log with it, per topic");
  replay_command->add_option("log", a->log, "MCAP log written by a pivot command")->required();
  replay_command->add_option("--out,-o", a->out,
                             "the new log (default: LOG's name with .replay.mcap, beside it)");
  replay_command->add_option("--tolerance", a->tolerance,
                             "ABS[,REL]: numeric fields agree within ABS + REL·max(|a|,|b|) "
                             "(default: bit for bit)");
  replay_command->add_flag("--force", a->force, "compare a log of another pivot version exactly");
  replay_command->callback([a] { replay(*a); });

  struct DiffArgs {
    std::string a, b, tolerance;
  };
  auto d = std::make_shared<DiffArgs>();
  CLI::App* diff = app.get_subcommand("log")->add_subcommand(
      "diff",
      "Compare two logs message by message per topic (/run/info without its provenance: command "
      "line, build, model path); exit 1 at any difference");
  diff->add_option("a", d->a, "first MCAP log")->required();
  diff->add_option("b", d->b, "second MCAP log")->required();
  diff->add_option("--tolerance", d->tolerance,
                   "ABS[,REL]: numeric fields agree within ABS + REL·max(|a|,|b|)");
  diff->callback([d] {
    const logs::DiffOptions o = diff_options(d->tolerance);
    logs::DiffReport r;
    if (const logs::Status s = logs::diff_logs(d->a, d->b, o, r); !s.is_ok())
      throw CommandError("diff: " + s.message());
    if (!print_diff(r, d->a, d->b)) throw CommandError(d->a + " and " + d->b + " differ");
    std::printf("%s and %s agree%s\n", one_line(d->a).c_str(), one_line(d->b).c_str(),
                o.tolerance ? " within the tolerance" : ", bit for bit");
  });
}

}  // namespace pivot::tools
