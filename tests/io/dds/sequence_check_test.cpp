// The sequence arithmetic of both nodes (io/dds/sequence_check.h): losses are the gaps between
// consecutive numbers taken, each bounded by what the writer can have sent; a foreign, wrapped
// or wild number is a fault of its own and never the number later ones are compared with.
#include "ehlc/io/dds/sequence_check.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace ehlc::io {
namespace {

using Verdict = SequenceCheck::Verdict;

// A stream of one number per tick, ticks 0..n-1, checked against the limit of a writer that
// started at tick 0 (one period of 1 ms).
std::uint64_t limit_at(std::uint64_t tick) {
  return realtime_limit(0, static_cast<std::int64_t>(tick) * 1'000'000, 1'000'000);
}

TEST(SequenceCheck, LossesAreTheGapsBetweenConsecutiveNumbersTaken) {
  SequenceCheck s;
  for (const std::uint64_t n : {0ULL, 1ULL, 2ULL, 5ULL, 6ULL, 10ULL})
    EXPECT_EQ(s.check(n, limit_at(n)), Verdict::kTaken);
  EXPECT_EQ(s.taken(), 6U);
  EXPECT_EQ(s.lost(), 2U + 3U);  // 3, 4 and 7, 8, 9
  EXPECT_EQ(s.backwards() + s.ahead(), 0U);
  EXPECT_EQ(s.last(), 10U);
}

TEST(SequenceCheck, AStreamThatStartsLateCountsNothingBeforeItsFirst) {
  SequenceCheck s;
  EXPECT_EQ(s.check(40, limit_at(45)), Verdict::kTaken);  // states sent during the handshake, not taken
  EXPECT_EQ(s.check(41, limit_at(46)), Verdict::kTaken);
  EXPECT_EQ(s.lost(), 0U);
}

// The case: one foreign sample numbered near 2^62 among the plant's. Before, the loss
// count read 4611686018427387266 and the ring kept only numbers above it, silencing the plant.
TEST(SequenceCheck, ANumberNear2To62IsAJumpAheadNotALossAndTheStreamGoesOn) {
  SequenceCheck s;
  constexpr std::uint64_t kTicks = 1000;
  for (std::uint64_t t = 0; t < kTicks; ++t) {
    if (t == 300) {
      EXPECT_EQ(s.check(std::uint64_t{1} << 62, limit_at(t)), Verdict::kAhead);
    }
    EXPECT_EQ(s.check(t, limit_at(t)), Verdict::kTaken) << "tick " << t;
  }
  EXPECT_EQ(s.taken(), kTicks);
  EXPECT_EQ(s.lost(), 0U);
  EXPECT_LE(s.lost(), kTicks);
  EXPECT_EQ(s.ahead(), 1U);
  EXPECT_EQ(s.last(), kTicks - 1);
}

TEST(SequenceCheck, AWrappedNumberIsAJumpAheadAndAJumpBackIsBackwards) {
  SequenceCheck s;
  for (std::uint64_t t = 0; t < 500; ++t) ASSERT_EQ(s.check(t, limit_at(t)), Verdict::kTaken);
  EXPECT_EQ(s.check(UINT64_MAX, limit_at(500)), Verdict::kAhead);  // a counter wrapped below 0
  EXPECT_EQ(s.check(UINT64_MAX - 3, limit_at(500)), Verdict::kAhead);
  EXPECT_EQ(s.check(0, limit_at(500)), Verdict::kBackwards);  // wrapped to 0: a jump back
  EXPECT_EQ(s.check(250, limit_at(500)), Verdict::kBackwards);
  EXPECT_EQ(s.check(499, limit_at(500)), Verdict::kBackwards);  // a repeat
  for (std::uint64_t t = 500; t < 1000; ++t) ASSERT_EQ(s.check(t, limit_at(t)), Verdict::kTaken);
  EXPECT_EQ(s.ahead(), 2U);
  EXPECT_EQ(s.backwards(), 3U);
  EXPECT_EQ(s.lost(), 0U);
}

// A writer that starts numbering above the real one (a stranger, if no binding kept it out):
// whatever it sends, the count stays below the ticks run.
TEST(SequenceCheck, NoLossCountAboveTheTicksRunWhateverArrives) {
  SequenceCheck s;
  std::uint64_t x = 0x9e3779b97f4a7c15ULL;
  constexpr std::uint64_t kTicks = 5000;
  for (std::uint64_t t = 0; t < kTicks; ++t) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    (void)s.check(x, limit_at(t));  // a number anywhere in 64 bits
    (void)s.check(t, limit_at(t));
  }
  EXPECT_LE(s.lost(), limit_at(kTicks));
  EXPECT_LE(s.last(), limit_at(kTicks));
  EXPECT_GT(s.ahead(), kTicks - 10);
}

// Before the run's first number, one beyond the limit is the writer's earlier run: dropped and
// counted apart, 64 at most; more are faults (a writer that numbers across runs), and none once
// the run's first is taken.
TEST(SequenceCheck, AnEarlierRunsNumbersBeforeTheFirstAreDroppedApartSixtyFourAtMost) {
  SequenceCheck s;
  for (std::uint64_t i = 0; i < SequenceCheck::kEarlierRunAtMost; ++i)
    ASSERT_EQ(s.check(30'000 + i, limit_at(0)), Verdict::kEarlierRun);
  EXPECT_EQ(s.check(30'100, limit_at(0)), Verdict::kAhead);
  EXPECT_EQ(s.check(0, limit_at(0)), Verdict::kTaken);
  EXPECT_EQ(s.check(30'101, limit_at(1)), Verdict::kAhead);
  EXPECT_EQ(s.earlier_run(), SequenceCheck::kEarlierRunAtMost);
  EXPECT_EQ(s.ahead(), 2U);
  EXPECT_EQ(s.lost(), 0U);
}

TEST(SequenceCheck, TheRealtimeLimitIsThePeriodsElapsedWithATenthOfAPercentAndTwo) {
  EXPECT_EQ(realtime_limit(0, 0, 1'000'000), 2U);
  EXPECT_EQ(realtime_limit(5'000'000, 1'000'000, 1'000'000), 2U);  // before the start: the start's
  EXPECT_EQ(realtime_limit(0, 999'999, 1'000'000), 2U);
  EXPECT_EQ(realtime_limit(0, 1'000'000, 1'000'000), 3U);
  EXPECT_EQ(realtime_limit(0, 1'000'000'000, 1'000'000), 1000U + 1U + 2U);
  // A month at 10 kHz: 2.6e10 periods, 2.6e7 of slack, far below 2^62.
  const std::int64_t month = 30LL * 24 * 3600 * 1'000'000'000;
  EXPECT_EQ(realtime_limit(0, month, 100'000), 25'920'000'000ULL + 25'920'000ULL + 2U);
  EXPECT_EQ(realtime_limit(0, 1, 0), UINT64_MAX);  // no period: no bound
}

}  // namespace
}  // namespace ehlc::io
