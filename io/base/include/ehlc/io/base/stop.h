// The stop of a run, of a node or of a command: one flag that a signal, a time limit or a lost
// peer raises, and that asks the axis under way for its orderly stop (rt::AxisControl), in
// process or over DDS alike.
#pragma once

#include <atomic>

#include "ehlc/rt/safety.h"

namespace ehlc::io {

/// The stop request of a node or a command: a signal, --max-seconds, or a lost peer. Any
/// thread. The axis attached (the run under way) is asked for its orderly stop with it.
class StopFlag {
 public:
  void request(const char* why) noexcept;
  [[nodiscard]] bool requested() const noexcept { return why_.load(std::memory_order_acquire) != nullptr; }
  [[nodiscard]] const char* why() const noexcept { return why_.load(std::memory_order_acquire); }
  /// The run under way, until detach(); a request already made reaches it at once.
  void attach(rt::AxisControl* axis) noexcept;
  void detach() noexcept { axis_.store(nullptr, std::memory_order_release); }

 private:
  std::atomic<const char*> why_{nullptr};
  std::atomic<rt::AxisControl*> axis_{nullptr};
};

/// Attaches an axis to a stop flag for a scope.
class AttachedAxis {
 public:
  AttachedAxis(StopFlag* stop, rt::AxisControl& axis) noexcept : stop_(stop) {
    if (stop_ != nullptr) stop_->attach(&axis);
  }
  ~AttachedAxis() {
    if (stop_ != nullptr) stop_->detach();
  }
  AttachedAxis(const AttachedAxis&) = delete;
  AttachedAxis& operator=(const AttachedAxis&) = delete;

 private:
  StopFlag* stop_;
};

/// Blocks SIGINT, SIGTERM, SIGHUP and SIGQUIT in the calling thread (call it before any thread
/// starts, so every thread inherits the mask) and starts a thread that waits for them and
/// requests `stop`, naming the signal: each ends the run through its orderly stop. SIGPIPE is
/// ignored (a write to a closed pipe fails with EPIPE instead of killing the process mid-run).
/// Child processes get the defaults back (pthread_atfork). Returns immediately.
void stop_on_signals(StopFlag& stop);

}  // namespace ehlc::io
