// systemd's notify protocol for the service (service.h), through libsystemd's sd_notify
// (Debian's libsystemd-dev): with Type=notify in the unit,
//   READY=1     once, when the service is up: the real-time setup reported, the checkpoint
//               resumed, the axis waiting disabled for its first enable (the plant's handshake
//               is each segment's: a service waits for its operator before it binds a plant);
//   STATUS=...  each change of the axis's state, as ServiceStatus::status says it;
//   WATCHDOG=1  from a thread of its own at normal priority, every half WATCHDOG_USEC, only if
//               the service is alive since the last one:
//                 enabled (a segment runs): the fast thread's heartbeat advanced, and the
//                   segment's watcher that copies it ran (a stalled fast thread, or a hung
//                   watcher, stops the pings and systemd restarts the service);
//                 disabled: the service's own loop answered (it beats every 5 ms while it
//                   takes the operator's requests), so an idle axis is never killed.
// Without NOTIFY_SOCKET (not under systemd) nothing is sent; without WATCHDOG_USEC, no pings.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "ehlc/io/service/service.h"

namespace ehlc::io::service {

class SystemdNotifier final : public ServiceStatus {
 public:
  explicit SystemdNotifier(const Liveness& live);
  ~SystemdNotifier() override;
  SystemdNotifier(const SystemdNotifier&) = delete;
  SystemdNotifier& operator=(const SystemdNotifier&) = delete;

  /// READY=1, then the watchdog's thread (when WATCHDOG_USEC asks for one).
  void ready() override;
  void status(const std::string& text) override;

  /// The watchdog interval systemd asked for (0: none), and the pings sent and withheld.
  [[nodiscard]] std::uint64_t watchdog_usec() const noexcept { return usec_; }
  [[nodiscard]] std::uint64_t pings() const noexcept { return pings_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t withheld() const noexcept { return withheld_.load(std::memory_order_relaxed); }

 private:
  void watchdog_loop();

  const Liveness& live_;
  std::uint64_t usec_ = 0;
  std::atomic<std::uint64_t> pings_{0};
  std::atomic<std::uint64_t> withheld_{0};
  std::mutex mutex_;  // the notifier's own: the service's threads and its watchdog thread
  std::condition_variable wake_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace ehlc::io::service
