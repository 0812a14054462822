// A control law written only here, run through the real runtime: rt is generic over the law,
// so a new controller needs no change under rt/. The law is a P regulator with a dead-zone
// inverse (the pump speed jumps across the band where the piston does not move, in the
// direction the reference moves) and no learning; its "model" only counts the batches the
// learner handed it, so the snapshot exchange runs with a model type rt has never seen.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "ehlc/control/law.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/plant/dead_zone.h"
#include "ehlc/rt/runtime.h"

namespace ehlc::rt {
namespace {

using control::Command;
using control::CommandMode;
using control::Feedforward;
using control::LawStep;
using control::SensorFrame;
using control::TickInput;

struct DeadZoneInverseLaw {
  struct Model {
    std::uint64_t batches = 0;
  };
  struct Sample {
    double y_ref_m;
    double y_m;
    double omega_ff_rad_s;
    double omega_ref_rad_s;
  };

  double gain_rad_s_per_m = 5000.0;
  double limit_rad_s = 157.08;
  double extend_rad_s = 0.0;   // the band's upper edge: the least speed that extends
  double retract_rad_s = 0.0;  // the band's lower edge

  [[nodiscard]] double limited(double omega) const noexcept {
    return omega > limit_rad_s ? limit_rad_s : (omega < -limit_rad_s ? -limit_rad_s : omega);
  }
  [[nodiscard]] Feedforward feedforward_from_rt(const TickInput& in, const Model&) const noexcept {
    if (!in.setpoint.has_velocity || in.setpoint.v_m_s == 0.0) return {};
    return {in.setpoint.v_m_s > 0.0 ? extend_rad_s : retract_rad_s, 0.0, true};
  }
  void command_from_rt(const TickInput& in, const Feedforward& ff, LawStep<Sample>& out) const noexcept {
    const double ff_value = ff.defined ? ff.value : 0.0;
    const double omega = limited(gain_rad_s_per_m * (in.setpoint.y_m - in.frame.y_m) + ff_value);
    out = {{omega, CommandMode::kRun}, {in.setpoint.y_m, in.frame.y_m, ff_value, omega}};
  }
  [[nodiscard]] Command hold_from_rt(const TickInput& in, const Model&) const noexcept {
    return {limited(gain_rad_s_per_m * (in.setpoint.y_m - in.frame.y_m)), CommandMode::kHold};
  }
  [[nodiscard]] bool frame_valid_from_rt(const SensorFrame& frame) const noexcept {
    return frame.has(control::kSignalPosition);
  }
  void restamp_from_rt(const TickInput& in, const LawStep<Sample>& held, LawStep<Sample>& out) const noexcept {
    out = held;
    out.sample.y_ref_m = in.setpoint.y_m;
    out.sample.y_m = in.frame.y_m;
  }
  bool learn(std::span<const Sample>, Model& model) const {
    ++model.batches;
    return true;
  }
  void check(const Model&) const {}
};
static_assert(control::ControlLaw<DeadZoneInverseLaw>);

constexpr control::Reference kTrackedSine{control::Reference::Shape::kSine, 0.125, 0.05, 0.1};
constexpr std::uint64_t kTicks = 3000;

struct Outcome {
  RunResult<DeadZoneInverseLaw::Model> result;
  std::vector<TickRecord<DeadZoneInverseLaw::Sample>> records;
};

Outcome run_law(const DeadZoneInverseLaw& law, Mode mode) {
  plant::Actuator actuator{plant::ActuatorParams{}};
  actuator.reset(kTrackedSine.at(0.0));
  io::SimulatedPlant sim(actuator, 1e-3);
  io::ReferenceSetpoints setpoints(kTrackedSine, 1'000'000);
  RuntimeConfig c;
  c.loop.mode = mode;
  c.loop.ticks = kTicks;
  // A loaded VM without real-time scheduling overruns several ticks in a row now and then: the
  // overrun trip (5 in a row) ended the real-time run after about 500 ticks under load. It is
  // not what this test is about (AxisSafety.ConsecutiveOverrunsTripAControlledStop is).
  c.safety.overruns_trip = 1'000'000;
  std::vector<TickRecord<DeadZoneInverseLaw::Sample>> records;
  records.reserve(kTicks);
  RunResult<DeadZoneInverseLaw::Model> r =
      run(sim, setpoints, law, DeadZoneInverseLaw::Model{}, c,
          [&](const TickRecord<DeadZoneInverseLaw::Sample>& record) { records.push_back(record); });
  return {std::move(r), std::move(records)};
}

double rms_error_mm(const std::vector<TickRecord<DeadZoneInverseLaw::Sample>>& records) {
  double sum = 0.0;
  for (const auto& r : records) sum += (r.sample.y_ref_m - r.sample.y_m) * (r.sample.y_ref_m - r.sample.y_m);
  return 1000.0 * std::sqrt(sum / static_cast<double>(records.size()));
}

TEST(CustomLaw, ALawDefinedOnlyInATestRunsOnTheTwoThreadRuntime) {
  const plant::DeadZone dz = plant::measure_dead_zone(plant::ActuatorParams{});
  DeadZoneInverseLaw law;
  law.extend_rad_s = dz.upper_rad_s;
  law.retract_rad_s = dz.lower_rad_s;
  const Outcome single = run_law(law, Mode::kSingleThread);
  const Outcome lockstep = run_law(law, Mode::kLockstep);
  const Outcome realtime = run_law(law, Mode::kRealtime);
  DeadZoneInverseLaw p_only = law;
  p_only.extend_rad_s = 0.0;
  p_only.retract_rad_s = 0.0;
  const Outcome plain = run_law(p_only, Mode::kLockstep);
  std::printf(
      "  dead-zone band [%.2f, %.2f] rad/s; RMS error %.3f mm with its inverse, %.3f mm with the P "
      "regulator alone; %llu snapshots applied in lockstep, %llu in real time (%llu late)\n",
      dz.lower_rad_s, dz.upper_rad_s, rms_error_mm(lockstep.records), rms_error_mm(plain.records),
      static_cast<unsigned long long>(lockstep.result.stats.snapshots_applied),
      static_cast<unsigned long long>(realtime.result.stats.snapshots_applied),
      static_cast<unsigned long long>(realtime.result.stats.late_snapshots));

  // Every tick ran the law: each record's command is the law's formula on that record's inputs.
  ASSERT_EQ(lockstep.records.size(), kTicks + lockstep.result.stop.tail_ticks);  // the run, then its safe stop
  for (std::size_t i = 0; i < kTicks; ++i) {
    const auto& r = lockstep.records[i];
    ASSERT_EQ(r.tick, i);
    const double expected =
        law.limited(law.gain_rad_s_per_m * (r.sample.y_ref_m - r.sample.y_m) + r.sample.omega_ff_rad_s);
    ASSERT_EQ(r.command.omega_ref_rad_s, expected) << "tick " << i;
    ASSERT_EQ(r.command.mode, CommandMode::kRun);
  }
  // The learner thread handed the law every batch whose snapshot activates within the run
  // (batches of 200 ending at 199 ... 2799), and the fast thread applied each snapshot.
  EXPECT_EQ(lockstep.result.snapshots_published, 14U);
  EXPECT_EQ(lockstep.result.final_model.batches, 14U);
  EXPECT_EQ(lockstep.result.stats.snapshots_applied, 14U);
  EXPECT_EQ(lockstep.records[kTicks - 1].model_version, 14U);
  // The commands do not depend on the model, so every mode gives the same stream, paced or not,
  // unless the VM made the real-time loop skip ticks after an overrun (counted).
  EXPECT_EQ(lockstep.result.command_hash, single.result.command_hash);
  if (realtime.result.stats.skipped_ticks == 0) {
    EXPECT_EQ(realtime.result.command_hash, single.result.command_hash);
  }
  EXPECT_EQ(realtime.result.stop.cause, StopCause::kDone) << stop_cause_name(realtime.result.stop.cause);
  EXPECT_EQ(realtime.result.stats.wake_latency.count() + realtime.result.stats.skipped_ticks, kTicks);
  EXPECT_GE(realtime.result.stats.loop_wall_ns, 2'900'000'000);  // paced at 1 ms
  // And the law is a controller, not a stub: the dead-zone inverse tracks better than P alone.
  EXPECT_LT(rms_error_mm(lockstep.records), rms_error_mm(plain.records));
}

}  // namespace
}  // namespace ehlc::rt
