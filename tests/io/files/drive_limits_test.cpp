// The drive's own limits (io/files/drive_limits.h) without DDS: their defaults from the lab rig, a
// drive file's table, the braking check, and the commands' guard.
#include "ehlc/io/files/drive_limits.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/plant_config.h"

namespace ehlc::io {
namespace {

DriveLimits lab_rig_drive() { return default_drive_limits(load_plant("").params, 1e-3); }

TEST(DriveLimits, TheDefaultsLieBetweenTheControllersSoftLimitsAndTheStrokesEnds) {
  const plant::ActuatorParams p = load_plant("").params;
  const DriveLimits d = lab_rig_drive();
  const rt::SafetyConfig controller = safety_for(p);
  EXPECT_GT(d.position_min_m, 0.0);
  EXPECT_LT(d.position_min_m, controller.position_min_m);
  EXPECT_GT(d.position_max_m, controller.position_max_m);
  EXPECT_LT(d.position_max_m, p.stroke_m);
  EXPECT_GT(d.max_speed_m_s, top_piston_speed_m_s(p));  // the top speed runs; 1.5x the annulus's
  EXPECT_DOUBLE_EQ(d.max_motor_speed_rad_s, p.max_speed_rad_s);
  EXPECT_DOUBLE_EQ(d.command_range_rad_s, 2.0 * p.max_speed_rad_s);
  EXPECT_NEAR(d.reaction_s, p.holding_valve_engage_s + 2e-3, 1e-12);
  EXPECT_EQ(describe(d),
            "window 2.500-247.500 mm, speed 119.4 mm/s, braking at 1.14 m/s2 after 32.0 ms, commands to 157.08 rad/s "
            "(range 314.16), 5 bad in a row hold");
}

TEST(DriveLimits, ADriveFileSetsItsKeysOverTheDefaultsAndRefusesWhatItDoesNotKnow) {
  const DriveLimits defaults = lab_rig_drive();
  const auto read = [&](const char* text) {
    const toml::table doc = ConfigTable::parse(text, "drive.toml");
    return read_drive_limits(ConfigTable(doc, "drive.toml", ""), defaults, 0.25);
  };
  const DriveLimits d = read("[drive]\nposition_min_m = 0.01\nposition_max_m = 0.2\nbad_commands_trip = 3\n");
  EXPECT_EQ(d.position_min_m, 0.01);
  EXPECT_EQ(d.position_max_m, 0.2);
  EXPECT_EQ(d.bad_commands_trip, 3U);
  EXPECT_EQ(d.max_speed_m_s, defaults.max_speed_m_s);
  EXPECT_THROW(read("[drive]\nposition_max_m = 0.3\n"), ConfigError);  // beyond the stroke
  EXPECT_THROW(read("[drive]\nposition_min_m = 0.2\nposition_max_m = 0.1\n"), ConfigError);
  EXPECT_THROW(read("[drive]\nwindow = 1\n"), ConfigError);
  EXPECT_THROW(read("[drives]\n"), ConfigError);
  try {
    (void)read("[drive]\nposition_min_m = 0.2\nposition_max_m = 0.1\n");
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("the window is empty"), std::string::npos) << e.what();
  }
}

// The shipped drive file writes out the lab rig's derived limits at 1 kHz: it says what they are.
TEST(DriveLimits, TheShippedDriveFileIsTheLabRigsDerivedLimits) {
  const DriveLimits derived = lab_rig_drive();
  const DriveLimits file =
      load_drive_limits(std::string(EHLC_SOURCE_DIR) + "/scenarios/drive/lab-rig.toml", DriveLimits{}, 0.25);
  EXPECT_DOUBLE_EQ(file.position_min_m, derived.position_min_m);
  EXPECT_DOUBLE_EQ(file.position_max_m, derived.position_max_m);
  EXPECT_NEAR(file.max_speed_m_s, derived.max_speed_m_s, 1e-4);
  EXPECT_NEAR(file.braking_deceleration_m_s2, derived.braking_deceleration_m_s2, 5e-3);
  EXPECT_NEAR(file.reaction_s, derived.reaction_s, 1e-12);
  EXPECT_NEAR(file.max_motor_speed_rad_s, derived.max_motor_speed_rad_s, 1e-9);
  EXPECT_NEAR(file.command_range_rad_s, derived.command_range_rad_s, 1e-9);
  EXPECT_EQ(file.bad_commands_trip, derived.bad_commands_trip);
}

TEST(DriveLimits, TheBrakingCheckHoldsWhenTheStopWouldReachTheEdgeItMovesTowards) {
  const DriveLimits d = lab_rig_drive();
  const double v = 0.06;  // the top speed, extending
  const double stop = stopping_distance_m(d, v);
  EXPECT_NEAR(stop, v * d.reaction_s + v * v / (2.0 * d.braking_deceleration_m_s2), 1e-15);
  EXPECT_EQ(check_motion(d, d.position_max_m - stop - 1e-4, v), DriveTrip::kNone);
  EXPECT_EQ(check_motion(d, d.position_max_m - stop + 1e-4, v), DriveTrip::kBraking);
  EXPECT_EQ(check_motion(d, d.position_max_m - stop + 1e-4, -v), DriveTrip::kNone);  // moving away
  EXPECT_EQ(check_motion(d, d.position_min_m + stop - 1e-4, -v), DriveTrip::kBraking);
  EXPECT_EQ(check_motion(d, 0.125, 0.0), DriveTrip::kNone);
  EXPECT_EQ(check_motion(d, 0.125, d.max_speed_m_s * 1.01), DriveTrip::kOverspeed);
  // Parked on an end stop outside the window: at rest, or going back in, it may run.
  EXPECT_EQ(check_motion(d, 0.0, 0.0), DriveTrip::kNone);
  EXPECT_EQ(check_motion(d, 0.0, 0.01), DriveTrip::kNone);
  EXPECT_EQ(check_motion(d, 0.0, -0.001), DriveTrip::kWindow);
  EXPECT_EQ(check_motion(d, 0.249, 0.001), DriveTrip::kWindow);
  EXPECT_EQ(check_motion(d, std::numeric_limits<double>::quiet_NaN(), 0.0), DriveTrip::kWindow);
}

TEST(DriveLimits, ACommandNotFiniteIsNotAppliedOneOutOfRangeIsLimitedAndARunOfThemTrips) {
  const DriveLimits d = lab_rig_drive();
  CommandGuard g(d);
  CommandGuard::Taken t = g.take(200.0);  // saturating, not a fault: limited as the motor would
  EXPECT_EQ(t.fault, CommandFault::kNone);
  EXPECT_TRUE(t.apply);
  EXPECT_EQ(t.omega, d.max_motor_speed_rad_s);
  t = g.take(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(t.fault, CommandFault::kNotFinite);
  EXPECT_FALSE(t.apply);
  t = g.take(1e300);
  EXPECT_EQ(t.fault, CommandFault::kOutOfRange);
  EXPECT_TRUE(t.apply);
  EXPECT_EQ(t.omega, d.max_motor_speed_rad_s);
  t = g.take(-std::numeric_limits<double>::infinity());
  EXPECT_EQ(t.fault, CommandFault::kNotFinite);
  EXPECT_FALSE(g.tripped());
  (void)g.take(10.0);  // a good one ends the run of bad ones
  for (std::uint32_t i = 0; i + 1 < d.bad_commands_trip; ++i) (void)g.take(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(g.tripped());
  (void)g.take(std::numeric_limits<double>::infinity());
  EXPECT_TRUE(g.tripped());
  EXPECT_EQ(g.trip_fault(), CommandFault::kNotFinite);
  EXPECT_EQ(g.not_finite(), 2U + d.bad_commands_trip);
  EXPECT_EQ(g.out_of_range(), 1U);
}

}  // namespace
}  // namespace ehlc::io
