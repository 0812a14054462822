#include "ehlc/rt/clock.h"

#include <sys/resource.h>
#include <time.h>

#include <cerrno>

namespace ehlc::rt {

// [rt-begin] the fast thread's clock
std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = deadline_ns / 1'000'000'000;
  ts.tv_nsec = deadline_ns % 1'000'000'000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}
// [rt-end]

bool thread_usage(std::int64_t& minor_faults, std::int64_t& major_faults, std::int64_t& voluntary_switches,
                  std::int64_t& involuntary_switches) noexcept {
  rusage u{};
  if (getrusage(RUSAGE_THREAD, &u) != 0) return false;
  minor_faults = u.ru_minflt;
  major_faults = u.ru_majflt;
  voluntary_switches = u.ru_nvcsw;
  involuntary_switches = u.ru_nivcsw;
  return true;
}

}  // namespace ehlc::rt
