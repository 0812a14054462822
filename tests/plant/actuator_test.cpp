#include "ehlc/plant/actuator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>

#include "ehlc/control/reference.h"
#include "ehlc/plant/dead_zone.h"
#include "ehlc/training/closed_loop.h"

namespace ehlc::plant {
namespace {

using control::PRegulator;
using control::Reference;
using training::hysteresis_area;
using training::run_p_sine;
using training::TraceRow;

// The paper's P-only experiment: a 50 mm sine at 0.1 Hz about mid-stroke.
constexpr Reference kSine{Reference::Shape::kSine, 0.125, 0.05, 0.1};

std::vector<TraceRow> p_sine(const ActuatorParams& p, double duration_s, const ActuatorDrift& drift = {}) {
  Actuator plant(p, drift);
  return run_p_sine(plant, PRegulator{}, kSine, duration_s);
}

ActuatorParams with_load(double kg) {
  ActuatorParams p;
  p.load_mass_kg = kg;
  return p;
}

TEST(Actuator, StaticDeadZoneIsAsymmetricAndWiderForExtending) {
  const DeadZone dz = measure_dead_zone(ActuatorParams{});
  std::printf("  static dead-zone: +%.2f rad/s (%.0f rpm) extending, -%.2f rad/s (%.0f rpm) retracting\n",
              dz.positive_rad_s(), dz.positive_rad_s() * 30 / std::numbers::pi, dz.negative_rad_s(),
              dz.negative_rad_s() * 30 / std::numbers::pi);
  EXPECT_GT(dz.negative_rad_s(), 2.0);
  EXPECT_GT(dz.positive_rad_s(), 1.25 * dz.negative_rad_s());
}

TEST(Actuator, HysteresisOfTheCharacteristicGrowsWithLoad) {
  const double a0 = hysteresis_area(p_sine(with_load(0), 40.0), 20.0);
  const double a60 = hysteresis_area(p_sine(with_load(60), 40.0), 20.0);
  std::printf("  v x omega hysteresis area over two periods: %.4f (0 kg), %.4f (60 kg)\n", a0, a60);
  EXPECT_GT(a60, 1.2 * a0);
}

TEST(Actuator, LowerAccumulatorPressureAndHotOilShiftTheCharacteristic) {
  // Fig. 30: 60 kg; after four hours the accumulator is at 30 bar and the oil hot.
  ActuatorParams before = with_load(60);
  ActuatorParams after = before;
  after.accumulator_pa = 30e5;
  after.temperature_c = 60.0;
  const DeadZone dz_before = measure_dead_zone(before);
  const DeadZone dz_after = measure_dead_zone(after);
  const auto run_before = p_sine(before, 40.0);
  const auto run_after = p_sine(after, 40.0);
  double peak_before = 0.0;
  double peak_after = 0.0;
  for (std::size_t i = 20000; i < run_before.size(); ++i) {
    peak_before = std::max(peak_before, std::abs(run_before[i].omega_rad_s));
    peak_after = std::max(peak_after, std::abs(run_after[i].omega_rad_s));
  }
  std::printf("  60 kg, 40 bar, 25 C: dead-zone +%.2f/-%.2f rad/s, peak |omega| %.1f rad/s\n",
              dz_before.positive_rad_s(), dz_before.negative_rad_s(), peak_before);
  std::printf("  60 kg, 30 bar, 60 C: dead-zone +%.2f/-%.2f rad/s, peak |omega| %.1f rad/s\n",
              dz_after.positive_rad_s(), dz_after.negative_rad_s(), peak_after);
  // The pump needs higher speeds, and stays longer out of the dead-zone.
  EXPECT_GT(dz_after.positive_rad_s(), 1.5 * dz_before.positive_rad_s());
  EXPECT_GT(peak_after, 1.05 * peak_before);
}

TEST(Actuator, POnlySineTrackingHasImmobileIntervalsAndAnAsymmetricLag) {
  const ActuatorParams p;
  const DeadZone dz = measure_dead_zone(p);
  const auto rows = p_sine(p, 40.0);
  std::size_t still = 0;
  std::size_t still_inside = 0;
  double max_err_extending = 0.0;
  double max_err_retracting = 0.0;
  for (std::size_t i = 20000; i < rows.size(); ++i) {
    const TraceRow& r = rows[i];
    if (std::abs(r.v_m_s) < 1e-6) {
      ++still;
      if (r.omega_rad_s < 1.5 * dz.positive_rad_s() && r.omega_rad_s > -1.5 * dz.negative_rad_s()) ++still_inside;
    }
    const double err = r.y_ref_m - r.y_m;
    const bool extending = std::cos(2 * std::numbers::pi * kSine.frequency_hz * r.t_s) > 0;
    (extending ? max_err_extending : max_err_retracting) =
        std::max(extending ? max_err_extending : max_err_retracting, std::abs(err));
  }
  const double still_share = static_cast<double>(still) / static_cast<double>(rows.size() - 20000);
  std::printf(
      "  P only: immobile %.1f %% of the time, %.1f %% of that with omega inside 1.5x the static dead-zone; max error "
      "%.1f mm extending, %.1f mm retracting\n",
      100 * still_share, 100.0 * static_cast<double>(still_inside) / static_cast<double>(still),
      1000 * max_err_extending, 1000 * max_err_retracting);
  EXPECT_GT(still_share, 0.02);
  EXPECT_GT(static_cast<double>(still_inside), 0.9 * static_cast<double>(still));
  EXPECT_GT(max_err_extending, 1.1 * max_err_retracting);
}

TEST(Actuator, NoMotionWithoutFlowOrLoad) {
  Actuator plant{ActuatorParams{}};
  plant.reset(0.1);
  for (int i = 0; i < 60000; ++i) plant.step(0.0, 1e-3);
  EXPECT_NEAR(plant.state()[Actuator::kX], 0.1, 1e-9);
  EXPECT_EQ(plant.state()[Actuator::kV], 0.0);
}

class TenMinutes : public ::testing::TestWithParam<int> {};

// Ten simulated minutes of P-only sine tracking at every condition: finite, and the pressures
// stay between vapour pressure and a little above the relief setting.
TEST_P(TenMinutes, StaysFiniteAndWithinPhysicalBounds) {
  ActuatorParams p;
  ActuatorDrift drift;
  switch (GetParam()) {
    case 0: p.load_mass_kg = 0; break;
    case 1: p.load_mass_kg = 15; break;
    case 2: p.load_mass_kg = 30; break;
    case 3: p.load_mass_kg = 60; break;
    case 4:
      p.accumulator_pa = 30e5;
      p.temperature_c = 60;
      p.load_mass_kg = 60;
      break;
    default:
      drift.enabled = true;
      drift.duration_s = 600;
      p.load_mass_kg = 60;
      break;
  }
  Actuator plant(p, drift);
  const auto rows = run_p_sine(plant, PRegulator{}, kSine, 600.0, 1e-3);
  double p_min = 1e300;
  double p_max = -1e300;
  bool finite = true;
  double x_min = 1e300;
  double x_max = -1e300;
  for (const TraceRow& r : rows) {
    finite = finite && std::isfinite(r.y_m) && std::isfinite(r.v_m_s) && std::isfinite(r.omega_rad_s) &&
             std::isfinite(r.load_pressure_pa) && std::isfinite(r.p1_pa) && std::isfinite(r.p2_pa);
    p_min = std::min({p_min, r.p1_pa, r.p2_pa});
    p_max = std::max({p_max, r.p1_pa, r.p2_pa});
    x_min = std::min(x_min, r.y_m);
    x_max = std::max(x_max, r.y_m);
  }
  const Actuator::State& s = plant.state();
  finite = finite && s.allFinite();
  EXPECT_TRUE(finite);
  // The make-up valves keep both lines within 2 bar of their setting (never near vapour), the
  // relief valves cap them, and the tracked sine never reaches an end stop.
  const double makeup_end = (drift.enabled ? drift.accumulator_end_pa : p.accumulator_pa) - p.makeup_crack_pa;
  EXPECT_GE(p_min, makeup_end - 2.0e5);  // an open make-up valve needs some pressure drop
  EXPECT_LE(p_max, p.relief_pa + 5e5);
  EXPECT_GT(x_min, 0.05);
  EXPECT_LT(x_max, p.stroke_m - 0.05);
}

std::string condition_name(const ::testing::TestParamInfo<int>& param_info) {
  static const char* const kNames[] = {"Load0kg", "Load15kg", "Load30kg", "Load60kg", "Hot30bar60kg", "Drift60kg"};
  return kNames[param_info.param];
}

INSTANTIATE_TEST_SUITE_P(EveryCondition, TenMinutes, ::testing::Range(0, 6), condition_name);

TEST(Actuator, SameSeedSameTrajectoryBitForBit) {
  SensorNoise noise;
  noise.position_std_m = 1e-4;
  noise.speed_std_m_s = 1e-4;
  noise.omega_std_rad_s = 0.5;
  noise.adc_bits = 12;
  auto run = [&](std::uint64_t seed) {
    Actuator plant(ActuatorParams{}, ActuatorDrift{}, noise, seed);
    return run_p_sine(plant, PRegulator{}, kSine, 5.0);
  };
  const auto a = run(7);
  const auto b = run(7);
  const auto c = run(8);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(TraceRow)), 0);
  EXPECT_NE(std::memcmp(a.data(), c.data(), a.size() * sizeof(TraceRow)), 0);
}

