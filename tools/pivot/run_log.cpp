// The pieces every pivot binary that writes a run log shares (commands.hpp): the scene a command
// runs on, and the log's opening /run/info.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "build_info.hpp"
#include "commands.hpp"
#include "engine_scorer.hpp"
#include "pivot/RunInfo.pb.h"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::tools {

namespace {

void check(const logs::Status& s, const std::string& what) {
  if (!s.is_ok()) throw CommandError(what + ": " + s.message());
}

// This process's command line as the kernel holds it (every pivot binary, whichever main ran;
// pivot-run's argv[0] is pivot-run's path). Empty where /proc is not mounted.
std::vector<std::string> command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> argv;
  for (std::size_t start = 0; start < all.size();) {
    const std::size_t end = all.find('\0', start);
    argv.push_back(all.substr(start, end == std::string::npos ? std::string::npos : end - start));
    start = end == std::string::npos ? all.size() : end + 1;
  }
  return argv;
}

}  // namespace

void scene_from_file_or_seed(const std::string& scene_file, std::uint64_t seed, sim::Scene& out) {
  if (scene_file.empty())
    check(sim::sample_scene(seed, {}, out), "sampling a scene");
  else
    check(sim::load_scene(scene_file, out), "scene");
}

void open_run_log(logs::Recorder& rec, const std::string& path, const std::string& command,
                  std::uint64_t seed) {
  if (const auto dir = std::filesystem::path(path).parent_path(); !dir.empty())
    std::filesystem::create_directories(dir);
  check(rec.open(path), "log");
  // The run's identity first: what made this log, from which seed (log time, never wall clock).
  // What reruns it (the command line, the model's content) and which build wrote it.
  pivot::RunInfo info;
  info.set_command(command);
  info.set_seed(seed);
  info.set_version(PIVOT_VERSION);
  info.mutable_start_time();
  // No folder of this machine in the log: the program and the model by file name.
  std::vector<std::string> argv = command_line();
  if (!argv.empty()) argv[0] = std::filesystem::path(argv[0]).filename().string();
  for (const std::string& arg : argv) info.add_argv(arg);
  if (const LoadedModel& model = loaded_model(); !model.path.empty()) {
    info.set_model_path(std::filesystem::path(model.path).filename().string());
    info.set_model_sha256(model.sha256);
    info.set_inference_isa(model.isa);
  }
  const BuildInfo& build = build_info();
  info.set_compiler(build.compiler);
  info.set_build_type(build.build_type);
  info.set_git_commit(build.git_commit);
  check(rec.write("/run/info", info, 0), "log");
}

}  // namespace pivot::tools
