// Dataset shards of data generation (datagen.hpp): naming, planning, writing under a temporary
// name, checking finished ones, worker processes, reading samples back.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <new>
#include <sstream>

#include "foxglove/Log.pb.h"
#include "pivot/PreconditionSample.pb.h"
#include "pivot/RunInfo.pb.h"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/mcap_writer.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/datagen.hpp"

namespace pivot::sim {

namespace {

constexpr const char* kSampleTopic = "/train/sample";  // the trainer's (pivot/train/dataset.hpp)
constexpr const char* kSampleSchema = "pivot.PreconditionSample";
constexpr const char* kRunTopic = "/run/info";
constexpr const char* kLogTopic = "/log";
constexpr const char* kFormat = "pivot datagen 1";
constexpr const char* kShardMetadata = "pivot.datagen.shard";

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void stamp(google::protobuf::Timestamp* t, std::uint64_t ns) {
  t->set_seconds(static_cast<std::int64_t>(ns / 1000000000ull));
  t->set_nanos(static_cast<int>(ns % 1000000000ull));
}

void to_message(const DatagenSample& s, pivot::PreconditionSample& m) {
  m.Clear();
  m.set_scene_id(s.scene_id);
  m.mutable_object_xyz()->Add(s.object_xyz.begin(), s.object_xyz.end());
  m.mutable_env_xyz()->Add(s.env_xyz.begin(), s.env_xyz.end());
  m.mutable_param()->Add(s.param.begin(), s.param.end());
  m.set_label(static_cast<std::uint32_t>(s.label));
  if (s.has_reached_delta)
    m.mutable_reached_delta()->Add(s.reached_delta.begin(), s.reached_delta.end());
  m.mutable_object_scale()->Add(s.object_scale.begin(), s.object_scale.end());
  m.set_object_name(s.object_name);
  m.set_parameter_type_name(s.parameter_type);
  m.set_near_wall(s.near_wall);
  m.set_execution_end_name(s.end);
  m.set_add(s.add);
  m.set_position_error(s.position_error);
  m.set_rotation_error(s.rotation_error);
  m.set_strict_label(static_cast<std::uint32_t>(s.strict_label));
  m.set_parameter_index(static_cast<std::uint32_t>(s.parameter_index));
}

template <std::size_t N, typename Repeated>
Status copy_fixed(const Repeated& from, std::array<float, N>& to, const char* name) {
  if (static_cast<std::size_t>(from.size()) != N)
    return Status::error(std::string(name) + " has " + std::to_string(from.size()) +
                         " floats, not " + std::to_string(N));
  std::copy(from.begin(), from.end(), to.begin());
  return Status::ok();
}

Status from_message(const pivot::PreconditionSample& m, bool with_points, DatagenSample& s) {
  s.scene_id = m.scene_id();
  if (with_points) {
    s.object_xyz.assign(m.object_xyz().begin(), m.object_xyz().end());
    s.env_xyz.assign(m.env_xyz().begin(), m.env_xyz().end());
  }
  PIVOT_RETURN_IF_ERROR(copy_fixed(m.param(), s.param, "param"));
  s.label = static_cast<int>(m.label());
  s.strict_label = static_cast<int>(m.strict_label());
  s.has_reached_delta = m.reached_delta_size() != 0;
  if (s.has_reached_delta)
    PIVOT_RETURN_IF_ERROR(copy_fixed(m.reached_delta(), s.reached_delta, "reached_delta"));
  PIVOT_RETURN_IF_ERROR(copy_fixed(m.object_scale(), s.object_scale, "object_scale"));
  s.object_name = m.object_name();
  s.parameter_type = m.parameter_type_name();
  s.end = m.execution_end_name();
  s.near_wall = m.near_wall();
  s.add = m.add();
  s.position_error = m.position_error();
  s.rotation_error = m.rotation_error();
  s.parameter_index = static_cast<int>(m.parameter_index());
  return Status::ok();
}

Status write_log(logs::Recorder& rec, std::uint64_t t, foxglove::Log::Level level,
                 const std::string& text) {
  foxglove::Log log;
  stamp(log.mutable_timestamp(), t);
  log.set_level(level);
  log.set_message(text);
  log.set_name("datagen");
  return rec.write(kLogTopic, log, t);
}

std::string parameter_value(const pivot::RunInfo& info, const std::string& name, bool& found) {
  for (const auto& kv : info.parameters()) {
    if (kv.key() == name) {
      found = true;
      return kv.value();
    }
  }
  found = false;
  return {};
}

// The shard's RunInfo (the first message on /run/info); false when it has none.
Status read_run_info(const std::string& path, pivot::RunInfo& info, bool& found) {
  found = false;
  logs::McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(path));
  logs::ReadMessagesOptions options;
  options.topics = {kRunTopic};
  Status failure;
  PIVOT_RETURN_IF_ERROR(reader.read_messages(options, [&](const logs::MessageEvent& e) {
    found = info.ParseFromArray(e.message.data.data(), static_cast<int>(e.message.data.size()));
    if (!found) failure = Status::error("/run/info does not decode as pivot.RunInfo");
    return false;
  }));
  return failure;
}

// The shard's closing metadata record ({} when it has none).
Status read_shard_metadata(const std::string& path, logs::KeyValueMap& out) {
  out.clear();
  logs::McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(path));
  for (const logs::MetadataIndex& index : reader.metadata_indexes()) {
    if (index.name != kShardMetadata) continue;
    logs::Metadata m;
    PIVOT_RETURN_IF_ERROR(reader.read_metadata(index, m));
    out = m.metadata;
  }
  return Status::ok();
}

