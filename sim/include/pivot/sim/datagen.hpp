// Data generation for the precondition model (docs/datagen.md): for each scene of a seed range,
// sample it (objects scaled per principal axis, appendix B.4), capture it with the noisy rig,
// perceive it, generate the HFVC parameters from the estimate (B.1), execute them in the contact
// engine from the true state with the estimate as the skill's model (B.3), and write one
// pivot.PreconditionSample per execution into MCAP shards, one shard per block of seeds.
//
// Shards are deterministic (the same seeds and options give the same bytes, whatever the number of
// worker processes: log time comes from seeds and indices, never from a clock) and resumable (a
// shard appears under its name only once complete; a finished one that validates is skipped).
//
// Frames and units: world W, metres, radians, seconds; log time in nanoseconds.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pivot/hfvc_execution.hpp"
#include "pivot/logs/status.hpp"
#include "pivot/perception.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::sim {

using logs::Status;

// --- labels --------------------------------------------------------------------------------------

// The two labels every sample carries, each read from an ExecutionResult here and nowhere else.
// label_of: the label the model trains on, the executor's precondition_satisfied.
[[nodiscard]] bool label_of(const ExecutionResult& result);
// strict_label_of: reached within kStrictPositionTolerance and kStrictRotationTolerance of the
// subgoal and in its stable pose (from position_error, rotation_error, same_stable_pose).
inline constexpr double kStrictPositionTolerance = 0.015;                // m
inline constexpr double kStrictRotationTolerance = 0.17453292519943295;  // rad (10°)
[[nodiscard]] bool strict_label_of(const ExecutionResult& result);

// Whether the scene's first object (its true primitive) starts within `gap` metres of a wall's
// patch: a side wall, the back wall or a divider, not the floor (Figure 8's "near a wall").
[[nodiscard]] bool object_near_wall(const Scene& scene, double gap = 0.01);

// --- one scene -----------------------------------------------------------------------------------

struct SceneRunOptions {
  SamplerOptions sampler;  // scale_min, scale_max: the appendix's [0.6, 1.3] per principal axis
  CaptureOptions capture = single_thread_capture();
  bool truth = false;           // take the true primitive and planes instead of perceiving
  int params_per_scene = 0;     // 0: every generated parameter; else a seeded sample of this many
  bool with_arm = true;         // the Panda follows the fingertip by IK
  double position_noise = 0.0;  // m, of the pose fed back to the skill (0: as execution today)
  double rotation_noise = 0.0;  // rad
  ExecutionOptions execution;
  // Points kept per scene for the samples (a seeded uniform subset; 0 keeps all). The trainer
  // draws 256 of each per use.
  int object_points = 1024, env_points = 2048;

  // Processes, not threads, run scenes in parallel: one ray-casting thread and BVH builds on the
  // calling thread (Embree "threads=1"), so N workers keep to N cores.
  static CaptureOptions single_thread_capture() {
    CaptureOptions c;
    c.threads = 1;
    c.embree_config = "threads=1";
    return c;
  }
};

// One scene's inputs to its executions. Copyable and movable.
struct SceneRun {
  Scene scene;
  ObjectPrimitive object;                  // the estimate (the truth with options.truth)
  std::vector<EnvironmentPlane> planes;    // likewise
  std::vector<float> object_xyz, env_xyz;  // the kept points, x, y, z interleaved, world frame
  std::vector<HfvcParameter> parameters;   // generated from the estimate
  std::vector<int> chosen;                 // indices into parameters, in the order they run
  bool near_wall = false;
  std::string skipped;              // why the scene ran nothing (sampling, perception, no
                                    // parameters); empty otherwise
  std::vector<std::string> errors;  // executions that failed as errors (a robot failure)
};

// Errors (named): params_per_scene < 0, negative or non-finite noise, negative point counts, a
// scale range that is not 0 < min <= max.
[[nodiscard]] Status check_scene_options(const SceneRunOptions& options);

// Wall-clock seconds per stage, for benchmarks only (never written to a shard).
struct StageSeconds {
  double scene = 0, capture = 0, perception = 0, parameters = 0, execution = 0, writing = 0;
};

// Called after each execution: k is its position in run.chosen.
using ExecutionCallback =
    std::function<void(const SceneRun& run, int k, const ExecutionResult& result)>;

// Runs one scene: samples it from `seed`, captures and perceives it (or takes its truth),
// generates the parameters from the estimate, chooses them (all in index order, or
// options.params_per_scene of them by a shuffle seeded with `seed`: the choice bench_skill makes)
// and executes each on a fresh SimSkillRobot of the true scene whose observations are given in
// the estimate's frame. A scene that cannot be sampled or perceived, or has no parameters, sets
// out.skipped; an execution that returns an error is listed in out.errors; neither is an error.
// Errors: bad options (named), a robot that cannot be built.
[[nodiscard]] Status run_scene(std::uint64_t seed, const SceneRunOptions& options, SceneRun& out,
                               const ExecutionCallback& on_execution,
                               StageSeconds* seconds = nullptr);

// --- samples -------------------------------------------------------------------------------------

// Everything one stored pivot.PreconditionSample holds (logs/proto/pivot/PreconditionSample.proto).
// Copyable and movable.
struct DatagenSample {
  std::uint64_t scene_id = 0;  // the scene's seed
  std::vector<float> object_xyz, env_xyz;
  std::array<float, 12> param{};  // encode_parameter (pivot/parameter_encoding.hpp)
  int label = 0, strict_label = 0;
  bool has_reached_delta = false;
  std::array<float, 3> reached_delta{};  // dx, dy (m), dyaw (rad): reached pose from the subgoal
  std::array<float, 3> object_scale{1, 1, 1};
  std::string object_name, parameter_type, end;  // parameter_type_name, execution_end_name
  bool near_wall = false;
  double add = 0, position_error = 0, rotation_error = 0;  // m, m, rad
  int parameter_index = 0;
};

