// A word one thread raises and another sleeps on until it changes, or until an absolute
// CLOCK_MONOTONIC deadline: a Linux futex. The raiser calls into the kernel only while someone
// sleeps (a futex wake, which does not block; on PREEMPT_RT its hash-bucket lock is a sleeping
// lock with priority inheritance, held for a few instructions); otherwise raising is one atomic
// add. The DDS command thread nearly always sleeps, so the fast thread's raise per command is
// nearly always that one system call. It is how the
// DDS I/O threads sleep until there is work (io/dds/io_pump.h): the command thread until the
// fast thread has handed it a command, the fast thread (tick on arrival) until a state is
// there, with its period's deadline as the fallback.
//
// Eventfds (doorbell.h) do the same for the slow threads, which poll one fd with a relative
// timeout; the futex waits to an absolute deadline, the fast thread's, and costs the raiser no
// system call while nobody sleeps.
#pragma once

#include <atomic>
#include <cstdint>

namespace ehlc::rt {

class WakeWord {
 public:
  WakeWord() = default;
  WakeWord(const WakeWord&) = delete;
  WakeWord& operator=(const WakeWord&) = delete;

  // [rt-begin] raised by the fast thread, or by an I/O thread for it
  /// Changes the word and wakes whoever sleeps on it. Never blocks.
  void raise_from_rt() noexcept;
  /// The word now: a sleeper passes it to wait_until, so that a raise after reading it is seen.
  [[nodiscard]] std::uint32_t value() const noexcept { return word_.load(std::memory_order_acquire); }
  /// Sleeps while the word equals `seen`, until `deadline_ns` (CLOCK_MONOTONIC) at the latest;
  /// true when it has changed. A signal or a spurious wake-up returns early with false when the
  /// word has not changed: the caller checks its own condition and its deadline again.
  bool wait_until(std::uint32_t seen, std::int64_t deadline_ns) noexcept;
  // [rt-end]

  /// Sleeps that ended (woken, timed out or interrupted): how often a sleeper woke. A relaxed
  /// read, for reports.
  [[nodiscard]] std::uint64_t sleeps() const noexcept { return sleeps_.load(std::memory_order_relaxed); }
  /// Threads in wait_until now (about to sleep, asleep or just woken): for tests.
  [[nodiscard]] std::uint32_t sleepers() const noexcept { return sleepers_.load(std::memory_order_acquire); }

 private:
  std::atomic<std::uint32_t> word_{0};  // the futex word
  std::atomic<std::uint32_t> sleepers_{0};
  std::atomic<std::uint64_t> sleeps_{0};  // the sleeper's count
};

}  // namespace ehlc::rt
