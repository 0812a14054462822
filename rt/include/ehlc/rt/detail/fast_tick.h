// Internal to the runtime: one control tick, the fast thread's work per period, around a
// control law and the axis's supervisor (supervisor.h). Read the plant's frame and the setpoint
// (a missing or refused frame is counted and the last valid one held; the supervisor checks
// both), infer the feedforward from the active model, let the law combine it with its feedback
// while the axis runs, or let the supervisor's state say what to command (the controlled stop,
// the hold, the valve), check the command, write it, return the tick's record. Every mode uses
// it; the tests run it under the allocation and lock counter.
#pragma once

#include <cstdint>
#include <span>

#include "ehlc/control/law.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/detail/supervisor.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/record.h"

namespace ehlc::rt::detail {

template <control::ControlLaw Law>
class FastTick {
 public:
  using Model = typename Law::Model;
  using Step = control::LawStep<typename Law::Sample>;
  using Record = TickRecord<typename Law::Sample>;

  FastTick(const Law& law, PlantIo& plant, SetpointSource& setpoints, Supervisor& supervisor) noexcept
      : law_(law), plant_(plant), setpoints_(setpoints), sup_(supervisor) {}

  // [rt-begin] the fast thread, every tick
  /// Reads the frame and the setpoint of tick t, and advances the axis's state.
  void read_from_rt(std::uint64_t t, LoopStats& stats) noexcept {
    // The setpoint first: by the time the supervisor reads it, after the frame, the source's
    // stores have left the store buffer (read at once, a wider load stalled on them).
    const control::Setpoint setpoint = setpoints_.setpoint_from_rt(t);
    // The plant writes straight into the frame in use, the last valid one kept aside: a copy
    // of a frame just written (a wider load over the plant's stores) cannot be forwarded from
    // the store buffer, and stalled the tick by a few ns every period.
    held_ = in_.frame;
    in_.frame = control::SensorFrame{};
    const bool fresh = plant_.read_from_rt(t, in_.frame);
    if (!fresh) ++stats.sensor_misses;
    const bool law_valid = fresh && law_.frame_valid_from_rt(in_.frame);
    if (!sup_.frame_from_rt(t, fresh, law_valid, in_.frame)) {
      if (fresh) ++stats.invalid_frames;
      in_.frame = held_;
    }
    if (!fresh && !sup_.has_frame()) sup_.no_frame_yet_from_rt(t);
    sup_.frame_in_use_from_rt(in_.frame);
    in_.tick = t;
    sup_.setpoint_from_rt(t, setpoint, in_.setpoint);
    sup_.advance_from_rt(t, in_.frame);
  }

  /// Whether the plant has ended the run (PlantIo::ended_from_rt).
  [[nodiscard]] bool plant_ended_from_rt() const noexcept { return plant_.ended_from_rt(); }

  /// What the fast thread knows at the tick read last.
  [[nodiscard]] const control::TickInput& input() const noexcept { return in_; }

  /// The model's part of the command at the tick read last.
  [[nodiscard]] control::Feedforward feedforward_from_rt(const Model& model) const noexcept {
    return law_.feedforward_from_rt(in_, model);
  }

  /// The tick's command, written to the plant; the tick's record, written in `out` (where it
  /// is to be read: a ring's slot). Running: the law's, from `ff`; otherwise what the
  /// axis's state commands, with `model` for the hold. `out.skipped_before` is the caller's.
  void write_from_rt(const control::Feedforward& ff, const Model& model, std::uint64_t model_version,
                     Record& out) noexcept {
    if (sup_.running()) {
      law_.command_from_rt(in_, ff, out);
    } else {
      stop_step_from_rt(model, out);
    }
    finish_from_rt(model_version, out);
  }

  /// A step computed earlier (the serial cycle's), written again at the tick read last while
  /// running; the record carries this tick's measurements (ControlLaw's restamp_from_rt).
  void write_held_from_rt(const Step& held, const Model& model, std::uint64_t model_version, Record& out) noexcept {
    if (sup_.running()) {
      law_.restamp_from_rt(in_, held, out);
    } else {
      stop_step_from_rt(model, out);
    }
    finish_from_rt(model_version, out);
  }
  // [rt-end]

 private:
  // [rt-begin] the fast thread, every tick
  // What the axis's state commands when it is not running. The sample is the law's view of
  // the tick against what it tracks (the ramp or the hold); the command is the state's.
  void stop_step_from_rt(const Model& model, Step& step) const noexcept {
    control::TickInput in = in_;
    in.setpoint = sup_.stop_setpoint();
    law_.command_from_rt(in, {}, step);
    switch (sup_.state()) {
      case AxisState::kStopping:  // the ramp, tracked with its velocity (law.h: hold_from_rt)
        step.command = {law_.hold_from_rt(in, model).omega_ref_rad_s, control::CommandMode::kRun};
        return;
      case AxisState::kEnabling:
      case AxisState::kHolding:
        step.command = law_.hold_from_rt(in, model);
        step.command.mode = control::CommandMode::kHold;
        return;
      case AxisState::kBraking:
        step.command = {sup_.brake_with_hold() ? law_.hold_from_rt(in, model).omega_ref_rad_s : 0.0,
                        control::CommandMode::kBrake};
        return;
      case AxisState::kRunning:
      case AxisState::kDisabled:
      case AxisState::kFaulted: break;
    }
    step.command = {0.0, control::CommandMode::kBrake};
  }

  void finish_from_rt(std::uint64_t model_version, Record& out) noexcept {
    out.command = sup_.final_command_from_rt(in_.tick, out.command);
    plant_.write_from_rt(in_.tick, out.command);
    out.tick = in_.tick;
    out.model_version = model_version;
    out.state = sup_.state();
    out.skipped_before = 0;
  }
  // [rt-end]

  const Law& law_;
  PlantIo& plant_;
  SetpointSource& setpoints_;
  Supervisor& sup_;
  control::TickInput in_{};
  control::SensorFrame held_{};  // the frame in use before this tick's read
};

/// The learner's side: learns a batch into its private model through the law, keeps the last
/// accepted model and counts versions (one per accepted batch).
template <control::ControlLaw Law>
class BatchLearner {
 public:
  using Model = typename Law::Model;
  BatchLearner(const Law& law, const Model& initial) : law_(law), model_(initial), last_good_(initial) {}

  /// True when the batch was learnt and accepted; false: refused, back to the last accepted
  /// model. If the law throws, the model is back to the last accepted one and the exception
  /// goes on.
  bool learn(std::span<const typename Law::Sample> batch) {
    bool ok = false;
    try {
      ok = law_.learn(batch, model_);
    } catch (...) {
      model_ = last_good_;
      throw;
    }
    if (!ok) {
      model_ = last_good_;
      return false;
    }
    last_good_ = model_;
    ++version_;
    return true;
  }
  [[nodiscard]] const Model& model() const noexcept { return model_; }
  [[nodiscard]] std::uint64_t version() const noexcept { return version_; }

 private:
  const Law& law_;
  Model model_;
  Model last_good_;
  std::uint64_t version_ = 0;
};

}  // namespace ehlc::rt::detail
