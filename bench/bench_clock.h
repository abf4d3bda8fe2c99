// Clocks shared by the bench programs: wall time is what a user waits for, CPU time is the figure
// that does not depend on how loaded the (shared) machine is, so benches print both.
#ifndef LABIAL_BENCH_BENCH_CLOCK_H_
#define LABIAL_BENCH_BENCH_CLOCK_H_

#include <chrono>

#include <time.h>

namespace labial::bench {

// CPU seconds used by the whole process so far, all threads.
inline double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Wall and CPU seconds since construction.
struct Timer {
  using Clock = std::chrono::steady_clock;
  Clock::time_point wall0 = Clock::now();
  double cpu0 = CpuSeconds();
  double Wall() const { return std::chrono::duration<double>(Clock::now() - wall0).count(); }
  double Cpu() const { return CpuSeconds() - cpu0; }
};

}  // namespace labial::bench

#endif  // LABIAL_BENCH_BENCH_CLOCK_H_
