// What the runtime (rt/) is generic over: a control law, as a value it runs. rt sequences the
// ticks, the threads, the learning batches and the snapshot exchange; the law says what a tick
// computes, what a batch teaches its model, and what holding the axis means.
//
// Per tick, on the fast thread (real-time safe: noexcept, no allocation, no lock, bounded):
//
//     ff   = law.feedforward_from_rt(in, model)   the model's part (inference), e.g. omega_comp
//     law.command_from_rt(in, ff, step)           with the feedback, limited: the Command and the
//                                                 tick's Sample (for the learner and telemetry)
//
// The step is written in `step`, not returned: rt has the law write it in the tick's record
// where the record will be read (a ring's slot; rt/record.h). Returned, it was copied with loads
// wider than the law's stores, which the store buffer cannot forward: a stall every tick.
//
// Two steps, not one, because the paper's serial loop (rt's serial cycle) computes the
// feedforward once per 200 ms cycle from data one cycle old and extrapolates it; every other
// mode calls both in a row (step_from_rt below). When the serial loop runs the feedback once
// per cycle too, it holds the cycle's step and each tick asks
//
//     law.restamp_from_rt(in, held, step)         the held command, this tick's measurements
//
// so that the record of every tick shows what the plant did under the held command.
//
// Per batch, on the learner's thread: law.learn(batch, model) updates the learner's copy of
// the model from the batch's samples and returns false when the result is not acceptable (a
// rule out of bounds, say); rt then goes back to the last accepted model.
//
// Safety, defined by the law and sequenced by rt (the safe stop, rt/safety.h):
//   law.frame_valid_from_rt(frame)   whether a sensor frame holds every signal the law uses, finite;
//                                    rt treats a frame that fails like a missed sample
//   law.hold_from_rt(in, model)      the command that holds the piston at in.setpoint.y_m
//                                    (mode kHold). Not simply zero speed: with a vertical load
//                                    the pump's leakage lets the piston sink at zero speed.
//                                    With a setpoint velocity (the controlled stop's ramp, which
//                                    rt passes with has_velocity) it tracks the ramp with the
//                                    model's speed for that velocity, learning nothing.
// Setup: law.check(model) throws std::invalid_argument when a model does not fit the law (the
// wrong number of inputs, say), before any thread starts.
//
// The fast thread and the learner share the law read-only: every method is const.
#pragma once

#include <concepts>
#include <cstdint>
#include <span>
#include <type_traits>

#include "ehlc/control/signals.h"

namespace ehlc::control {

/// What the fast thread knows at one tick.
struct TickInput {
  std::uint64_t tick = 0;
  SensorFrame frame;  ///< the latest valid frame (held over a missed or invalid one)
  Setpoint setpoint;
};

/// The model's part of a command, as the law inferred it.
struct Feedforward {
  double value = 0.0;        ///< in the law's units (rad/s for omega_comp, m for a position)
  double null_weight = 1.0;  ///< share of the inference resting on rules no data has reached
  bool defined = false;      ///< false: the model knows nothing here, or it is not in use
};

/// One tick's output: the command for the plant and the law's record of the tick.
template <typename Sample>
struct LawStep {
  Command command;
  Sample sample{};
};

// clang-format off: clang-format 14 splits `{ e } noexcept -> T` requirements apart
template <typename L>
concept ControlLaw = std::copyable<typename L::Model> && std::is_trivially_copyable_v<typename L::Sample> &&
    requires(const L& law, const TickInput& in, const typename L::Model& model, typename L::Model& learnt,
             const Feedforward& ff, std::span<const typename L::Sample> batch, const SensorFrame& frame,
             const LawStep<typename L::Sample>& held, LawStep<typename L::Sample>& step) {
  { law.feedforward_from_rt(in, model) }
  noexcept->std::same_as<Feedforward>;
  { law.command_from_rt(in, ff, step) }
  noexcept->std::same_as<void>;
  { law.hold_from_rt(in, model) }
  noexcept->std::same_as<Command>;
  { law.frame_valid_from_rt(frame) }
  noexcept->std::same_as<bool>;
  { law.restamp_from_rt(in, held, step) }
  noexcept->std::same_as<void>;
  { law.learn(batch, learnt) } -> std::same_as<bool>;
  law.check(model);
};
// clang-format on

/// Both per-tick steps in a row: what every mode but the serial loop does.
template <ControlLaw L>
[[nodiscard]] LawStep<typename L::Sample> step_from_rt(const L& law, const TickInput& in,
                                                       const typename L::Model& model) noexcept {
  LawStep<typename L::Sample> step;
  law.command_from_rt(in, law.feedforward_from_rt(in, model), step);
  return step;
}

}  // namespace ehlc::control
