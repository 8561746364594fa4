// The dynamic batcher.
#include "batcher.hpp"

#include <cstring>

namespace pivot::dds::internal {

std::uint64_t scene_hash(const std::vector<float>& object_xyz, const std::vector<float>& env_xyz) {
  std::uint64_t h = 1469598103934665603ull;
  for (const auto* v : {&object_xyz, &env_xyz}) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(v->data());
    for (std::size_t i = 0; i < v->size() * sizeof(float); ++i)
      h = (h ^ bytes[i]) * 1099511628211ull;
    h = (h ^ 0xff) * 1099511628211ull;  // separates the clouds
  }
  return h;
}

std::uint64_t content_hash(std::uint64_t scene_hash, std::uint32_t param_dim,
                           const std::vector<float>& params) {
  constexpr std::uint64_t kPrime = 1099511628211ull;
  std::uint64_t h = (scene_hash ^ param_dim) * kPrime;
  const auto* bytes = reinterpret_cast<const unsigned char*>(params.data());
  const std::size_t n = params.size() * sizeof(float);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w = 0;
    std::memcpy(&w, bytes + i, 8);
    h = (h ^ w) * kPrime;
    h ^= h >> 29;
  }
  for (; i < n; ++i) h = (h ^ bytes[i]) * kPrime;
  return (h ^ n) * kPrime;
}

bool same_scene(const Job& a, const Job& b) {
  return a.scene_hash == b.scene_hash && a.object_xyz == b.object_xyz && a.env_xyz == b.env_xyz;
}

Batcher::Batcher(int max_params, double max_delay_ms)
    : max_params_(max_params),
      max_delay_(std::chrono::nanoseconds(static_cast<long long>(max_delay_ms * 1e6))) {}

void Batcher::push(Job job) {
  {
    std::lock_guard lock(mutex_);
    queued_params_ += job.n;
    queue_.push_back(std::move(job));
  }
  cv_.notify_all();
}

bool Batcher::pop_batch(std::vector<Job>* out) {
  out->clear();
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return closed_ || !queue_.empty(); });
    if (queue_.empty()) return false;
    // Wait for company: until enough parameters are queued or the oldest waited max_delay.
    const SteadyTime until = queue_.front().received + max_delay_;
    // Only a wait that can last: a timed wait whose deadline has passed still enters the kernel
    // and arms a timer, which cost each request about 60 us on the 2-vCPU VM of
    // docs/benchmarks.md.
    if (max_delay_.count() > 0 && std::chrono::steady_clock::now() < until)
      cv_.wait_until(lock, until,
                     [&] { return closed_ || queue_.empty() || queued_params_ >= max_params_; });
    if (queue_.empty()) continue;  // another worker took them
    long taken = 0;
    while (!queue_.empty() && (out->empty() || taken + queue_.front().n <= max_params_)) {
      taken += queue_.front().n;
      queued_params_ -= queue_.front().n;
      out->push_back(std::move(queue_.front()));
      queue_.pop_front();
    }
    return true;
  }
}

void Batcher::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  cv_.notify_all();
}

std::size_t Batcher::size() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

}  // namespace pivot::dds::internal