TEST(Actuator, PositiveSpeedExtendsAndTheReliefValveCapsThePressure) {
  Actuator plant{ActuatorParams{}};
  plant.reset(0.05);
  for (int i = 0; i < 1000; ++i) plant.step(100.0, 1e-3);
  EXPECT_GT(plant.state()[Actuator::kV], 0.01);
  // Driven into the end stop, the pump's pressure rises to the relief setting, no further.
  for (int i = 0; i < 10000; ++i) plant.step(100.0, 1e-3);
  EXPECT_EQ(plant.state()[Actuator::kX], ActuatorParams{}.stroke_m);
  EXPECT_GT(plant.state()[Actuator::kP1], ActuatorParams{}.relief_pa - 5e5);
  EXPECT_LT(plant.state()[Actuator::kP1], ActuatorParams{}.relief_pa + 5e5);
  for (int i = 0; i < 3000; ++i) plant.step(-100.0, 1e-3);
  EXPECT_LT(plant.state()[Actuator::kV], -0.01);
}

TEST(Actuator, DriftMovesTheConditionsLinearlyAndResetRestartsIt) {
  ActuatorDrift drift;
  drift.enabled = true;
  drift.duration_s = 10.0;
  Actuator plant(ActuatorParams{}, drift);
  plant.reset(0.125);
  for (int i = 0; i < 5000; ++i) plant.step(0.0, 1e-3);
  EXPECT_NEAR(plant.accumulator_pa(), 35e5, 1e3);
  EXPECT_NEAR(plant.temperature_c(), 42.5, 0.01);
  plant.reset(0.125);
  EXPECT_EQ(plant.accumulator_pa(), 40e5);
  EXPECT_EQ(plant.time_s(), 0.0);
}

