#include "ehlc/rt/wake_word.h"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <ctime>

namespace ehlc::rt {
namespace {

static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t), "a futex is a 32-bit word");

long futex(std::atomic<std::uint32_t>* word, int op, std::uint32_t value, const timespec* deadline) noexcept {
  // FUTEX_WAIT_BITSET: the deadline is absolute, on CLOCK_MONOTONIC (no FUTEX_CLOCK_REALTIME).
  return syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), op, value, deadline, nullptr,
                 FUTEX_BITSET_MATCH_ANY);
}

}  // namespace

// [rt-begin] the futex's both sides
void WakeWord::raise_from_rt() noexcept {
  // seq_cst on both sides: either the sleeper sees the new word before it sleeps (the kernel
  // compares it), or this thread sees the sleeper counted and wakes it.
  word_.fetch_add(1, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) != 0) {
    (void)futex(&word_, FUTEX_WAKE_BITSET | FUTEX_PRIVATE_FLAG, 0x7fffffffU, nullptr);  // all of them
  }
}

bool WakeWord::wait_until(std::uint32_t seen, std::int64_t deadline_ns) noexcept {
  sleepers_.fetch_add(1, std::memory_order_seq_cst);
  if (word_.load(std::memory_order_seq_cst) == seen) {
    const timespec at{static_cast<time_t>(deadline_ns / 1'000'000'000), static_cast<long>(deadline_ns % 1'000'000'000)};
    (void)futex(&word_, FUTEX_WAIT_BITSET | FUTEX_PRIVATE_FLAG, seen, &at);
    sleeps_.fetch_add(1, std::memory_order_relaxed);
  }
  sleepers_.fetch_sub(1, std::memory_order_seq_cst);
  return word_.load(std::memory_order_acquire) != seen;
}
// [rt-end]

}  // namespace ehlc::rt
