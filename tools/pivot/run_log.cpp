// The pieces every pivot binary that writes a run log shares (commands.hpp): the scene a command
// runs on, and the log's opening /run/info.
#include <filesystem>

#include "commands.hpp"
#include "pivot/RunInfo.pb.h"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::tools {

namespace {

void check(const logs::Status& s, const std::string& what) {
  if (!s.is_ok()) throw CommandError(what + ": " + s.message());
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
  pivot::RunInfo info;
  info.set_command(command);
  info.set_seed(seed);
  info.set_version(PIVOT_VERSION);
  info.mutable_start_time();
  check(rec.write("/run/info", info, 0), "log");
}

}  // namespace pivot::tools