TEST(Actuator, ItsClockCountsWholeNanosecondsAndDoesNotDriftOverMillionsOfSubSteps) {
  // 500 s of 1 ms steps, ten 0.1 ms sub-steps each: summed in floating point, 5 million
  // additions would leave the clock off by up to about 0.1 us; counted in nanoseconds it is exact.
  Actuator plant(ActuatorParams{});
  plant.reset(0.125);
  for (int i = 0; i < 500000; ++i) plant.step(0.0, 1e-3);
  EXPECT_EQ(plant.time_ns(), std::int64_t{500} * 1000 * 1000 * 1000);
  EXPECT_EQ(plant.time_s(), 500.0);
  plant.step(0.0, 2.5e-4);  // a step of another length, to the nanosecond
  EXPECT_EQ(plant.time_ns(), std::int64_t{500} * 1000 * 1000 * 1000 + 250000);
  plant.reset(0.125);
  EXPECT_EQ(plant.time_ns(), 0);
}

TEST(Actuator, StaysStableWithThickColdOilAndALightPiston) {
  ActuatorParams p;
  p.temperature_c = -20.0;
  p.viscosity_per_k = 0.1;  // viscous friction 90x the 25 C value
  p.moving_mass_kg = 10.0;
  Actuator plant(p);
  plant.reset(0.125);
  for (int i = 0; i < 3000; ++i) plant.step(150.0, 1e-3);
  EXPECT_TRUE(plant.state().allFinite());
  EXPECT_LT(std::abs(plant.state()[Actuator::kV]), 0.1);
  ActuatorParams light;
  light.moving_mass_kg = 0.2;
  light.substep_s = 1e-3;
  try {
    Actuator too_coarse(light);
    FAIL() << "accepted a sub-step too long for the resonance";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("substep_s is too long"), std::string::npos);
  }
}

