// systemd's notify protocol (notify.h).
#include "ehlc/io/service/notify.h"

#include <systemd/sd-daemon.h>

#include <chrono>

#include "ehlc/rt/realtime_setup.h"

namespace ehlc::io::service {

SystemdNotifier::SystemdNotifier(const Liveness& live) : live_(live) {
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) usec_ = usec;
}

SystemdNotifier::~SystemdNotifier() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  (void)sd_notify(0, "STOPPING=1");
}

void SystemdNotifier::ready() {
  (void)sd_notify(0, "READY=1");
  if (usec_ > 0 && !thread_.joinable()) {
    thread_ = std::thread([this] { watchdog_loop(); });
    (void)rt::name_thread(thread_, "ehlc-notify");
  }
}

void SystemdNotifier::status(const std::string& text) { (void)sd_notify(0, ("STATUS=" + text).c_str()); }

void SystemdNotifier::watchdog_loop() {
  const auto half = std::chrono::microseconds(usec_ / 2);
  std::uint64_t loop = live_.loop();
  std::uint64_t fast = live_.fast();
  std::unique_lock<std::mutex> lock(mutex_);
  while (!wake_.wait_for(lock, half, [this] { return stopping_; })) {
    const std::uint64_t loop_now = live_.loop();
    const std::uint64_t fast_now = live_.fast();
    const bool alive = loop_now != loop && (!live_.enabled() || fast_now != fast);
    loop = loop_now;
    fast = fast_now;
    if (alive) {
      (void)sd_notify(0, "WATCHDOG=1");
      pings_.fetch_add(1, std::memory_order_relaxed);
    } else {
      withheld_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

}  // namespace ehlc::io::service
