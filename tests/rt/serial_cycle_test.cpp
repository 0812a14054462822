// The serial cycle (Mode::kSerialCycle) as the paper runs it: in each cycle of B ticks the frame
// acquired on its first tick is learnt, the compensation inferred from it and extrapolated,
// the regulator added, and the command acts from the next cycle's first tick, held. A law
// that logs every call shows the order, the inputs and the extrapolation.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "ehlc/rt/runtime.h"

namespace ehlc::rt::serial_cycle_test {
namespace {

using control::Command;
using control::CommandMode;
using control::Feedforward;
using control::LawStep;
using control::SensorFrame;
using control::TickInput;

struct Call {
  std::string what;          // "learn", "feedforward", "command"
  std::uint64_t tick;        // the input's tick (the law's clock)
  std::uint64_t frame_tick;  // the tick whose frame the input holds
  std::size_t batch = 0;     // learn: samples in the batch
  std::uint64_t first_sample_tick = 0;
};

struct LoggingLaw {
  struct Model {
    int batches = 0;
  };
  struct Sample {
    std::uint64_t frame_tick;
    double ff;
    double omega_p;
    double command;
  };

  std::vector<Call>* log;
  double gain = 10.0;

  [[nodiscard]] Feedforward feedforward_from_rt(const TickInput& in, const Model&) const noexcept {
    log->push_back({"feedforward", in.tick, in.frame.sequence});
    return {static_cast<double>(in.frame.sequence), 0.0, true};  // c_k = the acquisition's tick
  }
  void command_from_rt(const TickInput& in, const Feedforward& ff, LawStep<Sample>& out) const noexcept {
    log->push_back({"command", in.tick, in.frame.sequence});
    const double p = gain * (in.setpoint.y_m - in.frame.y_m);
    const double ffv = ff.defined ? ff.value : 0.0;
    out = {{p + ffv, CommandMode::kRun}, {in.frame.sequence, ffv, p, p + ffv}};
  }
  void restamp_from_rt(const TickInput& in, const LawStep<Sample>& held, LawStep<Sample>& out) const noexcept {
    out = held;
    out.sample.frame_tick = in.frame.sequence;
  }
  [[nodiscard]] Command hold_from_rt(const TickInput&, const Model&) const noexcept {
    return {0.0, CommandMode::kHold};
  }
  [[nodiscard]] bool frame_valid_from_rt(const SensorFrame&) const noexcept { return true; }
  bool learn(std::span<const Sample> batch, Model& model) const {
    log->push_back({"learn", 0, 0, batch.size(), batch.empty() ? 0 : batch.front().frame_tick});
    ++model.batches;
    return true;
  }
  void check(const Model&) const {}
};
static_assert(control::ControlLaw<LoggingLaw>);

// Frame t holds y = 0 and sequence t; the setpoint is 1 m, so the regulator gives `gain`.
class CountingPlant final : public PlantIo {
 public:
  std::vector<double> written;
  bool read_from_rt(std::uint64_t tick, SensorFrame& out) noexcept override {
    out.sequence = tick;
    out.y_m = 0.0;
    out.valid = control::kSignalPosition;
    return true;
  }
  void write_from_rt(std::uint64_t, const Command& c) noexcept override { written.push_back(c.omega_ref_rad_s); }
};

class ConstantSetpoint final : public SetpointSource {
 public:
  control::Setpoint setpoint_from_rt(std::uint64_t) noexcept override { return {1.0, 0.0, 0.0, false, false}; }
};

struct Outcome {
  std::vector<Call> log;
  std::vector<double> written;
  std::vector<LoggingLaw::Sample> records;
};

Outcome run_serial(bool regulator_every_tick, double gain, std::uint32_t sample_every = 4) {
  Outcome o;
  o.log.reserve(1000);
  CountingPlant plant;
  ConstantSetpoint setpoint;
  const LoggingLaw law{&o.log};
  RuntimeConfig c;
  c.loop.mode = Mode::kSerialCycle;
  c.loop.ticks = 16;  // four cycles of four ticks
  c.schedule.batch_ticks = 4;
  c.schedule.activation_lag_ticks = 1;
  c.schedule.sample_every_ticks = sample_every;
  c.serial.regulator_every_tick = regulator_every_tick;
  c.serial.extrapolation_gain = gain;
  (void)run(
      plant, setpoint, law, LoggingLaw::Model{}, c,
      RecordSink<LoggingLaw::Sample>([&](const TickRecord<LoggingLaw::Sample>& r) { o.records.push_back(r.sample); }));
  o.written = plant.written;
  return o;
}

TEST(SerialCycle, EveryPartActsOncePerCycleInThePapersOrder) {
  const Outcome o = run_serial(false, 1.0);
  // Cycles end at ticks 4, 8 and 12: each learns the cycle's one sample (acquired on its first
  // tick), then infers from that acquisition, then adds the regulator, in that order.
  // The run's 16 ticks; the safe stop after them calls the law too (its own tests say how).
  std::vector<std::string> order;
  std::vector<Call> log;
  for (const Call& c : o.log) {
    if (c.tick >= 16) continue;
    order.push_back(c.what);
    log.push_back(c);
  }
  EXPECT_EQ(order, (std::vector<std::string>{"learn", "feedforward", "command", "learn", "feedforward", "command",
                                             "learn", "feedforward", "command"}));
  for (std::size_t k = 0; k < 3; ++k) {
    const Call& learn = log[3 * k];
    const Call& ff = log[3 * k + 1];
    const Call& cmd = log[3 * k + 2];
    EXPECT_EQ(learn.batch, 1U) << "one sample per cycle";
    EXPECT_EQ(learn.first_sample_tick, 4 * k) << "the sample acquired on the cycle's first tick";
    EXPECT_EQ(ff.frame_tick, 4 * k) << "inferred from the same acquisition";
    EXPECT_EQ(ff.tick, 4 * (k + 1)) << "the computation ends one cycle later";
    EXPECT_EQ(cmd.frame_tick, 4 * k);
  }
}

TEST(SerialCycle, TheCommandActsFromTheNextCycleAndIsHeldOverIt) {
  const Outcome o = run_serial(false, 0.0);
  ASSERT_GT(o.written.size(), 16U);  // the run's 16 ticks, then the safe stop's
  // Ticks 0-3: nothing computed yet, zero. Cycle k >= 1: regulator 10 plus c = 4 (k - 1).
  for (std::size_t t = 0; t < 16; ++t) {
    const double expected = t < 4 ? 0.0 : 10.0 + 4.0 * static_cast<double>(t / 4 - 1);
    EXPECT_DOUBLE_EQ(o.written[t], expected) << "tick " << t;
    EXPECT_EQ(o.records[t].frame_tick, t) << "each record shows its own tick's measurements";
  }
}

TEST(SerialCycle, TheCompensationIsExtrapolatedByTheGain) {
  // c_k = 4k at the cycle ending at 4 (k + 1); applied c_k + g (c_k - c_{k-1}); the first has
  // nothing to extrapolate from.
  for (const double g : {0.0, 0.5, 1.0, 2.0}) {
    const Outcome o = run_serial(false, g);
    EXPECT_DOUBLE_EQ(o.records[4].ff, 0.0) << g;
    EXPECT_DOUBLE_EQ(o.records[8].ff, 4.0 + g * 4.0) << g;
    EXPECT_DOUBLE_EQ(o.records[15].ff, 8.0 + g * 4.0) << g;
  }
}

TEST(SerialCycle, WithTheRegulatorEveryTickOnlyTheCompensationIsDelayed) {
  const Outcome o = run_serial(true, 1.0, 1);
  std::size_t commands = 0;
  std::size_t learnt_samples = 0;
  for (const Call& c : o.log) {
    if (c.what == "command" && c.tick < 16) {  // the run's ticks, not the safe stop's after them
      EXPECT_EQ(c.frame_tick, c.tick) << "the regulator works on each tick's own frame";
      ++commands;
    }
    if (c.what == "learn") learnt_samples += c.batch;
  }
  EXPECT_EQ(commands, 16U);
  EXPECT_EQ(learnt_samples, 12U) << "every tick's sample of the three finished cycles";
  for (std::size_t t = 0; t < 4; ++t) EXPECT_DOUBLE_EQ(o.written[t], 10.0) << "the regulator acts from the start";
}

TEST(SerialCycle, TheSampleStrideAndGainAreValidated) {
  RuntimeConfig c;
  c.schedule.batch_ticks = 4;
  c.schedule.sample_every_ticks = 5;
  EXPECT_THROW(validate(c), std::invalid_argument);
  c.schedule.sample_every_ticks = 0;
  EXPECT_THROW(validate(c), std::invalid_argument);
  c.schedule.sample_every_ticks = 4;
  c.serial.extrapolation_gain = std::numeric_limits<double>::infinity();
  EXPECT_THROW(validate(c), std::invalid_argument);
}

}  // namespace
}  // namespace ehlc::rt::serial_cycle_test
