// rt::WakeWord (rt/wake_word.h): the futex the DDS I/O threads and the tick on arrival sleep on.
#include "ehlc/rt/wake_word.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "ehlc/rt/clock.h"

namespace ehlc::rt {
namespace {

constexpr std::int64_t kSecond = 1'000'000'000;

TEST(WakeWord, ARaiseWakesTheSleeperLongBeforeItsDeadline) {
  WakeWord w;
  const std::uint32_t seen = w.value();
  const std::int64_t deadline = now_ns() + 10 * kSecond;
  std::atomic<bool> woke{false};
  std::int64_t returned = 0;
  std::thread sleeper([&] {
    woke.store(w.wait_until(seen, deadline), std::memory_order_release);
    returned = now_ns();
  });
  while (w.sleepers() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));  // from counted to asleep in the kernel
  w.raise_from_rt();  // once: a lost wake-up would leave it asleep until its deadline, 10 s on
  sleeper.join();
  EXPECT_TRUE(woke.load());
  EXPECT_LT(returned, deadline);  // woken, not timed out
  EXPECT_NE(w.value(), seen);
}

TEST(WakeWord, WithoutARaiseTheSleepEndsAtItsDeadline) {
  WakeWord w;
  const std::int64_t deadline = now_ns() + 20'000'000;  // 20 ms
  const std::uint32_t seen = w.value();
  bool woke = true;
  for (int i = 0; i < 100 && now_ns() < deadline; ++i) woke = w.wait_until(seen, deadline);  // a signal returns early
  EXPECT_FALSE(woke);
  EXPECT_GE(now_ns(), deadline);
  EXPECT_GE(w.sleeps(), 1U);
}

TEST(WakeWord, ARaiseBeforeTheWaitIsSeenWithoutSleeping) {
  WakeWord w;
  const std::uint32_t seen = w.value();
  w.raise_from_rt();  // nobody sleeps: no system call, the word changes
  EXPECT_TRUE(w.wait_until(seen, now_ns() + 10 * kSecond));
  EXPECT_EQ(w.sleeps(), 0U);
}

}  // namespace
}  // namespace ehlc::rt