// A load put on later (the service's part loaded while the axis stands) leaves the state and
// the clock as they are, and is from then on the load as if it had been there from the start
// (after a reset the same trajectory, bit for bit); a load that is negative, not a number, or
// so light that the sub-step no longer fits the resonance is refused, naming load_mass_kg.
TEST(Actuator, ALoadPutOnLaterActsAsTheLoadFromTheStart) {
  {
    Actuator moving(ActuatorParams{});
    Actuator same(ActuatorParams{});
    for (int i = 0; i < 500; ++i) moving.step(40.0, 1e-3), same.step(40.0, 1e-3);
    const Actuator::State before = moving.state();
    const std::int64_t clock = moving.time_ns();
    moving.set_load_mass_kg(240.0);
    EXPECT_TRUE(moving.state() == before);
    EXPECT_EQ(moving.time_ns(), clock);
    for (int i = 0; i < 500; ++i) moving.step(40.0, 1e-3), same.step(40.0, 1e-3);
    EXPECT_FALSE(moving.state() == same.state());  // the load moves otherwise from then on
  }
  ActuatorParams heavy;
  heavy.load_mass_kg = 240.0;
  Actuator from_start(heavy);
  Actuator later(ActuatorParams{});
  later.set_load_mass_kg(240.0);
  EXPECT_EQ(later.params().load_mass_kg, 240.0);
  const auto a = run_p_sine(from_start, PRegulator{}, kSine, 3.0);
  const auto b = run_p_sine(later, PRegulator{}, kSine, 3.0);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(TraceRow)), 0);
  const auto c = run_p_sine(later, PRegulator{}, kSine, 3.0);  // and it changes the motion
  Actuator none(ActuatorParams{});
  const auto d = run_p_sine(none, PRegulator{}, kSine, 3.0);
  EXPECT_NE(std::memcmp(c.data(), d.data(), c.size() * sizeof(TraceRow)), 0);
  for (const double bad : {-1.0, std::nan("")}) {
    try {
      later.set_load_mass_kg(bad);
      ADD_FAILURE() << "accepted a load of " << bad << " kg";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("load_mass_kg"), std::string::npos) << e.what();
    }
  }
  ActuatorParams coarse;
  coarse.moving_mass_kg = 0.2;
  coarse.load_mass_kg = 100.0;
  coarse.substep_s = 6e-4;  // fits 100 kg, not the bare 0.2 kg piston
  Actuator loaded(coarse);
  try {
    loaded.set_load_mass_kg(0.0);
    ADD_FAILURE() << "accepted a load too light for the sub-step";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("load_mass_kg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("substep_s is too long"), std::string::npos) << e.what();
  }
  EXPECT_EQ(loaded.params().load_mass_kg, 100.0);  // refused, left as it was
}

