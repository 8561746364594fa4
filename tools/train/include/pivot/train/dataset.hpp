// The precondition training dataset (docs/training.md): MCAP shards written through the Recorder,
// one pivot.PreconditionSample message per sample on the topic kSampleTopic. Samples are streamed
// shard by shard; every problem (unreadable file, wrong topic type, undecodable message, bad sizes,
// NaN) is a Status naming the shard, the message index and what was wrong.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"

namespace pivot::train {

using logs::Status;

// The topic samples are written on, and the schema name they carry.
inline constexpr const char* kSampleTopic = "/train/sample";
inline constexpr const char* kSampleSchema = "pivot.PreconditionSample";

// One (cloud, parameter, label[, reached pose]) sample. Copyable and movable.
struct Sample {
  std::uint64_t scene_id = 0;
  std::vector<float> object_xyz;  // n_object × 3, row-major, metres, world frame (n_object >= 1)
  std::vector<float> env_xyz;     // n_env × 3, same frame (n_env >= 1)
  std::array<float, 12> param{};  // encoding q of docs/inference.md (scene frame axes, metres)
  int label = 0;                  // 1: the skill succeeded, 0: it failed
  bool has_reached_delta = false;
  std::array<float, 3> reached_delta{};  // dx, dy (metres), dyaw (radians) from the subgoal
  std::array<float, 3> object_scale{1.0f, 1.0f, 1.0f};  // per principal axis, dimensionless
  std::string object_name;

  [[nodiscard]] int n_object() const { return static_cast<int>(object_xyz.size() / 3); }
  [[nodiscard]] int n_env() const { return static_cast<int>(env_xyz.size() / 3); }
};

// Checks one sample: point arrays non-empty and a multiple of 3, every value finite, label 0 or 1,
// scale positive. The message names the field ("object_xyz has 10 floats, not a multiple of 3").
[[nodiscard]] Status check_sample(const Sample& sample);

// Writes samples to one shard. Not copyable or movable (owns the recorder).
class ShardWriter {
 public:
  ShardWriter();
  ~ShardWriter();  // closes the shard if close() was not called
  ShardWriter(const ShardWriter&) = delete;
  ShardWriter& operator=(const ShardWriter&) = delete;

  Status open(const std::string& path);
  // Checks the sample (check_sample) and appends it; log time is the sample's index in the shard.
  Status write(const Sample& sample);
  Status close();
  [[nodiscard]] std::uint64_t written() const { return written_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint64_t written_ = 0;
};

// Streams the samples of one shard in file order; `on_sample` returning false stops early. Errors:
// the MCAP reader's message (prefixed with the path), "no channel on /train/sample", "channel
// /train/sample carries X, not pivot.PreconditionSample", "message N does not decode as
// pivot.PreconditionSample", then check_sample's message with the message index.
[[nodiscard]] Status read_shard(const std::string& path,
                                const std::function<bool(Sample&&)>& on_sample);

// Reads every shard into `out` (appending), in the order given.
[[nodiscard]] Status read_dataset(const std::vector<std::string>& paths, std::vector<Sample>& out);

// Held-out split by object scale (appendix B.4): a sample is a test sample if any axis of its
// object scale lies below `low` or above `high`. With scales uniform in [0.6, 1.3] per axis, the
// defaults hold out about 10% of the objects.
struct ScaleSplit {
  float low = 0.612f;
  float high = 1.288f;
  [[nodiscard]] bool is_test(const Sample& s) const;
};

}  // namespace pivot::train
