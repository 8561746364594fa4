// The coarse clock behind Ipopt's CpuTime and SysTime (pivot/ipopt_clock.hpp).
#include "pivot/ipopt_clock.hpp"

#include <dlfcn.h>
#include <sys/resource.h>
#include <time.h>

#include <IpUtils.hpp>
#include <atomic>

namespace pivot {
namespace {

constexpr double kRefreshSeconds = 1e-3;

std::atomic<bool> g_precise{false};
std::atomic<double> g_read_at{-1.0};  // monotonic seconds of the last read
std::atomic<double> g_user{0.0}, g_system{0.0};
std::atomic<std::uint64_t> g_calls{0}, g_reads{0};

double monotonic_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double seconds(const timeval& t) {
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

// Raises `target` to `value` (two threads refreshing at once keep the later figure).
void raise_to(std::atomic<double>& target, double value) {
  double seen = target.load(std::memory_order_relaxed);
  while (seen < value && !target.compare_exchange_weak(seen, value, std::memory_order_relaxed)) {
  }
}

void refresh_if_stale() {
  g_calls.fetch_add(1, std::memory_order_relaxed);
  const double now = monotonic_seconds();
  const double read_at = g_read_at.load(std::memory_order_relaxed);
  if (read_at >= 0.0 && now - read_at < kRefreshSeconds) return;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  g_reads.fetch_add(1, std::memory_order_relaxed);
  raise_to(g_user, seconds(usage.ru_utime));
  raise_to(g_system, seconds(usage.ru_stime));
  g_read_at.store(now, std::memory_order_relaxed);
}

// Ipopt's own definition (the next one after this program's), for the precise mode.
using Clock = Ipopt::Number (*)();
Clock next_definition(const char* symbol) {
  return reinterpret_cast<Clock>(dlsym(RTLD_NEXT, symbol));
}

double precise(bool user) {
  g_calls.fetch_add(1, std::memory_order_relaxed);
  g_reads.fetch_add(1, std::memory_order_relaxed);
  static const Clock cpu = next_definition("_ZN5Ipopt7CpuTimeEv");
  static const Clock sys = next_definition("_ZN5Ipopt7SysTimeEv");
  const Clock own = user ? cpu : sys;
  if (own != nullptr) return own();
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return seconds(user ? usage.ru_utime : usage.ru_stime);
}

}  // namespace

void set_ipopt_clock(IpoptClock clock) {
  g_precise.store(clock == IpoptClock::kPrecise, std::memory_order_relaxed);
}

IpoptClockCounters ipopt_clock_counters() {
  return {g_calls.load(std::memory_order_relaxed), g_reads.load(std::memory_order_relaxed)};
}

}  // namespace pivot

namespace Ipopt {

__attribute__((weak)) Number CpuTime() {
  if (pivot::g_precise.load(std::memory_order_relaxed)) return pivot::precise(true);
  pivot::refresh_if_stale();
  return pivot::g_user.load(std::memory_order_relaxed);
}

__attribute__((weak)) Number SysTime() {
  if (pivot::g_precise.load(std::memory_order_relaxed)) return pivot::precise(false);
  pivot::refresh_if_stale();
  return pivot::g_system.load(std::memory_order_relaxed);
}

}  // namespace Ipopt