TEST(Actuator, RefusesUnphysicalParameters) {
  ActuatorParams p;
  p.rod_m = 0.05;
  try {
    Actuator a(p);
    FAIL() << "accepted a rod wider than the bore";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rod_m"), std::string::npos);
  }
  p = ActuatorParams{};
  p.internal_leakage_m3_s_pa = -1;
  EXPECT_THROW(Actuator{p}, std::invalid_argument);
  p = ActuatorParams{};
  p.holding_valve_engage_s = -0.01;
  try {
    Actuator a(p);
    FAIL() << "accepted a negative engage time";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("holding_valve_engage_s"), std::string::npos);
  }
  p = ActuatorParams{};
  p.holding_valve_leakage_m3_s_pa = std::nan("");
  EXPECT_THROW(Actuator{p}, std::invalid_argument);
  p = ActuatorParams{};
  p.holding_valve_engage_s = 0.0;  // immediate
  p.holding_valve_release_s = 0.0;
  p.holding_valve_leakage_m3_s_pa = 0.0;
  EXPECT_NO_THROW(Actuator{p});
}

// ---------------------------------------------------------------- the load-holding valve

// Mid-stroke with the pump at rest for 2 s: the reset's transient has gone, and a load the
// charge force does not carry sinks through the pump's leakage at a steady speed.
Actuator settled(const ActuatorParams& p) {
  Actuator plant(p);
  plant.reset(0.125);
  for (int i = 0; i < 2000; ++i) plant.step(0.0, 1e-3);
  return plant;
}

double x_of(const Actuator& plant) { return plant.state()[Actuator::kX]; }

// How far the load sinks (down positive).
struct Hold {
  double sink_speed_m_s;  // before the valve closes, over 1 s (it sinks in stick-slip)
  double engaging_m;      // from the close command until the poppets seated
  double after_10s_m;     // in the 10 s and 30 s after they seated
  double after_30s_m;
};

// The pump at zero throughout: close the valve, wait until it has seated, then 30 s.
Hold hold(const ActuatorParams& p) {
  Actuator plant = settled(p);
  Hold h{};
  const double x_settled = x_of(plant);
  for (int i = 0; i < 1000; ++i) plant.step(0.0, 1e-3);
  const double x_command = x_of(plant);
  h.sink_speed_m_s = x_settled - x_command;
  plant.command_holding_valve(true);
  for (int i = 0; i < 1000 && !plant.holding_valve_closed(); ++i) plant.step(0.0, 1e-3);
  EXPECT_TRUE(plant.holding_valve_closed());
  const double x_seated = x_of(plant);
  h.engaging_m = x_command - x_seated;
  for (int i = 0; i < 10000; ++i) plant.step(0.0, 1e-3);
  h.after_10s_m = x_seated - x_of(plant);
  for (int i = 0; i < 20000; ++i) plant.step(0.0, 1e-3);
  h.after_30s_m = x_seated - x_of(plant);
  return h;
}

class HoldingValveLoads : public ::testing::TestWithParam<int> {};

TEST_P(HoldingValveLoads, HoldsTheLoadWithThePumpAtRest) {
  ActuatorParams p;
  switch (GetParam()) {
    case 0: p.load_mass_kg = 60; break;
    case 1: p.load_mass_kg = 15; break;
    default:
      p.load_mass_kg = 60;
      p.accumulator_pa = 32e5;
      break;
  }
  const Hold h = hold(p);
  std::printf(
      "  +%.0f kg, %.0f bar: open, sinking at %.2f mm/s; sinks %.3f mm while the valve seats, then %.4f mm in 10 s "
      "and %.4f mm in 30 s\n",
      p.load_mass_kg, p.accumulator_pa / 1e5, 1000 * h.sink_speed_m_s, 1000 * h.engaging_m, 1000 * h.after_10s_m,
      1000 * h.after_30s_m);
  EXPECT_LT(std::abs(h.after_10s_m), 1e-3);
  EXPECT_LT(std::abs(h.after_30s_m), 1e-3);
}

std::string hold_name(const ::testing::TestParamInfo<int>& param_info) {
  static const char* const kNames[] = {"Load60kg", "Load15kg", "Load60kgAt32bar"};
  return kNames[param_info.param];
}

