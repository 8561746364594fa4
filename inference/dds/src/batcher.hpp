// Internal: the server's dynamic batcher, a queue of validated requests from which each worker
// takes up to max_params parameters, waiting at most max_delay after the oldest request arrived.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

namespace pivot::dds::internal {

using SteadyTime = std::chrono::steady_clock::time_point;

/// One validated request. Movable, copyable.
struct Job {
  std::uint64_t request_id = 0;
  std::string client_id;
  std::vector<float> object_xyz, env_xyz, params;
  int n = 0;                     ///< parameter vectors
  std::int64_t deadline_ns = 0;  ///< CLOCK_REALTIME, 0 = none
  SteadyTime received;
  std::uint64_t scene_hash = 0;    ///< of object_xyz and env_xyz bytes
  std::uint64_t content_hash = 0;  ///< of the scene hash, param_dim and params
};

/// FNV-1a over both clouds' bytes.
std::uint64_t scene_hash(const std::vector<float>& object_xyz, const std::vector<float>& env_xyz);
/// A request's whole content: its scene hash, param_dim and the params' bytes (64-bit words:
/// cheap beside the compute, 2 µs for 256 parameter vectors). Tells a copy of a request from
/// another one that reuses its request id.
std::uint64_t content_hash(std::uint64_t scene_hash, std::uint32_t param_dim,
                           const std::vector<float>& params);
/// Same scene: equal hash and equal bytes.
bool same_scene(const Job& a, const Job& b);

/// Thread-safe queue; neither copies nor moves.
class Batcher {
 public:
  Batcher(int max_params, double max_delay_ms);
  Batcher(const Batcher&) = delete;
  Batcher& operator=(const Batcher&) = delete;

  void push(Job job);
  /// Blocks for at least one job; then until max_params are queued, the oldest job waited
  /// max_delay, or close(). Takes jobs from the front while they fit in max_params (always one).
  /// Returns false once closed and empty.
  bool pop_batch(std::vector<Job>* out);
  /// Wakes every waiter; queued jobs are still handed out.
  void close();
  [[nodiscard]] std::size_t size() const;

 private:
  const int max_params_;
  const std::chrono::nanoseconds max_delay_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> queue_;
  long queued_params_ = 0;
  bool closed_ = false;
};

}  // namespace pivot::dds::internal