std::uint64_t count(const logs::KeyValueMap& m, const char* key) {
  const auto it = m.find(key);
  return it == m.end() ? 0 : std::strtoull(it->second.c_str(), nullptr, 10);
}

// Syncs the folder holding `path`, so that a rename in it survives a power loss.
void sync_folder_of(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    (void)::fsync(fd);
    ::close(fd);
  }
}

// The shard's samples, written through `rec` scene by scene.
Status write_samples(const DatagenOptions& o, const ShardSpec& spec, logs::Recorder& rec,
                     ShardResult& result,
                     const std::function<void(std::uint64_t, std::uint64_t)>& on_scene,
                     StageSeconds* seconds) {
  pivot::PreconditionSample message;
  for (std::uint64_t seed = spec.first_seed; seed < spec.end_seed; ++seed) {
    SceneRun run;
    std::uint64_t samples = 0, positives = 0;
    Status failure;
    PIVOT_RETURN_IF_ERROR(run_scene(
        seed, o.scene, run,
        [&](const SceneRun& r, int k, const ExecutionResult& x) {
          if (!failure.is_ok() || (o.executed_only && x.end == ExecutionEnd::kRejected)) return;
          const DatagenSample s = make_sample(r, k, x);
          to_message(s, message);
          failure = rec.write(kSampleTopic, message, sample_log_time(seed, k));
          ++samples;
          positives += static_cast<std::uint64_t>(s.label);
          result.strict_positives += static_cast<std::uint64_t>(s.strict_label);
        },
        seconds));
    PIVOT_RETURN_IF_ERROR(failure);
    const std::uint64_t t = sample_log_time(seed, 0);
    if (!run.skipped.empty()) {
      ++result.skipped_scenes;
      PIVOT_RETURN_IF_ERROR(
          write_log(rec, t, foxglove::Log::WARNING,
                    "scene " + std::to_string(seed) + " skipped: " + run.skipped));
    }
    for (const std::string& e : run.errors) {
      ++result.errors;
      PIVOT_RETURN_IF_ERROR(
          write_log(rec, t, foxglove::Log::ERROR, "scene " + std::to_string(seed) + ", " + e));
    }
    ++result.scenes;
    result.samples += samples;
    result.positives += positives;
    if (on_scene) on_scene(samples, positives);
  }
  return Status::ok();
}

// Writes the shard to `tmp` (already locked by the caller): run info, samples, closing metadata.
Status write_shard_file(const DatagenOptions& o, const ShardSpec& spec, const std::string& tmp,
                        ShardResult& result,
                        const std::function<void(std::uint64_t, std::uint64_t)>& on_scene,
                        StageSeconds* seconds) {
  logs::FileSink sink;
  PIVOT_RETURN_IF_ERROR(sink.open(tmp, /*sync_on_finish=*/true));
  logs::Recorder rec;
  PIVOT_RETURN_IF_ERROR(rec.open(sink));
  pivot::RunInfo info;
  info.set_command("pivot datagen");
  info.set_seed(spec.first_seed);
  info.set_version(o.version);
  for (const auto& [name, value] : shard_parameters(o, spec)) {
    auto* kv = info.add_parameters();
    kv->set_key(name);
    kv->set_value(value);
  }
  const std::uint64_t t0 = sample_log_time(spec.first_seed, 0);
  stamp(info.mutable_start_time(), t0);
  PIVOT_RETURN_IF_ERROR(rec.write(kRunTopic, info, t0));
  PIVOT_RETURN_IF_ERROR(write_samples(o, spec, rec, result, on_scene, seconds));
  logs::Metadata done{kShardMetadata,
                      {{"first_seed", std::to_string(spec.first_seed)},
                       {"last_seed", std::to_string(spec.end_seed - 1)},
                       {"scenes", std::to_string(result.scenes)},
                       {"skipped_scenes", std::to_string(result.skipped_scenes)},
                       {"samples", std::to_string(result.samples)},
                       {"positives", std::to_string(result.positives)},
                       {"strict_positives", std::to_string(result.strict_positives)},
                       {"errors", std::to_string(result.errors)}}};
  PIVOT_RETURN_IF_ERROR(rec.metadata(done));
  return rec.close();
}

