// Real-time setup of the calling thread and process: SCHED_FIFO priority, CPU affinity,
// mlockall and a prefaulted stack. Without the privileges (or on a kernel that refuses) it
// still runs, and the report says which settings were not applied and why.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace ehlc::rt {

struct ThreadRealtimeConfig {
  bool enabled = false;      ///< false: leave the thread as it is
  bool fifo = true;          ///< SCHED_FIFO at `priority`; false: keep normal scheduling
  int priority = 80;         ///< SCHED_FIFO priority (1-99)
  int cpu = -1;              ///< CPU to pin to; -1 = no pinning
  bool lock_memory = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) (process-wide)
  std::size_t prefault_stack_bytes = std::size_t{256} * 1024;
};

struct RealtimeReport {
  std::vector<std::string> applied;
  std::vector<std::string> not_applied;  ///< each with the reason
  [[nodiscard]] std::string summary() const;
};

/// A real-time setting that was required (`--require-rt`, ThreadPlacement::require) and refused:
/// thrown before anything is commanded; the message names what was refused and why.
class RealtimeRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Applies `config` to the calling thread; never throws for a refused setting.
RealtimeReport apply_realtime_to_this_thread(const ThreadRealtimeConfig& config, const char* thread_name);

/// Names the thread `t` for `ps -L`, `top -H` and /proc/PID/task/TID/comm, by the thread that
/// started it (the named thread makes no call): "ehlc-fast", "ehlc-io", ... (docs/deploy.md). A
/// name longer than the kernel's 15 characters is cut; false when the thread is not running or
/// the kernel refused.
bool name_thread(std::thread& t, const char* name) noexcept;

}  // namespace ehlc::rt
