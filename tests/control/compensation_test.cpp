// The paper's controllers as a control law: the tick formulas of each topology, the frame
// check, the hold command on the simulated actuator, learning and its bound, and the
// real-time contract of the per-tick methods.
#include "ehlc/control/compensation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

#include "../support/alloc_guard.h"
#include "ehlc/plant/actuator.h"

namespace ehlc::control {
namespace {

using fuzzy::Partition;
using fuzzy::RuleBase;

static_assert(ControlLaw<CompensationLaw>);

RuleBase constant_model(std::size_t inputs, double value) {
  std::vector<Partition> p;
  for (std::size_t j = 0; j < inputs; ++j) p.push_back(Partition::uniform("x" + std::to_string(j), -1e7, 1e7, 2));
  RuleBase rb(std::move(p), "u");
  for (std::uint32_t cell = 0; cell < rb.cell_count(); ++cell) rb.set_rule(cell, value, 1.0F);
  return rb;
}

SensorFrame full_frame(double y, double v, double omega, double p_l) {
  SensorFrame f;
  f.y_m = y;
  f.v_m_s = v;
  f.omega_rad_s = omega;
  f.load_pressure_pa = p_l;
  f.valid = kSignalPosition | kSignalVelocity | kSignalMotorSpeed | kSignalLoadPressure;
  return f;
}

TickInput input(std::uint64_t tick, double y_ref, const SensorFrame& frame) {
  TickInput in;
  in.tick = tick;
  in.frame = frame;
  in.setpoint.y_m = y_ref;
  return in;
}

TEST(CompensationLaw, DirectCompensationRegulatesTowardsTheInverseModelsPosition) {
  CompensationConfig c;
  c.topology = Topology::kDirect;
  const CompensationLaw law(c);
  const RuleBase g = constant_model(3, 0.125);  // y*_ref = 0.125 m whatever the inputs
  const auto step = step_from_rt(law, input(0, 0.13, full_frame(0.120, 0.01, 20.0, 5.0e5)), g);
  EXPECT_DOUBLE_EQ(step.sample.y_cmd_m, 0.125);
  EXPECT_DOUBLE_EQ(step.sample.omega_comp_rad_s, 0.0);
  EXPECT_DOUBLE_EQ(step.command.omega_ref_rad_s, c.regulator.gain_rad_s_per_m * (0.125 - 0.120));
  EXPECT_EQ(step.command.mode, CommandMode::kRun);
}

TEST(CompensationLaw, IndirectCompensationAddsTheModelToTheRegulator) {
  CompensationConfig c;
  c.load_pressure_input = true;
  c.compensate_from_tick = 5;
  const CompensationLaw law(c);
  const RuleBase h = constant_model(4, 7.0);
  const SensorFrame f = full_frame(0.12, 0.01, 20.0, 5.0e5);
  EXPECT_FALSE(law.feedforward_from_rt(input(0, 0.13, f), h).defined);  // the P regulator alone before tick 5
  const auto step = step_from_rt(law, input(5, 0.13, f), h);
  EXPECT_DOUBLE_EQ(step.sample.omega_comp_rad_s, 7.0);
  EXPECT_DOUBLE_EQ(step.command.omega_ref_rad_s, step.sample.omega_p_rad_s + 7.0);
  EXPECT_DOUBLE_EQ(step.sample.omega_p_rad_s, c.regulator.gain_rad_s_per_m * (0.13 - 0.12));
  EXPECT_EQ(law.input_count(), 4U);
  EXPECT_STREQ(law.compensator_name(), "h*(y_ref, v, y, P_l)");
}

// h*(y_ref, v, y) of the speed input alone: two sets over v in [-1, 1], -10 and +10 rad/s at
// their centres, so that it infers 10 v rad/s between them.
RuleBase speed_sign_model() {
  RuleBase h({Partition::uniform("y_ref", 0.0, 0.25, 2), Partition::uniform("v", -1.0, 1.0, 2),
              Partition::uniform("y", 0.0, 0.25, 2)},
             "omega");
  for (std::uint32_t cell = 0; cell < h.cell_count(); ++cell) {
    std::array<double, 3> centre{};
    h.cell_centre(cell, centre);
    h.set_rule(cell, centre[1] > 0.0 ? 10.0 : -10.0, 1.0F);
  }
  return h;
}

// Anticipation asks h* at the reference's velocity, not the measured one: a model that
// concludes the speed input's sign (+-10 rad/s) turns with the reference at a corner while the
// piston still moves the old way; without a velocity in the setpoint it asks at 0 (v cells
// between -1 and +1: 0 infers the mean, 0 rad/s). Learning still takes the measured v.
TEST(CompensationLaw, AnticipationAsksTheModelAtTheReferencesVelocity) {
  const RuleBase h = speed_sign_model();
  CompensationConfig c;
  const CompensationLaw paper(c);
  c.anticipation = Anticipation::kReferenceVelocity;
  const CompensationLaw ahead(c);
  EXPECT_STREQ(anticipation_name(c.anticipation), "reference-velocity");
  TickInput in = input(0, 0.125, full_frame(0.125, 1.0, 20.0, 0.0));  // still rising at full speed
  in.setpoint.v_m_s = -1.0;                                           // the reference already falls
  in.setpoint.has_velocity = true;
  EXPECT_DOUBLE_EQ(paper.feedforward_from_rt(in, h).value, 10.0);
  EXPECT_DOUBLE_EQ(ahead.feedforward_from_rt(in, h).value, -10.0);
  in.setpoint.has_velocity = false;  // a jump, or a triangle's corner tick
  EXPECT_DOUBLE_EQ(ahead.feedforward_from_rt(in, h).value, 0.0);
  EXPECT_DOUBLE_EQ(paper.feedforward_from_rt(in, h).value, 10.0);
  // The sample the learner gets carries the measured speed either way, and the one h* was
  // asked at.
  EXPECT_DOUBLE_EQ(step_from_rt(ahead, in, h).sample.v_m_s, 1.0);
  EXPECT_DOUBLE_EQ(step_from_rt(ahead, in, h).sample.v_asked_m_s, 0.0);
  EXPECT_DOUBLE_EQ(step_from_rt(paper, in, h).sample.v_asked_m_s, 1.0);
  in.setpoint.has_velocity = true;
  EXPECT_DOUBLE_EQ(step_from_rt(ahead, in, h).sample.v_asked_m_s, -1.0);
}

// Feedback-error learning moves h* where the command was inferred from: with anticipation, at
// the reference's velocity (it moved the cells of the measured speed, which the command had not
// come from: a step's jump, v_ref 0 and the piston fast, taught the cells of the fast piston).
TEST(CompensationLaw, FeedbackErrorLearningMovesTheModelAtTheSpeedItWasAskedAt) {
  for (const bool ahead : {false, true}) {
    CompensationConfig c;
    c.learning_rule = LearningRule::kFeedbackError;
    c.anticipation = ahead ? Anticipation::kReferenceVelocity : Anticipation::kNone;
    const CompensationLaw law(c);
    RuleBase h({Partition::uniform("y_ref", 0.0, 0.25, 2), Partition::uniform("v", -1.0, 1.0, 2),
                Partition::uniform("y", 0.0, 0.25, 2)},
               "omega");
    for (std::uint32_t cell = 0; cell < h.cell_count(); ++cell) h.set_rule(cell, 0.0, 1.0F);
    TickInput in = input(0, 0.0, full_frame(0.0, 1.0, 20.0, 0.0));  // the piston rises at full speed
    in.setpoint.v_m_s = -1.0;                                       // the reference falls
    in.setpoint.has_velocity = true;
    in.setpoint.y_m = 0.25;  // above: omega_p > 0
    const LawStep<CompensationSample> step = step_from_rt(law, in, h);
    ASSERT_GT(step.sample.omega_p_rad_s, 0.0);
    ASSERT_TRUE(law.learn(std::span<const CompensationSample>(&step.sample, 1), h));
    // Cells (y_ref, v, y): y_ref at 0.25 (index 1), y at 0 (index 0); v -1 is index 0, +1 index 1.
    const double at_falling = h.rule(1 + 2 * 0 + 4 * 0).consequent;
    const double at_rising = h.rule(1 + 2 * 1 + 4 * 0).consequent;
    EXPECT_GT(ahead ? at_falling : at_rising, 0.0) << (ahead ? "anticipating" : "the paper's inputs");
    EXPECT_EQ(ahead ? at_rising : at_falling, 0.0) << (ahead ? "anticipating" : "the paper's inputs");
  }
}

// With a lead, h* is asked at the velocity the reference will have that long ahead,
// v_ref + lead a_ref, where the setpoint gives its acceleration (the model here: 10 v rad/s).
TEST(CompensationLaw, TheAnticipationsLeadAsksAheadByTheReferencesAcceleration) {
  const RuleBase h = speed_sign_model();
  CompensationConfig c;
  c.anticipation = Anticipation::kReferenceVelocity;
  const CompensationLaw at_v_ref(c);
  c.anticipation_lead_s = 0.1;
  const CompensationLaw ahead(c);
  TickInput in = input(0, 0.125, full_frame(0.125, 0.0, 20.0, 0.0));
  in.setpoint.v_m_s = 0.2;
  in.setpoint.has_velocity = true;
  in.setpoint.a_m_s2 = 2.0;
  in.setpoint.has_acceleration = true;
  EXPECT_NEAR(at_v_ref.feedforward_from_rt(in, h).value, 2.0, 1e-12);
  EXPECT_NEAR(ahead.feedforward_from_rt(in, h).value, 4.0, 1e-12);  // at 0.2 + 0.1 x 2 m/s
  in.setpoint.has_acceleration = false;                             // a profile's segment, a triangle
  EXPECT_NEAR(ahead.feedforward_from_rt(in, h).value, 2.0, 1e-12);
  c.anticipation_lead_s = -0.01;
  EXPECT_THROW(CompensationLaw{c}, std::invalid_argument);
}

TEST(CompensationLaw, TheCommandIsLimitedToTheMotorsRange) {
  const CompensationLaw law(CompensationConfig{});
  const RuleBase h = constant_model(3, 500.0);
  const auto up = step_from_rt(law, input(0, 0.2, full_frame(0.1, 0.0, 0.0, 0.0)), h);
  EXPECT_DOUBLE_EQ(up.command.omega_ref_rad_s, 157.08);
  const auto down = step_from_rt(law, input(0, 0.0, full_frame(0.2, 0.0, 0.0, 0.0)), constant_model(3, -500.0));
  EXPECT_DOUBLE_EQ(down.command.omega_ref_rad_s, -157.08);
}

TEST(CompensationLaw, ThePRegulatorAloneIgnoresTheModel) {
  CompensationConfig c;
  c.topology = Topology::kPOnly;
  const CompensationLaw law(c);
  const RuleBase h = constant_model(3, 50.0);
  const auto step = step_from_rt(law, input(100, 0.13, full_frame(0.12, 0.0, 0.0, 0.0)), h);
  EXPECT_DOUBLE_EQ(step.sample.omega_comp_rad_s, 0.0);
  EXPECT_NEAR(step.command.omega_ref_rad_s, 50.0, 1e-9);  // 5000 x 10 mm
  EXPECT_NO_THROW(law.check(constant_model(1, 0.0)));     // any model: it is never used
}

TEST(CompensationLaw, RefusesFramesWithoutTheSignalsItUses) {
  SensorFrame position_only;
  position_only.y_m = 0.1;
  position_only.valid = kSignalPosition;
  CompensationConfig p;
  p.topology = Topology::kPOnly;
  EXPECT_TRUE(CompensationLaw(p).frame_valid_from_rt(position_only));
  const CompensationLaw indirect{CompensationConfig{}};
  EXPECT_FALSE(indirect.frame_valid_from_rt(position_only));  // h* needs v, learning needs omega
  SensorFrame f = full_frame(0.1, 0.0, 1.0, 0.0);
  EXPECT_TRUE(indirect.frame_valid_from_rt(f));
  f.v_m_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(indirect.frame_valid_from_rt(f));  // marked valid, but not a number
  f = full_frame(0.1, 0.0, 1.0, 0.0);
  f.valid &= ~kSignalLoadPressure;
  EXPECT_TRUE(indirect.frame_valid_from_rt(f));
  CompensationConfig with_pl;
  with_pl.load_pressure_input = true;
  EXPECT_FALSE(CompensationLaw(with_pl).frame_valid_from_rt(f));
  f.y_m = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(CompensationLaw(p).frame_valid_from_rt(f));
}

TEST(CompensationLaw, RefusesBadSettings) {
  CompensationConfig c;
  c.feedback_error_rate = 0.0;
  EXPECT_THROW(CompensationLaw{c}, std::invalid_argument);
  c = CompensationConfig{};
  c.consequent_bound = -1.0;
  EXPECT_THROW(CompensationLaw{c}, std::invalid_argument);
  c = CompensationConfig{};
  c.learning.forgetting = 1.5;
  EXPECT_THROW(CompensationLaw{c}, std::invalid_argument);
}

TEST(CompensationLaw, LearnsTheMeasuredPumpSpeedAndRefusesRulesBeyondItsBound) {
  CompensationConfig c;
  c.learning.forgetting = 1.0;
  const CompensationLaw law(c);
  RuleBase h({Partition::uniform("y_ref", 0.0, 0.25, 3), Partition::uniform("v", -0.05, 0.05, 3),
              Partition::uniform("y", 0.0, 0.25, 3)},
             "omega");
  // At a cell centre, so the sample reaches one cell with full weight.
  const CompensationSample s{0.125, 0.125, 0.125, 0.0, 42.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0};
  ASSERT_TRUE(law.learn(std::span<const CompensationSample>(&s, 1), h));
  const std::array<double, 3> x{0.125, 0.0, 0.125};
  EXPECT_DOUBLE_EQ(h.infer(x).value, 42.0);
  CompensationConfig tight = c;
  tight.consequent_bound = 10.0;
  EXPECT_FALSE(CompensationLaw(tight).learn(std::span<const CompensationSample>(&s, 1), h));
}

// Zero pump speed is not a safe state for the rig's vertical load: the piston sinks through
// the pump's leakage. The law's hold stops it: the P regulator settles where its output reaches
// the pump speed that holds the load (the dead-zone band lies at positive speeds at 60 kg).
TEST(CompensationLaw, HoldKeepsALoadedPistonWhereZeroSpeedLetsItSink) {
  plant::ActuatorParams params;
  params.load_mass_kg = 60.0;
  CompensationConfig c;
  c.topology = Topology::kPOnly;
  const CompensationLaw law(c);
  const RuleBase unused = constant_model(3, 0.0);
  struct Drift {
    double after_5_s_mm;
    double after_10_s_mm;
  };
  auto drift = [&](bool hold) {
    plant::Actuator a(params);
    a.reset(0.125);
    TickInput in;
    in.setpoint.y_m = 0.125;
    Drift d{};
    for (int k = 0; k < 10000; ++k) {  // 10 s at 1 ms
      const plant::SensorSample s = a.measure();
      in.tick = static_cast<std::uint64_t>(k);
      in.frame = full_frame(s.y_m, s.v_m_s, s.omega_rad_s, s.load_pressure_pa);
      const Command cmd = hold ? law.hold_from_rt(in, unused) : Command{0.0, CommandMode::kRun};
      if (hold) {
        EXPECT_EQ(cmd.mode, CommandMode::kHold);
      }
      a.step(cmd.omega_ref_rad_s, 1e-3);
      if (k == 4999) d.after_5_s_mm = 1000.0 * (a.state()[plant::Actuator::kX] - 0.125);
    }
    d.after_10_s_mm = 1000.0 * (a.state()[plant::Actuator::kX] - 0.125);
    return d;
  };
  const Drift at_zero = drift(false);
  const Drift held = drift(true);
  std::printf(
      "  60 kg, 10 s: %.2f mm at zero pump speed (%.2f mm in the last 5 s); %.3f mm with the law's hold "
      "(%.4f mm in the last 5 s)\n",
      at_zero.after_10_s_mm, at_zero.after_10_s_mm - at_zero.after_5_s_mm, held.after_10_s_mm,
      held.after_10_s_mm - held.after_5_s_mm);
  EXPECT_LT(at_zero.after_10_s_mm, -10.0);
  EXPECT_LT(at_zero.after_10_s_mm - at_zero.after_5_s_mm, -5.0);      // still sinking
  EXPECT_LT(std::abs(held.after_10_s_mm), 2.5);                       // the P regulator's offset
  EXPECT_LT(std::abs(held.after_10_s_mm - held.after_5_s_mm), 0.05);  // and it stays there
}

TEST(RealTime, EveryPerTickMethodOfTheLawMakesNoHeapCall) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  for (const bool ahead : {false, true}) {  // anticipation: h* asked at the setpoint's velocity
    for (const Topology topology : {Topology::kDirect, Topology::kIndirect, Topology::kPOnly}) {
      CompensationConfig c;
      c.topology = topology;
      c.load_pressure_input = topology == Topology::kIndirect;
      c.anticipation = ahead ? Anticipation::kReferenceVelocity : Anticipation::kNone;
      c.anticipation_lead_s = ahead ? 0.03 : 0.0;  // and ahead by the setpoint's acceleration
      const CompensationLaw law(c);
      const RuleBase model = constant_model(law.input_count(), topology == Topology::kDirect ? 0.125 : 5.0);
      double sum = 0.0;
      test::AllocationGuard guard;
      for (std::uint64_t t = 0; t < 1000; ++t) {
        TickInput in = input(t, 0.125 + 1e-5 * static_cast<double>(t), full_frame(0.12, 0.01, 20.0, 5.0e5));
        in.setpoint.v_m_s = 0.01;
        in.setpoint.has_velocity = t % 2 == 0;
        in.setpoint.a_m_s2 = 0.02;
        in.setpoint.has_acceleration = t % 4 == 0;
        if (!law.frame_valid_from_rt(in.frame)) sum += 1e9;
        const LawStep<CompensationSample> step = step_from_rt(law, in, model);
        sum += step.command.omega_ref_rad_s;
        LawStep<CompensationSample> restamped;
        law.restamp_from_rt(in, step, restamped);
        sum += restamped.sample.y_m;
        sum += law.hold_from_rt(in, model).omega_ref_rad_s;
      }
      EXPECT_EQ(guard.calls(), 0U) << topology_name(topology);
      EXPECT_EQ(guard.lock_calls(), 0U) << topology_name(topology);
      EXPECT_TRUE(std::isfinite(sum));
      EXPECT_LT(sum, 1e9);
    }
  }
}

// Table-look-up learning takes the measured relation into the winner cell only, and the
// newest sample of a cell replaces the older one: h* (y_ref, v, y) -> omega measured.
TEST(CompensationLaw, TableLookupLearnsTheMeasuredPumpSpeedIntoTheWinnerCell) {
  CompensationConfig c;
  c.learning_rule = LearningRule::kTableLookup;
  const CompensationLaw law(c);
  // Three sets on [-1, 1] per input (centres -1, 0, 1): (0.1, -0.2, 0.8) wins cell
  // (1, 1, 2) = 1 + 3 * 1 + 9 * 2 = 22 with degree 0.9 * 0.8 * 0.8 = 0.576.
  RuleBase model({Partition::uniform("y_ref", -1.0, 1.0, 3), Partition::uniform("v", -1.0, 1.0, 3),
                  Partition::uniform("y", -1.0, 1.0, 3)},
                 "omega");
  CompensationSample a{};
  a.y_ref_m = 0.1;
  a.v_m_s = -0.2;
  a.y_m = 0.8;
  a.omega_rad_s = 12.0;
  CompensationSample b = a;
  b.omega_rad_s = 15.0;
  const std::vector<CompensationSample> batch{a, b};
  ASSERT_TRUE(law.learn(batch, model));
  EXPECT_EQ(model.null_count(), 26U);
  EXPECT_DOUBLE_EQ(model.rule(22).consequent, 15.0);
  EXPECT_FLOAT_EQ(model.rule(22).weight, 0.576F);
}

TEST(CompensationLaw, RestampKeepsTheCommandAndTakesTheTicksMeasurements) {
  const CompensationLaw law(CompensationConfig{});
  const RuleBase model = constant_model(3, 7.0);
  TickInput then{0, full_frame(0.10, 0.01, 20.0, 1e5), {0.12, 0.0, 0.0, false, false}};
  const LawStep<CompensationSample> held = step_from_rt(law, then, model);
  TickInput now{5, full_frame(0.11, 0.02, 21.0, 2e5), {0.13, 0.0, 0.0, false, false}};
  LawStep<CompensationSample> s;
  law.restamp_from_rt(now, held, s);
  EXPECT_EQ(s.command.omega_ref_rad_s, held.command.omega_ref_rad_s);
  EXPECT_EQ(s.sample.omega_p_rad_s, held.sample.omega_p_rad_s);
  EXPECT_EQ(s.sample.omega_comp_rad_s, 7.0);
  EXPECT_EQ(s.sample.y_m, 0.11);
  EXPECT_EQ(s.sample.y_ref_m, 0.13);
  EXPECT_EQ(s.sample.omega_rad_s, 21.0);
  EXPECT_EQ(s.sample.load_pressure_pa, 2e5);
}

}  // namespace
}  // namespace ehlc::control
