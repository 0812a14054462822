// The stop flag and the signals (stop.h).
#include "ehlc/io/base/stop.h"

#include <pthread.h>
#include <signal.h>

#include <thread>

namespace ehlc::io {

void StopFlag::request(const char* why) noexcept {
  const char* none = nullptr;
  (void)why_.compare_exchange_strong(none, why, std::memory_order_acq_rel);
  // acquire: pairs with attach's release store, so the axis is whole
  if (rt::AxisControl* axis = axis_.load(std::memory_order_acquire)) axis->request_stop();
}

void StopFlag::attach(rt::AxisControl* axis) noexcept {
  axis_.store(axis, std::memory_order_release);
  if (requested() && axis != nullptr) axis->request_stop();  // a request that came before
}

namespace {

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

}  // namespace

void stop_on_signals(StopFlag& stop) {
  const sigset_t set = stop_signals();
  (void)pthread_sigmask(SIG_BLOCK, &set, nullptr);
  // A child (the plotter) starts with the signals it would have had.
  (void)pthread_atfork(nullptr, nullptr, [] {
    const sigset_t s = stop_signals();
    (void)pthread_sigmask(SIG_UNBLOCK, &s, nullptr);
  });
  std::thread waiter([&stop, set] {
    int sig = 0;
    while (sigwait(&set, &sig) == 0) stop.request(sig == SIGINT ? "SIGINT" : "SIGTERM");
  });
  (void)pthread_setname_np(waiter.native_handle(), "ehlc-signals");  // named before any other thread can look for it
  waiter.detach();  // lives as long as the process, like the signal disposition it replaces
}

}  // namespace ehlc::io