// One line to the parent (whole lines below PIPE_BUF reach a shared pipe unbroken).
void send_line(int fd, std::string line) {
  for (char& c : line)
    if (c == '\n') c = ' ';
  if (line.size() > 3000) line.resize(3000);
  line += '\n';
  const char* p = line.data();
  std::size_t left = line.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

void add_to_report(const ShardResult& r, DatagenReport& report) {
  report.scenes += r.scenes;
  report.skipped_scenes += r.skipped_scenes;
  report.samples += r.samples;
  report.positives += r.positives;
  report.strict_positives += r.strict_positives;
  report.errors += r.errors;
}

std::string shard_done_line(const ShardResult& r) {
  return "d " + std::to_string(r.spec.index) + " " + std::to_string(static_cast<int>(r.state)) +
         " " + std::to_string(r.scenes) + " " + std::to_string(r.skipped_scenes) + " " +
         std::to_string(r.samples) + " " + std::to_string(r.positives) + " " +
         std::to_string(r.strict_positives) + " " + std::to_string(r.errors) + " " + r.note;
}

// A worker process: takes shard positions from the shared counter until none is left.
[[noreturn]] void worker(const DatagenOptions& o, const std::vector<ShardSpec>& specs,
                         std::atomic<std::uint64_t>& next, int fd) {
  while (true) {
    const std::uint64_t i = next.fetch_add(1);
    if (i >= specs.size()) break;
    ShardResult r;
    const Status s = write_shard(o, specs[i], r, [&](std::uint64_t samples, std::uint64_t pos) {
      send_line(fd, "s " + std::to_string(samples) + " " + std::to_string(pos));
    });
    if (!s.is_ok()) {
      send_line(fd, "e " + std::to_string(i) + " " + s.message());
      ::_exit(1);
    }
    send_line(fd, shard_done_line(r));
  }
  ::_exit(0);
}

// Applies one worker line to the report and progress (a shard's error into shard_errors, by shard
// index); false for a line it does not know.
bool apply_line(const std::string& line, const std::vector<ShardSpec>& specs, DatagenReport& report,
                DatagenProgress& progress, std::map<std::uint64_t, std::string>& shard_errors) {
  std::istringstream in(line);
  char kind = 0;
  in >> kind;
  if (kind == 's') {
    std::uint64_t samples = 0, positives = 0;
    in >> samples >> positives;
    ++progress.scenes_done;
    ++progress.scenes_run;
    progress.samples += samples;
    progress.samples_run += samples;
    progress.positives += positives;
    return bool(in);
  }
  if (kind == 'e') {
    std::uint64_t i = 0;
    in >> i;
    std::string message;
    std::getline(in, message);
    if (i < specs.size()) shard_errors[specs[i].index] = message.substr(message.empty() ? 0 : 1);
    return bool(in) || !message.empty();
  }
  if (kind != 'd') return false;
  std::uint64_t index = 0;
  int state = 0;
  ShardResult r;
  in >> index >> state >> r.scenes >> r.skipped_scenes >> r.samples >> r.positives >>
      r.strict_positives >> r.errors;
  if (!in) return false;
  std::getline(in, r.note);
  if (!r.note.empty()) r.note.erase(0, 1);
  r.state = static_cast<ShardResult::State>(state);
  for (const ShardSpec& s : specs)
    if (s.index == index) r.spec = s;
  if (r.state == ShardResult::State::kAlreadyComplete) {
    progress.scenes_done += r.scenes;
    progress.samples += r.samples;
    progress.positives += r.positives;
  }
  ++progress.shards_done;
  report.shards.push_back(r);
  return true;
}

Status generate_in_workers(const DatagenOptions& o, const std::vector<ShardSpec>& specs,
                           DatagenReport& report, DatagenProgress& progress,
                           const ProgressCallback& on_progress) {
  // The next shard to take, shared by the workers (a lock-free atomic works across processes).
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
  void* shared = ::mmap(nullptr, sizeof(std::atomic<std::uint64_t>), PROT_READ | PROT_WRITE,
                        MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (shared == MAP_FAILED) return Status::error(std::string("mmap: ") + std::strerror(errno));
  auto* next = new (shared) std::atomic<std::uint64_t>(0);
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    ::munmap(shared, sizeof *next);
    return Status::error(std::string("pipe: ") + std::strerror(errno));
  }
  const int workers = std::min<int>(o.workers, static_cast<int>(specs.size()));
  std::vector<pid_t> children;
  std::fflush(nullptr);
  for (int w = 0; w < workers; ++w) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(fds[0]);
      worker(o, specs, *next, fds[1]);
    }
    if (pid > 0) children.push_back(pid);
  }
  ::close(fds[1]);
  std::string first_error;
  std::map<std::uint64_t, std::string> shard_errors;
  if (children.empty()) first_error = std::string("fork: ") + std::strerror(errno);
  FILE* in = ::fdopen(fds[0], "r");
  char* buffer = nullptr;
  std::size_t capacity = 0;
  while (in && ::getline(&buffer, &capacity, in) > 0) {
    std::string line(buffer);
    if (!line.empty() && line.back() == '\n') line.pop_back();
    if (!apply_line(line, specs, report, progress, shard_errors) && first_error.empty())
      first_error = "a worker sent \"" + line + "\"";
    if (on_progress) on_progress(progress);
  }
  std::free(buffer);
  if (in) std::fclose(in);
  for (pid_t pid : children) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (WIFSIGNALED(status) && first_error.empty())
      first_error = "worker " + std::to_string(pid) + " was killed by signal " +
                    std::to_string(WTERMSIG(status)) + "; run again to redo its shard";
    if (WIFEXITED(status) && WEXITSTATUS(status) != 0 && first_error.empty())
      first_error = "worker " + std::to_string(pid) + " exited with status " +
                    std::to_string(WEXITSTATUS(status));
  }
  ::munmap(shared, sizeof *next);
  // The lowest shard's error first, whichever worker reported first.
  if (!shard_errors.empty()) {
    const auto& [index, message] = *shard_errors.begin();
    const std::string more = shard_errors.size() > 1
                                 ? " (and " + std::to_string(shard_errors.size() - 1) + " more)"
                                 : "";
    return Status::error("datagen: shard " + std::to_string(index) + ": " + message + more);
  }
  if (!first_error.empty()) return Status::error("datagen: " + first_error);
  return Status::ok();
}

}  // namespace

