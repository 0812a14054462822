// Logical time: which batches are learnt and at which tick each snapshot becomes active. Every
// mode asks this one schedule, so single-thread, lockstep and real-time runs agree tick for
// tick. With batch B and lag L, batch j holds ticks [jB, (j+1)B - 1]; its snapshot becomes
// active exactly at tick (j+1)B - 1 + L. A batch is learnt when learning is on and it ends at
// or after learn_from_tick; it is published only when its activation tick lies within the run.
#pragma once

#include <cstdint>

#include "ehlc/rt/config.h"

namespace ehlc::rt {

class ActivationSchedule {
 public:
  ActivationSchedule(const LearningSchedule& schedule, std::uint64_t run_ticks) noexcept;

  // [rt-begin] asked by the fast thread every tick
  /// Whether `tick` is the last of its batch.
  [[nodiscard]] bool ends_batch(std::uint64_t tick) const noexcept { return (tick + 1) % batch_ == 0; }
  /// Whether `tick` is the first of its batch (the serial loop's cycle boundary).
  [[nodiscard]] bool starts_batch(std::uint64_t tick) const noexcept { return tick % batch_ == 0; }
  /// Whether the sample of `tick` goes into its batch (LearningSchedule::sample_every_ticks).
  [[nodiscard]] bool samples(std::uint64_t tick) const noexcept { return (tick % batch_) % stride_ == 0; }
  /// Whether the batch ending at `batch_end` is learnt.
  [[nodiscard]] bool learns(std::uint64_t batch_end) const noexcept { return learn_ && batch_end >= from_; }
  /// Whether the batch ending at `batch_end` is learnt and its snapshot activates within the run.
  [[nodiscard]] bool publishes(std::uint64_t batch_end) const noexcept {
    return learns(batch_end) && batch_end + lag_ < ticks_;
  }
  /// The tick at which the snapshot of the batch ending at `batch_end` becomes active.
  [[nodiscard]] std::uint64_t activation_tick(std::uint64_t batch_end) const noexcept { return batch_end + lag_; }
  /// Whether a snapshot becomes active at `tick`.
  [[nodiscard]] bool activates_at(std::uint64_t tick) const noexcept {
    return tick >= lag_ && ends_batch(tick - lag_) && publishes(tick - lag_);
  }
  /// How many snapshots become active at or before `tick` within the run (ticks skipped after
  /// an overrun included: a snapshot whose tick was skipped is due all the same).
  [[nodiscard]] std::uint64_t activations_through(std::uint64_t tick) const noexcept {
    if (!learn_ || ticks_ == 0) return 0;
    const std::uint64_t last = tick < ticks_ ? tick : ticks_ - 1;
    if (last < lag_) return 0;
    const std::uint64_t k_max = (last - lag_ + 1) / batch_;  // batches k ending at k*batch - 1 <= last - lag
    const std::uint64_t k_min = from_ / batch_ + 1;          // the first learnt: k*batch - 1 >= from
    return k_max >= k_min ? k_max - k_min + 1 : 0;
  }
  /// The tick at which the run's n-th snapshot (from 0) becomes active.
  [[nodiscard]] std::uint64_t nth_activation_tick(std::uint64_t n) const noexcept {
    return (from_ / batch_ + 1 + n) * batch_ - 1 + lag_;
  }
  // [rt-end]
  /// How many snapshots become active within the run.
  [[nodiscard]] std::uint64_t activations() const noexcept { return activations_; }
  [[nodiscard]] std::uint32_t batch_ticks() const noexcept { return batch_; }

 private:
  bool learn_;
  std::uint64_t from_;
  std::uint32_t batch_;
  std::uint32_t lag_;
  std::uint32_t stride_;
  std::uint64_t ticks_;
  std::uint64_t activations_ = 0;
};

}  // namespace ehlc::rt
