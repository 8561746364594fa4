// A cheap clock for Ipopt. Ipopt 3.11 (Debian 12's) reads the process's CPU and system time with
// getrusage, a system call, at the start and the end of every timed part of every iteration:
// about 470 reads in one solve of an HFVC force QP, two thirds of the solve's time on a virtual
// machine (docs/benchmarks.md). The `pivot_ipopt_clock` library replaces Ipopt's `CpuTime` and
// `SysTime` (ELF interposition: libipopt calls them through its PLT, so the program's definitions
// win) with a coarse clock: the same getrusage figures, read again only once a millisecond of
// wall time has passed. Ipopt's `max_cpu_time` and its timing statistics stay right to about a
// millisecond; nothing else in Ipopt uses them.
//
// pivot's own programs link it; a program that embeds pivot opts in by linking it too (it changes
// the clock of every Ipopt user in the process, which is why it is not part of pivot_core). With
// Ipopt linked statically the definitions are weak and Ipopt's own stay in force.
#pragma once

#include <cstdint>

namespace pivot {

enum class IpoptClock {
  kCoarse,   // re-read at most once per millisecond (the default)
  kPrecise,  // every call goes to Ipopt's own getrusage reads
};

// Process-wide; safe to call from any thread at any time.
void set_ipopt_clock(IpoptClock clock);

struct IpoptClockCounters {
  std::uint64_t calls = 0;  // Ipopt's calls of CpuTime and SysTime that came here
  std::uint64_t reads = 0;  // getrusage reads they cost
};
IpoptClockCounters ipopt_clock_counters();

}  // namespace pivot
