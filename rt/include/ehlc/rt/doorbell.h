// A doorbell for the slow threads: the fast thread rings it (an eventfd write, non-blocking,
// no allocation, no lock of ours), a slow thread sleeps on it until it rings or its timeout
// passes, rather than polling an empty ring: on a 2-core box each wake-up competes with the DDS
// I/O thread and, on a VM, with the host. A condition variable would do the same job with a
// mutex the fast thread could block on; an eventfd cannot block the writer (EFD_NONBLOCK, and
// its counter would need 2^64 - 1 rings to be full).
#pragma once

#include <cstdint>

namespace ehlc::rt {

class Doorbell {
 public:
  /// Opens the eventfd; throws std::system_error if the kernel refuses one.
  Doorbell();
  Doorbell(const Doorbell&) = delete;
  Doorbell& operator=(const Doorbell&) = delete;
  Doorbell(Doorbell&&) = delete;
  Doorbell& operator=(Doorbell&&) = delete;
  ~Doorbell();

  // [rt-begin] rung by the fast thread, at most once per learning batch
  /// One ring; rings before the next wait() add up to one wake-up. Never blocks.
  void ring_from_rt() noexcept;
  // [rt-end]

  /// Sleeps until the bell has rung since the last wait(), or `timeout_ns` passes; true if it
  /// rang. Resets the bell. A signal that interrupts the sleep counts as a timeout.
  bool wait(std::int64_t timeout_ns) noexcept;

  /// Rings so far (every ring_from_rt call), for tests: the fast thread's count, read after it ended.
  [[nodiscard]] std::uint64_t rings() const noexcept { return rings_; }
  /// wait() calls that returned, whether rung or timed out: how often the thread woke.
  [[nodiscard]] std::uint64_t wakeups() const noexcept { return wakeups_; }

 private:
  int fd_ = -1;
  std::uint64_t rings_ = 0;    // the fast thread's
  std::uint64_t wakeups_ = 0;  // the waiting thread's
};

}  // namespace ehlc::rt