// The sample of execution k of `run`: the kept points, q relative to the kept object points'
// centroid, both labels, the reached delta (world x, y and yaw about z of the reached pose from
// the subgoal), the object's scale and name, type, wall, end and errors.
[[nodiscard]] DatagenSample make_sample(const SceneRun& run, int k, const ExecutionResult& result);

// Log time of execution k of scene `seed` in a shard: seed · 10⁶ + k nanoseconds (one scene per
// millisecond of log time), so a dataset's samples are in (seed, k) order in any shard or merge.
[[nodiscard]] constexpr std::uint64_t sample_log_time(std::uint64_t seed, int k) {
  return seed * 1000000ull + static_cast<std::uint64_t>(k);
}
inline constexpr std::uint64_t kMaxSeed = 18000000000000ull;  // keeps seed · 10⁶ in 64 bits

// --- shards --------------------------------------------------------------------------------------

struct DatagenOptions {
  std::string out_dir;
  std::uint64_t first_seed = 1;
  std::uint64_t scenes = 0;           // the range is [first_seed, first_seed + scenes)
  std::uint64_t shard_scenes = 10;    // seeds per shard (the last shard may hold fewer)
  std::vector<std::uint64_t> shards;  // only these shard indices (0-based); empty: all
  int workers = 1;                    // processes
  bool executed_only = false;         // leave out executions rejected before the approach
  SceneRunOptions scene;
  std::string version;  // of the program, recorded in each shard's /run/info
};

struct ShardSpec {
  std::uint64_t index = 0;
  std::uint64_t first_seed = 0, end_seed = 0;  // seeds [first_seed, end_seed)
  std::string path;                            // out_dir / shard_file_name
};

// "seeds-000000000001-000000000010.mcap" for seeds 1 … 10 (first and last, 12 digits, so that
// name order is seed order).
[[nodiscard]] std::string shard_file_name(std::uint64_t first_seed, std::uint64_t end_seed);

// The shards the options ask for, in index order. Errors (named): no scenes, shard_scenes 0,
// seeds past kMaxSeed, a shard index past the last, workers < 1, params_per_scene < 0, negative
// noise or point counts, an empty out_dir.
[[nodiscard]] Status plan_shards(const DatagenOptions& options, std::vector<ShardSpec>& out);

// The run parameters a shard records in its pivot.RunInfo (name → value text), and that a
// finished shard must match to be skipped.
[[nodiscard]] std::vector<std::pair<std::string, std::string>> shard_parameters(
    const DatagenOptions& options, const ShardSpec& shard);

// Whether spec.path is a finished shard of these options: complete and valid (validate_mcap) with
// equal run parameters. Not complete (with the reason in why_not): missing, or invalid.
// Error: a valid shard made with other parameters (named), so that it is never overwritten.
[[nodiscard]] Status check_shard(const DatagenOptions& options, const ShardSpec& spec,
                                 bool& complete, std::string& why_not);

struct ShardResult {
  ShardSpec spec;
  enum class State { kWritten, kAlreadyComplete, kBusy } state = State::kWritten;
  std::uint64_t scenes = 0, skipped_scenes = 0, samples = 0, positives = 0, strict_positives = 0,
                errors = 0;
  std::string note;  // why an existing file was redone, or who holds a busy one
};

// Progress events (counts so far, over every worker). scenes_done and samples include shards
// found complete; scenes_run and samples_run only what this call ran (for a rate).
struct DatagenProgress {
  std::uint64_t scenes_total = 0, scenes_done = 0, scenes_run = 0, samples = 0, samples_run = 0,
                positives = 0;
  std::uint64_t shards_total = 0, shards_done = 0;
};
using ProgressCallback = std::function<void(const DatagenProgress&)>;

// Writes one shard in this process, unless check_shard finds it complete. It is written under
// spec.path + ".tmp", locked (flock) against a second writer, synced, and renamed to spec.path
// once closed, so spec.path is always either absent or complete; a .tmp left by a killed writer is
// redone. A .tmp another live process holds is left alone (state kBusy).
// `on_scene` (optional) is called after each scene with its sample and positive counts.
[[nodiscard]] Status write_shard(
    const DatagenOptions& options, const ShardSpec& spec, ShardResult& result,
    const std::function<void(std::uint64_t samples, std::uint64_t positives)>& on_scene = {},
    StageSeconds* seconds = nullptr);

struct DatagenReport {
  std::vector<ShardResult> shards;  // in index order
  std::uint64_t scenes = 0, skipped_scenes = 0, samples = 0, positives = 0, strict_positives = 0,
                errors = 0;
};

// Every shard of the options with options.workers processes (fork: call it before the program
// starts threads; a capture leaves an idle TBB thread behind, which the tests show forking
// survives, but a program need not rely on that). Each worker takes the next shard not yet taken. Errors: plan_shards', a
// shard's (the first, with the shard named), a worker that died (its signal named); shards
// finished before the error are complete on disk.
[[nodiscard]] Status generate_dataset(const DatagenOptions& options, DatagenReport& report,
                                      const ProgressCallback& on_progress = {});

// Streams the samples of one dataset shard (or a merge of shards) in log-time order. Without
// with_points the point arrays are left empty (for statistics). Errors: the MCAP reader's, no
// /train/sample channel, a message that does not decode, each prefixed with the path.
[[nodiscard]] Status read_datagen_samples(const std::string& path,
                                          const std::function<bool(DatagenSample&&)>& on_sample,
                                          bool with_points = false);

}  // namespace pivot::sim
