// Internal to the runtime: one control tick, the fast thread's work per period, around a
// control law. Read the plant's frame and the setpoint (a missing or invalid frame is counted
// and the last valid one held), infer the feedforward from the active model, let the law
// combine it with its feedback, write the command, return the tick's record. Every mode uses
// it; the tests run it under the allocation and lock counter.
#pragma once

#include <cstdint>
#include <span>

#include "ehlc/control/law.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/record.h"

namespace ehlc::rt::detail {

template <control::ControlLaw Law>
class FastTick {
 public:
  using Model = typename Law::Model;
  using Record = TickRecord<typename Law::Sample>;

  FastTick(const Law& law, PlantIo& plant, SetpointSource& setpoints) noexcept
      : law_(law), plant_(plant), setpoints_(setpoints) {}

  // [rt-begin] the fast thread, every tick
  /// Reads the frame and the setpoint of tick t.
  void read_from_rt(std::uint64_t t, LoopStats& stats) noexcept {
    control::SensorFrame frame;
    if (!plant_.read_from_rt(t, frame)) {
      ++stats.sensor_misses;
    } else if (!law_.frame_valid_from_rt(frame)) {
      ++stats.invalid_frames;
    } else {
      in_.frame = frame;
    }
    in_.tick = t;
    in_.setpoint = setpoints_.setpoint_from_rt(t);
  }

  /// Whether the plant has ended the run (PlantIo::ended_from_rt).
  [[nodiscard]] bool plant_ended_from_rt() const noexcept { return plant_.ended_from_rt(); }

  /// What the fast thread knows at the tick read last.
  [[nodiscard]] const control::TickInput& input() const noexcept { return in_; }

  /// The model's part of the command at the tick read last.
  [[nodiscard]] control::Feedforward feedforward_from_rt(const Model& model) const noexcept {
    return law_.feedforward_from_rt(in_, model);
  }

  /// The law's command at the tick read last, written to the plant; the tick's record.
  Record write_from_rt(const control::Feedforward& ff, std::uint64_t model_version) noexcept {
    const control::LawStep<typename Law::Sample> step = law_.command_from_rt(in_, ff);
    plant_.write_from_rt(in_.tick, step.command);
    return {in_.tick, model_version, step.command, step.sample};
  }

  /// A step computed earlier (the serial cycle's), written again at the tick read last; the
  /// record carries this tick's measurements (ControlLaw's restamp_from_rt).
  Record write_held_from_rt(const control::LawStep<typename Law::Sample>& held, std::uint64_t model_version) noexcept {
    const control::LawStep<typename Law::Sample> step = law_.restamp_from_rt(in_, held);
    plant_.write_from_rt(in_.tick, step.command);
    return {in_.tick, model_version, step.command, step.sample};
  }
  // [rt-end]

 private:
  const Law& law_;
  PlantIo& plant_;
  SetpointSource& setpoints_;
  control::TickInput in_{};
};

/// The learner's side: learns a batch into its private model through the law, keeps the last
/// accepted model and counts versions (one per accepted batch).
template <control::ControlLaw Law>
class BatchLearner {
 public:
  using Model = typename Law::Model;
  BatchLearner(const Law& law, const Model& initial) : law_(law), model_(initial), last_good_(initial) {}

  /// True when the batch was learnt and accepted; false: refused, back to the last accepted model.
  bool learn(std::span<const typename Law::Sample> batch) {
    if (!law_.learn(batch, model_)) {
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
