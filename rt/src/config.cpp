#include "ehlc/rt/config.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "ehlc/rt/activation.h"

namespace ehlc::rt {

const char* mode_name(Mode m) noexcept {
  switch (m) {
    case Mode::kSingleThread: return "single-thread";
    case Mode::kLockstep: return "lockstep";
    case Mode::kRealtime: return "realtime";
    case Mode::kSerialCycle: return "serial-cycle";
  }
  return "?";
}

ThreadPlacement ThreadPlacement::two_core() noexcept {
  ThreadPlacement p;
  p.fast = {.enabled = true, .fifo = true, .priority = 80, .cpu = 1, .lock_memory = true};
  p.slow = {.enabled = true, .fifo = false, .priority = 0, .cpu = 0, .lock_memory = false};
  return p;
}

void validate(const RuntimeConfig& c) {
  if (c.loop.period_ns < 10'000 || c.loop.period_ns > 1'000'000'000) {
    throw std::invalid_argument("period_ns must be in [10 us, 1 s]");
  }
  const LearningSchedule& s = c.schedule;
  if (s.batch_ticks == 0) throw std::invalid_argument("batch_ticks must be >= 1");
  if (s.activation_lag_ticks == 0) throw std::invalid_argument("activation_lag_ticks must be >= 1");
  if (std::uint64_t{s.batch_ticks} + s.activation_lag_ticks > kRingCapacity / 2) {
    throw std::invalid_argument("batch_ticks + activation_lag_ticks must be at most " +
                                std::to_string(kRingCapacity / 2) + " (the sample ring's half capacity)");
  }
  if (s.sample_every_ticks == 0 || s.sample_every_ticks > s.batch_ticks) {
    throw std::invalid_argument("sample_every_ticks must be in [1, batch_ticks]");
  }
  if (!std::isfinite(c.serial.extrapolation_gain)) throw std::invalid_argument("extrapolation_gain must be finite");
  validate(c.safety);
}

ActivationSchedule::ActivationSchedule(const LearningSchedule& s, std::uint64_t run_ticks) noexcept
    : learn_(s.learn),
      from_(s.learn_from_tick),
      batch_(s.batch_ticks),
      lag_(s.activation_lag_ticks),
      stride_(s.sample_every_ticks == 0 ? 1 : s.sample_every_ticks),
      ticks_(run_ticks) {
  // In closed form: a service's segment is 2^52 ticks long (a loop over its batches would not end).
  activations_ = activations_through(ticks_ == 0 ? 0 : ticks_ - 1);
}

}  // namespace ehlc::rt