std::string shard_file_name(std::uint64_t first_seed, std::uint64_t end_seed) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "seeds-%012llu-%012llu.mcap",
                static_cast<unsigned long long>(first_seed),
                static_cast<unsigned long long>(end_seed - 1));
  return buf;
}

Status plan_shards(const DatagenOptions& o, std::vector<ShardSpec>& out) {
  out.clear();
  if (o.out_dir.empty()) return Status::error("datagen: no output folder");
  if (o.scenes == 0) return Status::error("datagen: no scenes (the range needs 1 or more)");
  if (o.shard_scenes == 0) return Status::error("datagen: shard_scenes must be 1 or more");
  if (o.workers < 1) return Status::error("datagen: workers must be 1 or more");
  if (o.first_seed > kMaxSeed || o.scenes > kMaxSeed - o.first_seed)
    return Status::error("datagen: seeds past " + std::to_string(kMaxSeed) +
                         " do not fit the log time (seed x 1e6 ns)");
  PIVOT_RETURN_IF_ERROR(check_scene_options(o.scene).with_context("datagen"));
  const std::uint64_t count = (o.scenes + o.shard_scenes - 1) / o.shard_scenes;
  std::vector<std::uint64_t> wanted = o.shards;
  std::sort(wanted.begin(), wanted.end());
  wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());
  if (wanted.empty())
    for (std::uint64_t i = 0; i < count; ++i) wanted.push_back(i);
  for (std::uint64_t i : wanted) {
    if (i >= count)
      return Status::error("datagen: shard " + std::to_string(i) + " is past the last one (" +
                           std::to_string(count) + " shards of " + std::to_string(o.shard_scenes) +
                           " scenes cover " + std::to_string(o.scenes) + " scenes)");
    ShardSpec s;
    s.index = i;
    s.first_seed = o.first_seed + i * o.shard_scenes;
    s.end_seed = std::min(s.first_seed + o.shard_scenes, o.first_seed + o.scenes);
    s.path =
        (std::filesystem::path(o.out_dir) / shard_file_name(s.first_seed, s.end_seed)).string();
    out.push_back(s);
  }
  return Status::ok();
}