INSTANTIATE_TEST_SUITE_P(Loads, HoldingValveLoads, ::testing::Range(0, 3), hold_name);

// Stiction holds the piston once the valve has stopped it, whatever the seat leaks; without
// friction the seat leakage lets it creep, less than the cap side's leakage alone would
// (C_v p1 t / A1: the rod side leaks too), and not at all with a tight seat.
TEST(HoldingValve, ItsSeatLeakageLetsAFrictionlessPistonCreep) {
  auto creep = [](double leakage, double& bound_m) {
    ActuatorParams p = with_load(60);
    p.stiction_n = 0.0;
    p.coulomb_n = 0.0;
    p.holding_valve_leakage_m3_s_pa = leakage;
    Actuator plant = settled(p);
    plant.command_holding_valve(true);
    for (int i = 0; i < 10000; ++i) plant.step(0.0, 1e-3);  // seated, the oil-spring ringing gone
    const double x0 = x_of(plant);
    bound_m = leakage * plant.state()[Actuator::kP1] * 20.0 / (std::numbers::pi * p.bore_m * p.bore_m / 4.0);
    for (int i = 0; i < 20000; ++i) plant.step(0.0, 1e-3);
    return x0 - x_of(plant);
  };
  double bound = 0.0;
  const double tight = creep(0.0, bound);
  const double leaking = creep(ActuatorParams{}.holding_valve_leakage_m3_s_pa, bound);
  std::printf("  +60 kg, no friction, from 10 s to 30 s after closing: %.4f um sunk (cap-side bound %.4f um)\n",
              1e6 * leaking, 1e6 * bound);
  EXPECT_LT(std::abs(tight), 1e-9);
  EXPECT_GT(leaking, 0.1e-6);
  EXPECT_LT(leaking, bound);
}

TEST(HoldingValve, WithoutItTheLoadSinks) {
  Actuator plant = settled(with_load(60));
  const double x0 = x_of(plant);
  for (int i = 0; i < 10000; ++i) plant.step(0.0, 1e-3);
  std::printf("  +60 kg, valve open, pump at rest: %.1f mm in 10 s\n", 1000 * (x0 - x_of(plant)));
  EXPECT_FALSE(plant.holding_valve_closed());
  EXPECT_GT(x0 - x_of(plant), 10e-3);
}

TEST(HoldingValve, SeatsAfterTheEngageTimeAndTheLoadSinksUntilThen) {
  const ActuatorParams p = with_load(60);
  Actuator plant = settled(p);
  Actuator open = settled(p);  // its twin, never commanded
  ASSERT_EQ(p.holding_valve_engage_s, 0.03);
  const double x0 = x_of(plant);
  // Commanded every millisecond, as the plant boundary does: the delay is not restarted.
  for (int i = 0; i < 29; ++i) {
    plant.command_holding_valve(true);
    plant.step(0.0, 1e-3);
    open.step(0.0, 1e-3);
    ASSERT_FALSE(plant.holding_valve_closed()) << "after " << i + 1 << " ms";
  }
  // Until the poppets seat, the load sinks (stick-slip, 3 mm/s on average) as if uncommanded.
  EXPECT_LT(x_of(plant), x0 - 50e-6);
  EXPECT_EQ(plant.state(), open.state());
  plant.command_holding_valve(true);
  plant.step(0.0, 1e-3);
  EXPECT_TRUE(plant.holding_valve_closed());
  const double x_seated = x_of(plant);
  // The oil springs stop the piston within tens of micrometres (open: 0.3 mm in 100 ms).
  for (int i = 0; i < 100; ++i) plant.step(0.0, 1e-3);
  EXPECT_LT(std::abs(x_of(plant) - x_seated), 50e-6);
}

