// Comparing two logs message by message per topic (`pivot log diff`, `pivot replay`): bit for bit,
// or with protobuf messages decoded from the schemas in the files and their numeric fields compared
// within a tolerance.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"

namespace pivot::logs {

// Two numbers a, b agree when |a − b| ≤ abs + rel · max(|a|, |b|) (both NaN agree too).
struct Tolerance {
  double abs = 0, rel = 0;
};

struct DiffOptions {
  // None: messages must be equal byte for byte (and in log time). Set: protobuf messages are
  // decoded and every numeric field (floating point and integer) compared within it; strings,
  // bytes, bools, enums, log times and message counts must still match exactly.
  std::optional<Tolerance> tolerance;
  // Field paths left out of the comparison, per topic: "argv[3]" leaves out one element, "argv"
  // the whole field. Paths are as reported: fields by .proto name, repeated elements by index,
  // nested messages joined by '.' ("nodes[2].pose.position.x").
  std::map<std::string, std::set<std::string>> ignore;
};

struct TopicDiff {
  std::uint64_t equal = 0;      // paired messages that agree
  std::uint64_t differing = 0;  // paired messages that do not
  std::uint64_t missing = 0;    // in the first log only (past the second's last on the topic)
  std::uint64_t extra = 0;      // in the second log only
};

// Where two logs first part: the message (its topic, index on the topic and log time in the first
// log, or in the second for an extra message), the field path ("(log time)", "(schema)",
// "(bytes)", "(missing)", "(extra)" for what is not a field) and the two values as text.
struct Divergence {
  std::string topic;
  std::uint64_t index = 0;
  std::uint64_t log_time = 0;
  std::string field, a, b;
};

struct DiffReport {
  std::map<std::string, TopicDiff> topics;  // every topic of either log
  std::optional<Divergence> first;          // the earliest in log time (ties: topic order)
  [[nodiscard]] bool equal() const { return !first.has_value(); }
};

// Compares the complete logs `a` and `b`: on each topic, the k-th message of one with the k-th of
// the other, in log-time order. Memory: one topic's messages of `a` at a time. Errors: a log the
// indexed reader refuses (its message, with the path), a protobuf message that does not decode.
Status diff_logs(const std::string& a, const std::string& b, const DiffOptions& options,
                 DiffReport& report);

}  // namespace pivot::logs
