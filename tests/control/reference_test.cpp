#include "ehlc/control/reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace ehlc::control {
namespace {

TEST(Reference, TheTriangleRampsBetweenItsPeaks) {
  const Reference tri{Reference::Shape::kTriangle, 0.1, 0.05, 0.25};  // period 4 s
  EXPECT_NEAR(tri.at(0.0), 0.1, 1e-15);
  EXPECT_NEAR(tri.at(0.5), 0.125, 1e-15);  // rising at 0.1 m/s
  EXPECT_NEAR(tri.at(1.0), 0.15, 1e-15);   // the peak at a quarter period
  EXPECT_NEAR(tri.at(2.0), 0.1, 1e-15);
  EXPECT_NEAR(tri.at(3.0), 0.05, 1e-15);   // the trough
  EXPECT_NEAR(tri.at(4.5), 0.125, 1e-12);  // periodic
  const Reference sine{Reference::Shape::kSine, 0.1, 0.05, 0.25};
  EXPECT_NEAR(sine.at(1.0), 0.15, 1e-15);
  EXPECT_DOUBLE_EQ(sine.period_s(), 4.0);
}

TEST(Reference, SetpointsCarryTheReferencesVelocityAndAcceleration) {
  const Reference sine{Reference::Shape::kSine, 0.1, 0.05, 0.25};
  const double w = 2.0 * std::numbers::pi * 0.25;
  for (const double t : {0.0, 0.3, 1.0, 2.7}) {
    const Setpoint s = sine.setpoint(t);
    EXPECT_EQ(s.y_m, sine.at(t));  // the same bits as the position alone
    EXPECT_TRUE(s.has_velocity && s.has_acceleration);
    EXPECT_NEAR(s.v_m_s, 0.05 * w * std::cos(w * t), 1e-15);
    EXPECT_NEAR(s.a_m_s2, -0.05 * w * w * std::sin(w * t), 1e-15);
    // The velocity is the position's derivative, the acceleration the velocity's.
    const double h = 1e-6;
    EXPECT_NEAR(s.v_m_s, (sine.at(t + h) - sine.at(t - h)) / (2 * h), 1e-8);
    EXPECT_NEAR(s.a_m_s2, (sine.setpoint(t + h).v_m_s - sine.setpoint(t - h).v_m_s) / (2 * h), 1e-7);
  }
  const Reference tri{Reference::Shape::kTriangle, 0.1, 0.05, 0.25};  // 0.05 m/s ramps
  EXPECT_DOUBLE_EQ(tri.setpoint(0.5).v_m_s, 0.05);
  EXPECT_DOUBLE_EQ(tri.setpoint(2.0).v_m_s, -0.05);
  EXPECT_DOUBLE_EQ(tri.setpoint(3.5).v_m_s, 0.05);
  EXPECT_TRUE(tri.setpoint(1.7).has_velocity);
  EXPECT_FALSE(tri.setpoint(1.7).has_acceleration);  // impulsive at the corners
}

}  // namespace
}  // namespace ehlc::control
