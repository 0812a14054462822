// A child process of ours (an `ehlc run` of a sweep's point, cyclictest, stress-ng, a plant
// node, ddsperf), started with posix_spawn, its stdout and stderr in a log file; killed and
// reaped however the one who started it ends.
//
// posix_spawn runs no pthread_atfork handler, so a child would start with the signal mask of
// the thread that spawned it: stop_on_signals (stop.h) blocks SIGINT, SIGTERM, SIGHUP and
// SIGQUIT in every thread and ignores SIGPIPE, and a blocked mask and an ignored signal survive
// exec. ChildOptions::default_signals gives the child them back; own_group gives it a process group of its own, so that
// a terminal's SIGINT reaches us alone and we stop the child in order, with whatever it started.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "ehlc/io/base/stop.h"

namespace ehlc::io {

/// How a child process ended.
struct ExitStatus {
  int code = 0;    ///< its exit status, or 128 + the signal that ended it (as a shell's $?)
  int signal = 0;  ///< the signal that ended it; 0 when it exited
  [[nodiscard]] bool ok() const noexcept { return code == 0 && signal == 0; }
  /// "exit 1", "signal 9".
  [[nodiscard]] std::string text() const;
};

struct ChildOptions {
  std::vector<std::string> argv;  ///< argv[0]: a path, or a program looked up on PATH
  std::filesystem::path log;      ///< its stdout and stderr, the file created or truncated
  /// A process group of its own, which every signal we send it reaches (what it started too).
  bool own_group = false;
  /// No signal blocked, and stop_on_signals' signals (and SIGPIPE) at their default actions.
  bool default_signals = false;
  /// "NAME=value" entries that replace or add to this process's environment.
  std::vector<std::string> environment;
  /// The CPU it runs on, set once it has started (a refusal only costs the placement); none:
  /// this process's CPUs.
  std::optional<int> cpu;
};

class ChildProcess {
 public:
  /// Starts it; throws std::runtime_error naming argv[0] when it cannot.
  explicit ChildProcess(ChildOptions options);
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  /// Still running: killed (SIGKILL, with its group when it has one) and reaped, waiting 5 s at
  /// the most.
  ~ChildProcess();

  /// Its status once it has ended, waiting at most `timeout` and no longer than a stop request;
  /// nothing while it still runs.
  std::optional<ExitStatus> wait_for(std::chrono::milliseconds timeout, const StopFlag* stop = nullptr);
  /// Sends `sig` (to its group when it has one), waits at most `grace`, then SIGKILL; its status,
  /// nothing when it had already been reaped.
  std::optional<ExitStatus> stop(int sig, std::chrono::milliseconds grace);

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  /// 0 once reaped.
  [[nodiscard]] pid_t pid() const noexcept { return pid_; }
  [[nodiscard]] bool running() const noexcept { return pid_ > 0; }

 private:
  /// Reaps it when it has ended (`block`: waiting until it has); nothing while it runs.
  std::optional<ExitStatus> reap(bool block);
  void kill_now() noexcept;

  std::string name_;
  pid_t pid_ = 0;
  bool own_group_ = false;
};

/// Waits until one of `children` (those still running) has ended, reaps it and returns its index
/// and status; nothing when none of them runs.
std::optional<std::pair<std::size_t, ExitStatus>> wait_for_any(std::span<ChildProcess* const> children);

/// The path of the executable `name` in the first directory of PATH that holds one; empty when
/// none does.
[[nodiscard]] std::string find_on_path(const std::string& name);

/// The last `count` non-empty lines of a file (a child's log), for an error that quotes them.
[[nodiscard]] std::vector<std::string> last_lines(const std::filesystem::path& file, std::size_t count);

}  // namespace ehlc::io