std::vector<std::pair<std::string, std::string>> shard_parameters(const DatagenOptions& o,
                                                                  const ShardSpec& s) {
  const SceneRunOptions& r = o.scene;
  std::string objects;
  for (const std::string& name : r.sampler.objects) objects += (objects.empty() ? "" : ",") + name;
  std::string placements;
  for (Placement p : r.sampler.placements)
    placements +=
        std::string(placements.empty() ? "" : ",") + (p == Placement::kNearWall ? "near-wall"
                                                      : p == Placement::kCorner ? "corner"
                                                                                : "middle");
  return {{"format", kFormat},
          {"first_seed", std::to_string(s.first_seed)},
          {"last_seed", std::to_string(s.end_seed - 1)},
          {"params_per_scene", std::to_string(r.params_per_scene)},
          {"executed_only", o.executed_only ? "true" : "false"},
          {"objects", objects.empty() ? "all" : objects},
          {"placements", placements},
          {"random_shelf", r.sampler.random_shelf ? "true" : "false"},
          {"scale_min", number(r.sampler.scale_min)},
          {"scale_max", number(r.sampler.scale_max)},
          {"truth", r.truth ? "true" : "false"},
          {"with_arm", r.with_arm ? "true" : "false"},
          {"position_noise", number(r.position_noise)},
          {"rotation_noise", number(r.rotation_noise)},
          {"time_limit", number(r.execution.time_limit)},
          {"object_points", std::to_string(r.object_points)},
          {"env_points", std::to_string(r.env_points)},
          {"voxel_size", number(r.capture.voxel_size)}};
}

Status check_shard(const DatagenOptions& o, const ShardSpec& spec, bool& complete,
                   std::string& why_not) {
  complete = false;
  why_not.clear();
  std::error_code ec;
  if (!std::filesystem::exists(spec.path, ec)) {
    why_not = "missing";
    return Status::ok();
  }
  if (const Status v = logs::validate_mcap(spec.path); !v.is_ok()) {
    why_not = "invalid (" + v.message() + ")";
    return Status::ok();
  }
  pivot::RunInfo info;
  bool found = false;
  PIVOT_RETURN_IF_ERROR(read_run_info(spec.path, info, found).with_context(spec.path));
  if (!found || info.command() != "pivot datagen")
    return Status::error(spec.path + " is not a datagen shard (no pivot datagen /run/info); " +
                         "move it away or write to another folder");
  for (const auto& [name, value] : shard_parameters(o, spec)) {
    const std::string have = parameter_value(info, name, found);
    if (!found || have != value)
      return Status::error(spec.path + " was made with " + name + " = " +
                           (found ? have : "(none)") + ", not " + value +
                           "; use the same options or another output folder");
  }
  logs::KeyValueMap done;
  PIVOT_RETURN_IF_ERROR(read_shard_metadata(spec.path, done).with_context(spec.path));
  if (done.empty()) {
    why_not = "no closing " + std::string(kShardMetadata) + " record";
    return Status::ok();
  }
  complete = true;
  return Status::ok();
}

Status write_shard(const DatagenOptions& o, const ShardSpec& spec, ShardResult& result,
                   const std::function<void(std::uint64_t, std::uint64_t)>& on_scene,
                   StageSeconds* seconds) {
  result = ShardResult{};
  result.spec = spec;
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(spec.path).parent_path(), ec);
  const std::string tmp = spec.path + ".tmp";
  const int lock = ::open(tmp.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock < 0) return Status::error("cannot create " + tmp + ": " + std::strerror(errno));
  if (::flock(lock, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock);
    result.state = ShardResult::State::kBusy;
    result.note = "another process is writing " + tmp;
    return Status::ok();
  }
  // Checked with the lock held, so that a writer that has just finished is seen.
  bool complete = false;
  std::string why_not;
  const Status checked = check_shard(o, spec, complete, why_not);
  if (!checked.is_ok() || complete) {
    if (complete) {
      logs::KeyValueMap done;
      (void)read_shard_metadata(spec.path, done);
      result.state = ShardResult::State::kAlreadyComplete;
      result.scenes = count(done, "scenes");
      result.skipped_scenes = count(done, "skipped_scenes");
      result.samples = count(done, "samples");
      result.positives = count(done, "positives");
      result.strict_positives = count(done, "strict_positives");
      result.errors = count(done, "errors");
    }
    ::unlink(tmp.c_str());
    ::close(lock);
    return checked;
  }
  struct stat st {};
  if (::fstat(lock, &st) == 0 && st.st_size > 0)
    result.note = "redone: a partial shard left by a stopped writer";
  else if (why_not != "missing")
    result.note = "redone: the shard was " + why_not;
  Status s = write_shard_file(o, spec, tmp, result, on_scene, seconds);
  if (s.is_ok() && ::rename(tmp.c_str(), spec.path.c_str()) != 0)
    s = Status::error("cannot rename " + tmp + " to " + spec.path + ": " + std::strerror(errno));
  if (s.is_ok())
    sync_folder_of(spec.path);
  else
    ::unlink(tmp.c_str());
  ::close(lock);
  return s;
}

