// The logical-time schedule every mode of the runtime asks: which batches are learnt and at
// which tick each snapshot becomes active.
#include "ehlc/rt/activation.h"

#include <gtest/gtest.h>

#include <vector>

namespace ehlc::rt {
namespace {

TEST(ActivationSchedule, BatchJBecomesActiveAtItsLastTickPlusTheLag) {
  const ActivationSchedule s({.learn = true, .learn_from_tick = 0, .batch_ticks = 4, .activation_lag_ticks = 3}, 20);
  std::vector<std::uint64_t> ends;
  std::vector<std::uint64_t> activations;
  for (std::uint64_t t = 0; t < 20; ++t) {
    if (s.ends_batch(t)) ends.push_back(t);
    if (s.activates_at(t)) activations.push_back(t);
  }
  EXPECT_EQ(ends, (std::vector<std::uint64_t>{3, 7, 11, 15, 19}));
  // Batches ending at 3, 7, 11, 15 activate at 6, 10, 14, 18; the one ending at 19 would
  // activate at 22, beyond the run, so it is neither published nor counted.
  EXPECT_EQ(activations, (std::vector<std::uint64_t>{6, 10, 14, 18}));
  EXPECT_EQ(s.activation_tick(7), 10U);
  EXPECT_TRUE(s.publishes(15));
  EXPECT_FALSE(s.publishes(19));
  EXPECT_TRUE(s.learns(19));  // the serial loop learns it all the same: it applies at once
  EXPECT_EQ(s.activations(), 4U);
  EXPECT_TRUE(s.starts_batch(8));
  EXPECT_FALSE(s.starts_batch(9));
}

TEST(ActivationSchedule, LearningFromATickSkipsTheBatchesThatEndBeforeIt) {
  const ActivationSchedule s({.learn = true, .learn_from_tick = 9, .batch_ticks = 4, .activation_lag_ticks = 1}, 24);
  EXPECT_FALSE(s.learns(7));
  EXPECT_TRUE(s.learns(11));  // the batch ending at 11 holds tick 9
  std::uint64_t first = 0;
  for (std::uint64_t t = 0; t < 24 && first == 0; ++t) first = s.activates_at(t) ? t : 0;
  EXPECT_EQ(first, 12U);
  EXPECT_EQ(s.activations(), 3U);  // 12, 16, 20
  const ActivationSchedule off({.learn = false, .learn_from_tick = 0, .batch_ticks = 4, .activation_lag_ticks = 1}, 24);
  EXPECT_EQ(off.activations(), 0U);
  EXPECT_FALSE(off.publishes(3));
}

// The real-time loop counts the snapshots due by a tick, and when the oldest was due, without
// visiting every tick (an overrun skips some): the counts and ticks are those of activates_at,
// tick by tick, for every schedule of small batches, lags, starts and run lengths.
TEST(ActivationSchedule, TheActivationsThroughATickAndTheNthTickAreActivatesAtsCount) {
  for (const bool learn : {true, false}) {
    for (std::uint32_t batch = 1; batch <= 5; ++batch) {
      for (std::uint32_t lag = 0; lag <= 7; ++lag) {
        for (std::uint64_t from = 0; from <= 9; ++from) {
          for (std::uint64_t ticks = 0; ticks <= 23; ++ticks) {
            const ActivationSchedule s(
                {.learn = learn, .learn_from_tick = from, .batch_ticks = batch, .activation_lag_ticks = lag}, ticks);
            std::uint64_t count = 0;
            for (std::uint64_t t = 0; t < ticks + 5; ++t) {
              if (t < ticks && s.activates_at(t)) {
                ASSERT_EQ(s.nth_activation_tick(count), t) << "batch " << batch << " lag " << lag << " from " << from;
                ++count;
              }
              ASSERT_EQ(s.activations_through(t), count)
                  << "batch " << batch << " lag " << lag << " from " << from << " ticks " << ticks << " t " << t;
            }
            ASSERT_EQ(count, s.activations());
          }
        }
      }
    }
  }
}

// The run's count of activations in closed form, against the batches counted one by one, and
// at once for a service's segment of 2^52 ticks.
TEST(ActivationSchedule, TheActivationsOfARunAreTheBatchesCountedOneByOne) {
  for (const std::uint32_t batch : {1U, 7U, 200U}) {
    for (const std::uint32_t lag : {1U, 5U, 200U}) {
      for (const std::uint64_t from : {0ULL, 3ULL, 199ULL, 200ULL, 1000ULL}) {
        for (const std::uint64_t ticks : {0ULL, 1ULL, 199ULL, 200ULL, 401ULL, 5000ULL}) {
          LearningSchedule s;
          s.batch_ticks = batch;
          s.activation_lag_ticks = lag;
          s.learn_from_tick = from;
          const ActivationSchedule a(s, ticks);
          std::uint64_t counted = 0;
          for (std::uint64_t end = batch - 1; end + lag < ticks; end += batch) counted += a.learns(end) ? 1U : 0U;
          EXPECT_EQ(a.activations(), counted) << batch << " " << lag << " " << from << " " << ticks;
        }
      }
    }
  }
  LearningSchedule s;
  const ActivationSchedule segment(s, std::uint64_t{1} << 52U);
  EXPECT_EQ(segment.activations(), ((std::uint64_t{1} << 52U) - s.activation_lag_ticks) / s.batch_ticks);
}

}  // namespace
}  // namespace ehlc::rt
