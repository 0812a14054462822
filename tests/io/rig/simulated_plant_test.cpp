// The simulated actuator behind the plant boundary (io/rig/simulated_plant.h): its drive's brake is
// the load-holding valve, closed by kBrake commands and opened by kRun and kHold.
#include "ehlc/io/rig/simulated_plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>

namespace ehlc::io {
namespace {

using control::Command;
using control::CommandMode;

// One tick through the boundary, as the fast thread does it: read, then write.
struct Axis {
  plant::Actuator actuator;
  SimulatedPlant sim;
  std::uint64_t tick = 0;

  explicit Axis(const plant::ActuatorParams& p) : actuator(p), sim(actuator, 1e-3) { actuator.reset(0.125); }
  Axis(const Axis&) = delete;  // sim refers to actuator
  Axis& operator=(const Axis&) = delete;

  double run(CommandMode mode, double omega_ref_rad_s, int ticks) {
    control::SensorFrame frame;
    for (int i = 0; i < ticks; ++i, ++tick) {
      (void)sim.read_from_rt(tick, frame);
      sim.write_from_rt(tick, Command{omega_ref_rad_s, mode});
    }
    return x();
  }
  [[nodiscard]] double x() const { return sim.actuator().state()[plant::Actuator::kX]; }
};

plant::ActuatorParams loaded(double kg) {
  plant::ActuatorParams p;
  p.load_mass_kg = kg;
  return p;
}

TEST(SimulatedPlant, BrakeCommandsHoldTheLoadAndRunCommandsMoveItAgain) {
  Axis axis(loaded(60));
  const double x_settled = axis.run(CommandMode::kRun, 0.0, 2000);  // sinking through the leakage
  ASSERT_FALSE(axis.sim.actuator().holding_valve_closed());
  // 10 s of kBrake at zero speed: the valve seats after its engage time and holds the load.
  const double x_brake = axis.x();
  axis.run(CommandMode::kBrake, 0.0, 29);
  EXPECT_FALSE(axis.sim.actuator().holding_valve_closed());
  axis.run(CommandMode::kBrake, 0.0, 1);
  EXPECT_TRUE(axis.sim.actuator().holding_valve_closed());
  const double x_held = axis.run(CommandMode::kBrake, 0.0, 9970);
  std::printf(
      "  +60 kg through the plant boundary: sinks %.3f mm in 2 s of kRun at 0 rad/s, %.3f mm in 10 s of kBrake\n",
      1000 * (0.125 - x_settled), 1000 * (x_brake - x_held));
  EXPECT_LT(x_settled, 0.125 - 5e-3);
  EXPECT_LT(std::abs(x_held - x_brake), 1e-3);
  // kRun lifting: nothing moves until the valve has lifted, then the piston rises.
  axis.run(CommandMode::kRun, 40.0, 29);
  EXPECT_TRUE(axis.sim.actuator().holding_valve_closed());
  EXPECT_LT(std::abs(axis.x() - x_held), 1e-6);
  axis.run(CommandMode::kRun, 40.0, 1);
  EXPECT_FALSE(axis.sim.actuator().holding_valve_closed());
  EXPECT_GT(axis.run(CommandMode::kRun, 40.0, 1000), x_held + 5e-3);
}

TEST(SimulatedPlant, HoldCommandsOpenTheValveAndTheMotorFollowsEveryMode) {
  Axis axis(loaded(60));
  const double omega_hold = 10.0;                  // inside the +60 kg dead-zone: holds the piston, valve open
  axis.run(CommandMode::kBrake, omega_hold, 500);  // the hold speed while the valve closes
  EXPECT_TRUE(axis.sim.actuator().holding_valve_closed());
  EXPECT_NEAR(axis.sim.actuator().state()[plant::Actuator::kOmega], omega_hold, 1e-6);
  axis.run(CommandMode::kBrake, 0.0, 500);  // then 0
  EXPECT_TRUE(axis.sim.actuator().holding_valve_closed());
  EXPECT_NEAR(axis.sim.actuator().state()[plant::Actuator::kOmega], 0.0, 1e-6);
  axis.run(CommandMode::kHold, omega_hold, 29);
  EXPECT_TRUE(axis.sim.actuator().holding_valve_closed());
  axis.run(CommandMode::kHold, omega_hold, 1);
  EXPECT_FALSE(axis.sim.actuator().holding_valve_closed());
  axis.run(CommandMode::kHold, omega_hold, 500);
  EXPECT_FALSE(axis.sim.actuator().holding_valve_closed());
  EXPECT_NEAR(axis.sim.actuator().state()[plant::Actuator::kOmega], omega_hold, 1e-6);
}

}  // namespace
}  // namespace ehlc::io
