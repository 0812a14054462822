// The stop flag and the signals (stop.h).
#include "ehlc/io/base/stop.h"

#include <pthread.h>
#include <signal.h>

#include <thread>

namespace ehlc::io {

// Sequentially consistent, the flag and the slots: a request and an attachment at once, each
// storing its own and then loading the other's, cannot both miss the other (the axis is asked
// twice at worst).
void StopFlag::request(const char* why) noexcept {
  const char* none = nullptr;
  (void)why_.compare_exchange_strong(none, why, std::memory_order_seq_cst);
  for (std::atomic<rt::AxisControl*>& slot : axes_) {
    if (rt::AxisControl* axis = slot.load(std::memory_order_seq_cst)) axis->request_stop();
  }
}

void StopFlag::attach(rt::AxisControl* axis) noexcept {
  if (axis == nullptr) return;
  for (;;) {
    for (std::atomic<rt::AxisControl*>& slot : axes_) {
      rt::AxisControl* free = nullptr;
      if (slot.compare_exchange_strong(free, axis, std::memory_order_seq_cst)) {
        if (why_.load(std::memory_order_seq_cst) != nullptr) axis->request_stop();  // a request that came before
        return;
      }
    }
    std::this_thread::yield();  // every slot taken: the next run that ends frees one
  }
}

void StopFlag::detach(rt::AxisControl* axis) noexcept {
  for (std::atomic<rt::AxisControl*>& slot : axes_) {
    rt::AxisControl* mine = axis;
    if (slot.compare_exchange_strong(mine, nullptr, std::memory_order_seq_cst)) return;
  }
}

namespace {

// The signals that end the process by default and that a user or a supervisor sends to end it:
// each asks for the orderly stop, named.
constexpr struct {
  int number;
  const char* name;
} kStopSignals[] = {{SIGINT, "SIGINT"}, {SIGTERM, "SIGTERM"}, {SIGHUP, "SIGHUP"}, {SIGQUIT, "SIGQUIT"}};

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  for (const auto& s : kStopSignals) sigaddset(&set, s.number);
  return set;
}

const char* signal_name(int number) {
  for (const auto& s : kStopSignals) {
    if (s.number == number) return s.name;
  }
  return "a signal";
}

}  // namespace

void stop_on_signals(StopFlag& stop) {
  const sigset_t set = stop_signals();
  (void)pthread_sigmask(SIG_BLOCK, &set, nullptr);
  // A write to a pipe whose reader is gone (`ehlc ... | head`) fails with EPIPE instead of
  // ending the process mid-run: the axis goes on to its end or its orderly stop.
  (void)signal(SIGPIPE, SIG_IGN);
  // A child (the plotter, a benchmark's peer) starts with the signals it would have had: an
  // ignored signal would stay ignored across exec.
  (void)pthread_atfork(nullptr, nullptr, [] {
    const sigset_t s = stop_signals();
    (void)pthread_sigmask(SIG_UNBLOCK, &s, nullptr);
    (void)signal(SIGPIPE, SIG_DFL);
  });
  std::thread waiter([&stop, set] {
    int sig = 0;
    while (sigwait(&set, &sig) == 0) stop.request(signal_name(sig));
  });
  (void)pthread_setname_np(waiter.native_handle(), "ehlc-signals");  // named before any other thread can look for it
  waiter.detach();  // lives as long as the process, like the signal disposition it replaces
}

}  // namespace ehlc::io