Status generate_dataset(const DatagenOptions& o, DatagenReport& report,
                        const ProgressCallback& on_progress) {
  report = DatagenReport{};
  std::vector<ShardSpec> specs;
  PIVOT_RETURN_IF_ERROR(plan_shards(o, specs));
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (ec) return Status::error("datagen: cannot create " + o.out_dir + ": " + ec.message());
  DatagenProgress progress;
  progress.shards_total = specs.size();
  for (const ShardSpec& s : specs) progress.scenes_total += s.end_seed - s.first_seed;
  if (on_progress) on_progress(progress);
  if (o.workers > 1 && specs.size() > 1) {
    const Status s = generate_in_workers(o, specs, report, progress, on_progress);
    std::sort(
        report.shards.begin(), report.shards.end(),
        [](const ShardResult& a, const ShardResult& b) { return a.spec.index < b.spec.index; });
    for (const ShardResult& r : report.shards) add_to_report(r, report);
    return s;
  }
  for (const ShardSpec& spec : specs) {
    ShardResult r;
    const auto on_scene = [&](std::uint64_t samples, std::uint64_t pos) {
      ++progress.scenes_done;
      ++progress.scenes_run;
      progress.samples += samples;
      progress.samples_run += samples;
      progress.positives += pos;
      if (on_progress) on_progress(progress);
    };
    PIVOT_RETURN_IF_ERROR(write_shard(o, spec, r, on_scene)
                              .with_context("datagen: shard " + std::to_string(spec.index)));
    if (r.state == ShardResult::State::kAlreadyComplete) {
      progress.scenes_done += r.scenes;
      progress.samples += r.samples;
      progress.positives += r.positives;
    }
    ++progress.shards_done;
    if (on_progress) on_progress(progress);
    add_to_report(r, report);
    report.shards.push_back(r);
  }
  return Status::ok();
}

Status read_datagen_samples(const std::string& path,
                            const std::function<bool(DatagenSample&&)>& on_sample,
                            bool with_points) {
  logs::McapReader reader;
  PIVOT_RETURN_IF_ERROR(reader.open(path).with_context(path));
  bool have_channel = false;
  for (const auto& [id, c] : reader.channels()) {
    if (c.topic != kSampleTopic) continue;
    const auto schema = reader.schemas().find(c.schema_id);
    const std::string type = schema == reader.schemas().end() ? "no schema" : schema->second.name;
    if (type != kSampleSchema)
      return Status::error(path + ": channel " + std::string(kSampleTopic) + " carries " + type +
                           ", not " + kSampleSchema);
    have_channel = true;
  }
  if (!have_channel) return Status::error(path + ": no channel on " + std::string(kSampleTopic));
  logs::ReadMessagesOptions options;
  options.topics = {kSampleTopic};
  pivot::PreconditionSample message;
  Status failure;
  std::uint64_t index = 0;
  const auto on_message = [&](const logs::MessageEvent& e) {
    const std::string where = path + ": message " + std::to_string(index++);
    if (!message.ParseFromArray(e.message.data.data(), static_cast<int>(e.message.data.size()))) {
      failure = Status::error(where + " does not decode as " + std::string(kSampleSchema));
      return false;
    }
    DatagenSample s;
    failure = from_message(message, with_points, s).with_context(where);
    return failure.is_ok() && on_sample(std::move(s));
  };
  PIVOT_RETURN_IF_ERROR(reader.read_messages(options, on_message).with_context(path));
  return failure;
}

}  // namespace pivot::sim
