// The sequence numbers of one bound writer's stream, as they arrive (the plant's states at the
// controller, the controller's commands at the plant), checked against what that writer can have
// sent by then. A loss is a gap between two consecutive numbers taken, each gap bounded by the
// caller's limit; a number at or below the last one taken (a repeat, a jump back, a wrap) or
// beyond the limit (a jump ahead) is a fault with a counter of its own: the sample is refused,
// and it never becomes the number that later ones are compared with. One wild number (2^62, a
// wrapped counter) therefore neither counts 10^18 losses nor silences the real stream, as a
// count of last - first + 1 - taken and a "newest above the highest seen" filter did.
//
// The limit is the caller's: the periods elapsed since the writer could first have heard of the
// run (realtime_limit), or, in lockstep, the answers the other side has given. Before the run's
// first number taken, one beyond the limit is the writer's earlier run (a node publishes until it
// sees its peer's stop event, checked every 64 periods): up to kEarlierRunAtMost of them are
// dropped and counted apart, not as faults; beyond that they are faults (a writer that numbers
// across runs).
#pragma once

#include <cstdint>

namespace ehlc::io {

class SequenceCheck {
 public:
  enum class Verdict : std::uint8_t {
    kTaken,       ///< above the last one taken and within the limit; the numbers between, lost
    kBackwards,   ///< at or below the last one taken: refused
    kAhead,       ///< beyond the limit, more than the writer can have sent: refused
    kEarlierRun,  ///< beyond the limit before the run's first: the writer's earlier run, dropped
  };
  static constexpr std::uint64_t kEarlierRunAtMost = 64;

  /// `limit`: the highest sequence number the writer can have sent by now.
  Verdict check(std::uint64_t sequence, std::uint64_t limit) noexcept {
    if (sequence > limit && taken_ == 0 && earlier_run_ < kEarlierRunAtMost) {
      ++earlier_run_;
      return Verdict::kEarlierRun;
    }
    if (sequence > limit) {
      ++ahead_;
      return Verdict::kAhead;
    }
    if (taken_ > 0 && sequence <= last_) {
      ++backwards_;
      return Verdict::kBackwards;
    }
    if (taken_ > 0) lost_ += sequence - last_ - 1;  // < limit - last: bounded by the elapsed ticks
    last_ = sequence;
    ++taken_;
    return Verdict::kTaken;
  }

  /// Numbers skipped between consecutive ones taken: samples the writer sent that never came.
  [[nodiscard]] std::uint64_t lost() const noexcept { return lost_; }
  [[nodiscard]] std::uint64_t taken() const noexcept { return taken_; }
  [[nodiscard]] std::uint64_t backwards() const noexcept { return backwards_; }
  [[nodiscard]] std::uint64_t ahead() const noexcept { return ahead_; }
  /// The earlier run's, dropped before this run's first.
  [[nodiscard]] std::uint64_t earlier_run() const noexcept { return earlier_run_; }
  /// The last number taken (0 before the first).
  [[nodiscard]] std::uint64_t last() const noexcept { return last_; }

 private:
  std::uint64_t last_ = 0;
  std::uint64_t taken_ = 0;
  std::uint64_t lost_ = 0;
  std::uint64_t backwards_ = 0;
  std::uint64_t ahead_ = 0;
  std::uint64_t earlier_run_ = 0;
};

/// The highest sequence number a writer that numbers one sample per period from 0, and that
/// started no earlier than `since_ns`, can have sent by `now_ns` (one clock): the periods
/// elapsed, 0.1 % more for a writer whose clock runs fast (a crystal's error is 10^-4 at most),
/// and 2 more for the sample at the start and one period's rounding.
[[nodiscard]] constexpr std::uint64_t realtime_limit(std::int64_t since_ns, std::int64_t now_ns,
                                                     std::int64_t period_ns) noexcept {
  if (period_ns <= 0) return UINT64_MAX;
  const std::uint64_t periods = now_ns > since_ns ? static_cast<std::uint64_t>((now_ns - since_ns) / period_ns) : 0;
  return periods + periods / 1000 + 2;
}

}  // namespace ehlc::io
