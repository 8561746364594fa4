// The coarse clock behind Ipopt's CpuTime and SysTime (pivot/ipopt_clock.hpp): Ipopt's own calls
// reach it, it costs few getrusage reads, and it agrees with getrusage to about a millisecond.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <IpUtils.hpp>
#include <chrono>

#include "ipopt_qp.hpp"
#include "pivot/ipopt_clock.hpp"

namespace {

double user_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec) + 1e-6 * static_cast<double>(u.ru_utime.tv_usec);
}

// Spins for `seconds` of CPU time.
void burn(double seconds) {
  const double until = user_seconds() + seconds;
  volatile double sink = 0.0;
  while (user_seconds() < until)
    for (int i = 0; i < 10000; ++i) sink = sink + 1e-9 * i;
}

TEST(IpoptClock, IpoptsOwnCallsComeHereAndCostFewReads) {
  pivot::internal::QpProblem qp;
  qp.resize(3, 1);
  qp.H.setIdentity();
  qp.g << 1, -2, 0.5;
  qp.C << 1, 1, 1;
  qp.c_lower << 1;
  pivot::internal::IpoptQp solver;
  const pivot::IpoptClockCounters before = pivot::ipopt_clock_counters();
  const auto t0 = std::chrono::steady_clock::now();
  pivot::internal::QpResult r;
  for (int i = 0; i < 20; ++i) solver.solve(qp, r);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const pivot::IpoptClockCounters after = pivot::ipopt_clock_counters();
  ASSERT_TRUE(r.converged);
  // Ipopt times every part of every iteration: many calls per solve, all of them ours.
  EXPECT_GT(after.calls - before.calls, 20u * 20u);
  // At most one read per millisecond of wall time (and one to start).
  EXPECT_LE(after.reads - before.reads, static_cast<std::uint64_t>(ms) + 2);
}

TEST(IpoptClock, AgreesWithGetrusageToAboutAMillisecond) {
  const double cpu0 = Ipopt::CpuTime();
  const double truth0 = user_seconds();
  burn(0.05);
  const double cpu1 = Ipopt::CpuTime();
  const double truth1 = user_seconds();
  EXPECT_NEAR(cpu1 - cpu0, truth1 - truth0, 3e-3);
  // Never decreasing, call after call.
  double last = Ipopt::CpuTime();
  for (int i = 0; i < 100000; ++i) {
    const double now = Ipopt::CpuTime();
    ASSERT_GE(now, last);
    last = now;
  }
  EXPECT_GE(Ipopt::SysTime(), 0.0);
}

TEST(IpoptClock, PreciseModeReadsEveryTime) {
  pivot::set_ipopt_clock(pivot::IpoptClock::kPrecise);
  const pivot::IpoptClockCounters before = pivot::ipopt_clock_counters();
  double t = 0.0;
  for (int i = 0; i < 100; ++i) t = Ipopt::CpuTime();
  const pivot::IpoptClockCounters after = pivot::ipopt_clock_counters();
  pivot::set_ipopt_clock(pivot::IpoptClock::kCoarse);
  EXPECT_EQ(after.reads - before.reads, 100u);
  EXPECT_EQ(after.calls - before.calls, 100u);
  EXPECT_NEAR(t, user_seconds(), 2e-3);
}

}  // namespace
