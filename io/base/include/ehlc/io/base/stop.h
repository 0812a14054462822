// The stop of a run, of a node or of a command: one flag that a signal, a time limit or a lost
// peer raises, and that asks the axis under way for its orderly stop (rt::AxisControl), in
// process or over DDS alike.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>

#include "ehlc/rt/safety.h"

namespace ehlc::io {

/// The stop request of a node or a command: a signal, --max-seconds, or a lost peer. Any
/// thread. Every axis attached (the runs under way: one, or those side by side of `ehlc
/// results`, a stability scenario's cases, a sweep's points) is asked for its orderly stop with
/// it.
class StopFlag {
 public:
  /// Axes attached at once, at most; one more waits in attach() for a slot. (Runs side by side
  /// are a stability scenario's cases, one per core. With 1024 slots, 8 KiB, the TSan build's
  /// real-time tests crashed inside TSan's runtime on their fast threads, reproducibly, and
  /// passed with 8 or 16: not understood, left at 16.)
  static constexpr std::size_t kAxes = 16;

  void request(const char* why) noexcept;
  [[nodiscard]] bool requested() const noexcept { return why_.load(std::memory_order_acquire) != nullptr; }
  [[nodiscard]] const char* why() const noexcept { return why_.load(std::memory_order_acquire); }
  /// A run under way, until detach(axis); a request already made reaches it at once.
  void attach(rt::AxisControl* axis) noexcept;
  void detach(rt::AxisControl* axis) noexcept;

 private:
  std::atomic<const char*> why_{nullptr};
  std::array<std::atomic<rt::AxisControl*>, kAxes> axes_{};
};

/// Attaches an axis to a stop flag for a scope.
class AttachedAxis {
 public:
  AttachedAxis(StopFlag* stop, rt::AxisControl& axis) noexcept : stop_(stop), axis_(&axis) {
    if (stop_ != nullptr) stop_->attach(axis_);
  }
  ~AttachedAxis() {
    if (stop_ != nullptr) stop_->detach(axis_);
  }
  AttachedAxis(const AttachedAxis&) = delete;
  AttachedAxis& operator=(const AttachedAxis&) = delete;

 private:
  StopFlag* stop_;
  rt::AxisControl* axis_;
};

/// Blocks SIGINT, SIGTERM, SIGHUP and SIGQUIT in the calling thread (call it before any thread
/// starts, so every thread inherits the mask) and starts a thread that waits for them and
/// requests `stop`, naming the signal: each ends the run through its orderly stop. SIGPIPE is
/// ignored (a write to a closed pipe fails with EPIPE instead of killing the process mid-run).
/// Child processes get the defaults back (pthread_atfork). Returns immediately.
void stop_on_signals(StopFlag& stop);

}  // namespace ehlc::io