TEST(HoldingValve, BeforeItSeatsThePumpStillMovesThePistonAfterwardsNot) {
  Actuator plant = settled(with_load(60));
  for (int i = 0; i < 1000; ++i) plant.step(60.0, 1e-3);  // lifting at about 10 mm/s
  const double x0 = x_of(plant);
  plant.command_holding_valve(true);
  for (int i = 0; i < 29; ++i) plant.step(60.0, 1e-3);
  EXPECT_FALSE(plant.holding_valve_closed());
  EXPECT_GT(x_of(plant), x0 + 0.2e-3);
  plant.step(60.0, 1e-3);
  ASSERT_TRUE(plant.holding_valve_closed());
  // The pump spins on against the closed valve; the piston stops within its oil spring.
  for (int i = 0; i < 100; ++i) plant.step(60.0, 1e-3);
  const double x_stopped = x_of(plant);
  for (int i = 0; i < 2000; ++i) plant.step(60.0, 1e-3);
  EXPECT_NEAR(plant.state()[Actuator::kOmega], 60.0, 1e-6);
  EXPECT_LT(std::abs(x_of(plant) - x_stopped), 1e-6);
}

TEST(HoldingValve, OpensAfterTheReleaseTimeAndTheLoadSinksAgain) {
  Actuator plant = settled(with_load(60));
  plant.command_holding_valve(true);
  for (int i = 0; i < 1000; ++i) plant.step(0.0, 1e-3);
  ASSERT_TRUE(plant.holding_valve_closed());
  const double x0 = x_of(plant);
  for (int i = 0; i < 29; ++i) {
    plant.command_holding_valve(false);
    plant.step(0.0, 1e-3);
    ASSERT_TRUE(plant.holding_valve_closed()) << "after " << i + 1 << " ms";
  }
  EXPECT_LT(std::abs(x_of(plant) - x0), 1e-6);
  plant.step(0.0, 1e-3);
  EXPECT_FALSE(plant.holding_valve_closed());
  for (int i = 0; i < 1000; ++i) plant.step(0.0, 1e-3);
  EXPECT_LT(x_of(plant), x0 - 1e-3);
}

TEST(HoldingValve, AnOpenCommandBeforeItSeatsCancelsTheClosing) {
  Actuator plant = settled(with_load(60));
  plant.command_holding_valve(true);
  for (int i = 0; i < 20; ++i) plant.step(0.0, 1e-3);
  plant.command_holding_valve(false);
  for (int i = 0; i < 100; ++i) {
    plant.step(0.0, 1e-3);
    ASSERT_FALSE(plant.holding_valve_closed()) << "after " << i + 21 << " ms";
  }
  // A new close command starts the whole delay again.
  plant.command_holding_valve(true);
  for (int i = 0; i < 29; ++i) plant.step(0.0, 1e-3);
  EXPECT_FALSE(plant.holding_valve_closed());
  plant.step(0.0, 1e-3);
  EXPECT_TRUE(plant.holding_valve_closed());
  // And the same the other way: a close command before it has opened keeps it closed.
  plant.command_holding_valve(false);
  for (int i = 0; i < 20; ++i) plant.step(0.0, 1e-3);
  plant.command_holding_valve(true);
  for (int i = 0; i < 100; ++i) plant.step(0.0, 1e-3);
  EXPECT_TRUE(plant.holding_valve_closed());
}

TEST(HoldingValve, ZeroDelaysSwitchAtTheCommandAndResetOpensIt) {
  ActuatorParams p = with_load(60);
  p.holding_valve_engage_s = 0.0;
  p.holding_valve_release_s = 0.0;
  Actuator plant = settled(p);
  plant.command_holding_valve(true);
  EXPECT_TRUE(plant.holding_valve_closed());
  plant.command_holding_valve(false);
  EXPECT_FALSE(plant.holding_valve_closed());
  plant.command_holding_valve(true);
  plant.reset(0.125);
  EXPECT_FALSE(plant.holding_valve_closed());
  const double x0 = x_of(plant);
  for (int i = 0; i < 3000; ++i) plant.step(0.0, 1e-3);
  EXPECT_LT(x_of(plant), x0 - 1e-3);  // reset left no close command behind
}

}  // namespace
}  // namespace ehlc::plant
