// The references users send (reference.h, move_profile.h): each move's limits, continuity and
// end, the S-curve's jerk bound, the chirp's instantaneous frequency, the multi-sine's sum, and
// that none of them allocates on the fast path.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "../support/alloc_guard.h"
#include "ehlc/control/move_profile.h"
#include "ehlc/control/profile_table.h"
#include "ehlc/control/reference.h"

namespace ehlc::control {
namespace {

Reference move(Reference::Shape shape, double from, double to, MoveLimits limits, double frequency_hz = 0.1) {
  Reference r;
  r.shape = shape;
  r.centre_m = from;
  r.target_m = to;
  r.limits = limits;
  r.frequency_hz = frequency_hz;
  return r;
}

// A profile reference on `table`, which gets the points (t_s, y_m).
template <std::size_t N>
Reference profile_on(ProfileTable& table, const std::array<double, N>& t_s, const std::array<double, N>& y_m) {
  table.points = N;
  for (std::size_t i = 0; i < N; ++i) {
    table.t_s[i] = t_s[i];
    table.y_m[i] = y_m[i];
  }
  Reference r;
  r.shape = Reference::Shape::kProfile;
  r.profile = &table;
  return r;
}

// Walks one cycle of `r` in steps of dt and checks the setpoints against the limits: the
// position moves at most |v| dt between samples, the velocity at most |a| dt, and the
// acceleration at most jerk dt (where a jerk limit is given).
void expect_within_limits(const Reference& r, const MoveLimits& l, double dt) {
  const double slack = 1e-9;
  Setpoint last = r.setpoint(0.0);
  for (double t = dt; t < r.period_s(); t += dt) {
    const Setpoint s = r.setpoint(t);
    ASSERT_LE(std::fabs(s.v_m_s), l.velocity_m_s + slack) << "t = " << t;
    ASSERT_LE(std::fabs(s.a_m_s2), l.acceleration_m_s2 + slack) << "t = " << t;
    ASSERT_LE(std::fabs(s.y_m - last.y_m), l.velocity_m_s * dt + slack) << "position jumps at t = " << t;
    ASSERT_LE(std::fabs(s.v_m_s - last.v_m_s), l.acceleration_m_s2 * dt + slack) << "velocity jumps at t = " << t;
    if (l.jerk_m_s3 > 0.0) {
      ASSERT_LE(std::fabs(s.a_m_s2 - last.a_m_s2), l.jerk_m_s3 * dt + slack) << "jerk beyond J at t = " << t;
    }
    ASSERT_GE(s.y_m, r.lowest_m() - slack);
    ASSERT_LE(s.y_m, r.highest_m() + slack);
    last = s;
  }
}

// The velocity is the position's derivative and the acceleration the velocity's, away from
// the corners of a trapezoid's acceleration.
void expect_derivatives(const Reference& r, double t, double tolerance) {
  const double h = 1e-6;
  const Setpoint s = r.setpoint(t);
  EXPECT_NEAR(s.v_m_s, (r.at(t + h) - r.at(t - h)) / (2 * h), tolerance) << "t = " << t;
  EXPECT_NEAR(s.a_m_s2, (r.setpoint(t + h).v_m_s - r.setpoint(t - h).v_m_s) / (2 * h), tolerance * 10) << "t = " << t;
}

TEST(MoveProfile, ATrapezoidReachesItsLimitsAndStopsAtTheTarget) {
  const MovePlan p = plan_move(0.1, {0.05, 0.1, 0.0});  // 0.5 s to 0.05 m/s, 1.5 s cruising
  EXPECT_DOUBLE_EQ(p.peak_velocity_m_s, 0.05);
  EXPECT_DOUBLE_EQ(p.peak_acceleration_m_s2, 0.1);
  EXPECT_NEAR(p.cruise_s, 1.5, 1e-12);
  EXPECT_NEAR(p.duration_s(), 2.5, 1e-12);
  EXPECT_EQ(p.at(p.duration_s()).y_m, 0.1);
  EXPECT_EQ(p.at(p.duration_s()).v_m_s, 0.0);
  EXPECT_NEAR(p.at(p.duration_s() - 1e-9).y_m, 0.1, 1e-12);
  EXPECT_NEAR(p.at(0.25).y_m, 0.5 * 0.1 * 0.25 * 0.25, 1e-15);
  EXPECT_NEAR(p.at(1.25).v_m_s, 0.05, 1e-15);
  EXPECT_NEAR(p.at(1.25).y_m, 0.05, 1e-12);  // the middle
}

TEST(MoveProfile, AShortTrapezoidIsATriangleOfVelocity) {
  const MovePlan p = plan_move(0.01, {0.05, 0.1, 0.0});  // v_p = sqrt(d A) = 0.0316 m/s < V
  EXPECT_NEAR(p.peak_velocity_m_s, std::sqrt(0.01 * 0.1), 1e-15);
  EXPECT_EQ(p.cruise_s, 0.0);
  EXPECT_NEAR(p.at(p.duration_s() / 2).y_m, 0.005, 1e-12);
  EXPECT_EQ(p.at(p.duration_s()).y_m, 0.01);
}

TEST(MoveProfile, TheSCurveCoversEachCaseOfItsSevenSegments) {
  struct Case {
    double d, v, a, j;
    bool reaches_a, cruises;
  };
  for (const Case c : {Case{0.2, 0.05, 0.2, 2.0, true, true}, Case{0.2, 0.05, 0.2, 0.5, false, true},
                       Case{0.01, 0.05, 0.2, 20.0, true, false}, Case{0.002, 0.05, 0.2, 2.0, false, false}}) {
    const MovePlan p = plan_move(c.d, {c.v, c.a, c.j});
    EXPECT_EQ(p.constant_acceleration_s > 0.0, c.reaches_a) << c.d << " " << c.j;
    EXPECT_EQ(p.cruise_s > 0.0, c.cruises) << c.d << " " << c.j;
    EXPECT_LE(p.peak_velocity_m_s, c.v * (1 + 1e-12));
    EXPECT_LE(p.peak_acceleration_m_s2, c.a * (1 + 1e-12));
    // The accelerating half covers half the distance less the cruise's part.
    EXPECT_NEAR(2.0 * p.at(p.accelerating_s()).y_m + p.peak_velocity_m_s * p.cruise_s, c.d, 1e-12);
    EXPECT_EQ(p.at(p.duration_s()).y_m, c.d);
    EXPECT_NEAR(p.at(p.duration_s() - 1e-7).y_m, c.d, 1e-12);
    EXPECT_NEAR(p.at(p.duration_s() - 1e-7).v_m_s, 0.0, 1e-9);
    // Sampled: the jerk within J, the acceleration and velocity continuous, within their peaks.
    const double dt = 1e-5;
    MoveState last = p.at(0.0);
    for (double tau = dt; tau <= p.duration_s() + dt; tau += dt) {
      const MoveState m = p.at(tau);
      ASSERT_LE(std::fabs(m.a_m_s2 - last.a_m_s2), c.j * dt * (1 + 1e-6) + 1e-12) << c.d << " " << c.j << " " << tau;
      ASSERT_LE(std::fabs(m.v_m_s - last.v_m_s), p.peak_acceleration_m_s2 * dt * (1 + 1e-6) + 1e-12) << tau;
      ASSERT_LE(std::fabs(m.y_m - last.y_m), p.peak_velocity_m_s * dt * (1 + 1e-6) + 1e-12) << tau;
      ASSERT_GE(m.v_m_s, -1e-12) << tau;  // never backwards
      last = m;
    }
  }
}

TEST(ReferenceKinds, ATrapezoidMovesOutAndBackWithinItsLimits) {
  const MoveLimits l{0.04, 0.1, 0.0};
  const Reference r = move(Reference::Shape::kTrapezoid, 0.1, 0.18, l, 0.1);
  EXPECT_EQ(r.at(0.0), 0.1);
  EXPECT_NEAR(r.at(4.99), 0.18, 1e-15);  // there by the half period, at rest
  EXPECT_EQ(r.setpoint(4.99).v_m_s, 0.0);
  EXPECT_NEAR(r.at(9.99), 0.1, 1e-15);               // and back
  EXPECT_NEAR(r.setpoint(5.5).v_m_s, -0.04, 1e-12);  // returning at the velocity limit
  EXPECT_TRUE(r.setpoint(1.0).has_velocity && r.setpoint(1.0).has_acceleration);
  expect_within_limits(r, l, 1e-4);
  for (const double t : {0.2, 1.0, 2.7, 5.3, 6.1}) expect_derivatives(r, t, 1e-7);
  EXPECT_DOUBLE_EQ(r.scale_m(), 0.08);
  EXPECT_NEAR(r.peak_speed_m_s(), 0.04, 1e-15);
}

TEST(ReferenceKinds, AnSCurveMoveKeepsItsJerkBoundAndEndsAtTheTarget) {
  const MoveLimits l{0.05, 0.2, 1.0};
  const Reference r = move(Reference::Shape::kSCurve, 0.2, 0.1, l, 0.2);  // downwards, 2.5 s each way
  EXPECT_LT(r.move_plan().duration_s(), 2.5);
  EXPECT_NEAR(r.at(2.49), 0.1, 1e-15);
  EXPECT_NEAR(r.at(4.99), 0.2, 1e-15);
  expect_within_limits(r, l, 1e-4);
  // The acceleration is continuous too: no sample jumps by more than J dt (checked above), and
  // it is the velocity's derivative everywhere.
  for (const double t : {0.05, 0.3, 0.6, 1.2, 2.0, 2.6, 3.3}) expect_derivatives(r, t, 1e-7);
  EXPECT_DOUBLE_EQ(r.lowest_m(), 0.1);
  EXPECT_DOUBLE_EQ(r.highest_m(), 0.2);
}

TEST(ReferenceKinds, AStepJumpsOrRampsAtItsRateLimit) {
  const Reference jump = move(Reference::Shape::kStep, 0.1, 0.12, {}, 0.1);
  EXPECT_EQ(jump.at(0.0), 0.1);  // at the start until the first instant after it
  EXPECT_EQ(jump.at(0.001), 0.12);
  EXPECT_EQ(jump.at(5.001), 0.1);
  EXPECT_FALSE(jump.setpoint(1.0).has_velocity);
  EXPECT_TRUE(std::isinf(jump.peak_speed_m_s()));

  Reference ramp = move(Reference::Shape::kStep, 0.1, 0.12, {0.01, 0.0, 0.0}, 0.1);
  ramp.limits.acceleration_m_s2 = 5.0;  // ignored by a step
  EXPECT_NEAR(ramp.at(1.0), 0.11, 1e-15);
  EXPECT_DOUBLE_EQ(ramp.setpoint(1.0).v_m_s, 0.01);
  EXPECT_TRUE(ramp.setpoint(1.0).has_velocity);
  EXPECT_FALSE(ramp.setpoint(1.0).has_acceleration);  // impulsive at the ramp's corners
  EXPECT_EQ(ramp.at(2.0), 0.12);
  EXPECT_NEAR(ramp.at(6.0), 0.11, 1e-15);
  EXPECT_DOUBLE_EQ(ramp.peak_speed_m_s(), 0.01);
}

TEST(ReferenceKinds, AChirpSweepsItsFrequencyLinearly) {
  Reference r;
  r.shape = Reference::Shape::kChirp;
  r.centre_m = 0.125;
  r.amplitude_m = 0.02;
  r.frequency_hz = 0.1;
  r.end_frequency_hz = 1.0;
  r.sweep_s = 30.0;
  // The instantaneous frequency from the spacing of rising zero crossings.
  std::vector<double> rising;
  const double dt = 1e-4;
  for (double t = dt; t < 40.0; t += dt) {
    if (r.at(t - dt) < 0.125 && r.at(t) >= 0.125) rising.push_back(t);
  }
  ASSERT_GT(rising.size(), 20U);
  for (std::size_t k = 1; k < rising.size(); ++k) {
    const double mid = 0.5 * (rising[k] + rising[k - 1]);
    const double expected = mid < 30.0 ? 0.1 + 0.9 * mid / 30.0 : 1.0;
    if (rising[k - 1] < 30.0 && rising[k] > 30.0) continue;  // a period across the sweep's end
    EXPECT_NEAR(1.0 / (rising[k] - rising[k - 1]), expected, 2e-3 * expected) << "at " << mid << " s";
  }
  // (f0 + f1) T / 2 = 16.5 cycles in the sweep, then 10 at 1 Hz.
  EXPECT_EQ(std::count_if(rising.begin(), rising.end(), [](double t) { return t < 30.0; }), 16);
  EXPECT_EQ(rising.size(), 26U);
  // (At the sweep's end the acceleration steps: df/dt falls to 0.)
  for (const double t : {0.0, 3.0, 17.2, 29.9, 30.1, 35.0}) expect_derivatives(r, t, 1e-6);
  EXPECT_DOUBLE_EQ(r.period_s(), 1.0);
  EXPECT_NEAR(r.peak_speed_m_s(), 2 * std::numbers::pi * 0.02, 1e-15);
}

TEST(ReferenceKinds, AMultiSineIsTheSumOfItsSines) {
  Reference r;
  r.shape = Reference::Shape::kMultiSine;
  r.centre_m = 0.125;
  r.sines = 3;
  r.amplitudes_m = {0.02, 0.01, 0.005};
  r.frequencies_hz = {0.1, 0.35, 1.2};
  for (const double t : {0.0, 0.7, 3.1, 12.9}) {
    double y = 0.125;
    for (std::size_t i = 0; i < 3; ++i)
      y += r.amplitudes_m[i] * std::sin(2 * std::numbers::pi * r.frequencies_hz[i] * t);
    EXPECT_NEAR(r.at(t), y, 1e-15);
    expect_derivatives(r, t, 1e-7);
  }
  EXPECT_DOUBLE_EQ(r.scale_m(), 0.035);
  EXPECT_DOUBLE_EQ(r.period_s(), 10.0);  // the slowest component's
  EXPECT_NEAR(r.peak_speed_m_s(), 2 * std::numbers::pi * (0.002 + 0.0035 + 0.006), 1e-15);
}

TEST(ReferenceKinds, TheWavesKeepTheirBoundsAndSpeeds) {
  const Reference sine{Reference::Shape::kSine, 0.1, 0.05, 0.25};
  EXPECT_EQ(sine.scale_m(), 0.05);
  EXPECT_DOUBLE_EQ(sine.lowest_m(), 0.05);
  EXPECT_DOUBLE_EQ(sine.highest_m(), 0.15);
  EXPECT_DOUBLE_EQ(sine.peak_speed_m_s(), 2 * std::numbers::pi * 0.25 * 0.05);
  const Reference tri{Reference::Shape::kTriangle, 0.1, 0.05, 0.25};
  EXPECT_DOUBLE_EQ(tri.peak_speed_m_s(), 0.05);
  EXPECT_EQ(tri.period_s(), 4.0);
}

TEST(ReferenceKinds, AProfileInterpolatesItsPointsAndHoldsTheLast) {
  auto table = std::make_unique<ProfileTable>();
  Reference r = profile_on<4>(*table, {0.0, 1.0, 3.0, 4.0}, {0.1, 0.12, 0.12, 0.08});
  EXPECT_EQ(r.at(-1.0), 0.1);
  EXPECT_EQ(r.at(0.0), 0.1);
  EXPECT_NEAR(r.at(0.5), 0.11, 1e-15);
  EXPECT_NEAR(r.setpoint(0.5).v_m_s, 0.02, 1e-15);  // the segment's slope
  EXPECT_EQ(r.at(1.0), 0.12);
  EXPECT_NEAR(r.at(3.5), 0.10, 1e-15);
  EXPECT_NEAR(r.setpoint(3.5).v_m_s, -0.04, 1e-15);
  EXPECT_EQ(r.at(4.0), 0.08);
  EXPECT_EQ(r.at(100.0), 0.08);  // held, at rest
  EXPECT_EQ(r.setpoint(100.0).v_m_s, 0.0);
  EXPECT_FALSE(r.setpoint(0.5).has_acceleration);
  // Continuous in position everywhere, the points included.
  for (double t = 0.0; t < 4.5; t += 1e-3) ASSERT_LE(std::fabs(r.at(t + 1e-3) - r.at(t)), 0.04 * 1e-3 + 1e-15) << t;
  EXPECT_DOUBLE_EQ(r.period_s(), 4.0);
  EXPECT_DOUBLE_EQ(r.scale_m(), 0.02);
  EXPECT_DOUBLE_EQ(r.lowest_m(), 0.08);
  EXPECT_DOUBLE_EQ(r.highest_m(), 0.12);
  EXPECT_NEAR(r.peak_speed_m_s(), 0.04, 1e-15);
  // Velocities given are interpolated as well.
  table->has_velocity = true;
  table->v_m_s = {0.0, 0.02, 0.0, 0.0};
  EXPECT_NEAR(r.setpoint(0.5).v_m_s, 0.01, 1e-15);
  EXPECT_NEAR(r.setpoint(2.0).v_m_s, 0.01, 1e-15);
  EXPECT_NEAR(r.peak_speed_m_s(), 0.02, 1e-15);
  // Every point is found: a full table, looked up at and between each point.
  auto full = std::make_unique<ProfileTable>();
  full->points = ProfileTable::kMaxPoints;
  for (std::size_t i = 0; i < full->points; ++i) {
    full->t_s[i] = 0.001 * static_cast<double>(i);
    full->y_m[i] = static_cast<double>(i);
  }
  for (std::size_t i = 0; i + 1 < full->points; i += 997) {
    EXPECT_EQ(full->at(full->t_s[i]).y_m, static_cast<double>(i));
    EXPECT_NEAR(full->at(0.5 * (full->t_s[i] + full->t_s[i + 1])).y_m, static_cast<double>(i) + 0.5, 1e-6);
  }
}

// Repeated, a profile runs its points again from the first once they end: its period the
// points' span, continuous where the file ends as it starts.
TEST(ReferenceKinds, ARepeatedProfileRunsItsPointsAgainFromTheFirst) {
  auto table = std::make_unique<ProfileTable>();
  Reference r = profile_on<3>(*table, {1.0, 2.0, 3.0}, {0.1, 0.12, 0.1});
  EXPECT_EQ(r.at(3.5), 0.1);  // once: held after the last point
  r.repeat = true;
  EXPECT_EQ(r.at(0.5), 0.1);  // before the first point: the first, as once
  EXPECT_NEAR(r.at(1.5), 0.11, 1e-15);
  EXPECT_NEAR(r.at(3.5), 0.11, 1e-15);  // 1.5 s again
  EXPECT_NEAR(r.setpoint(3.5).v_m_s, 0.02, 1e-15);
  EXPECT_NEAR(r.setpoint(4.5).v_m_s, -0.02, 1e-15);  // 2.5 s again
  EXPECT_NEAR(r.at(102.5), 0.11, 1e-12);             // the hundredth time round
  EXPECT_DOUBLE_EQ(r.period_s(), 2.0);
  EXPECT_DOUBLE_EQ(table->wrapped(3.0), 1.0);
  EXPECT_DOUBLE_EQ(table->wrapped(0.5), 0.5);
  for (double t = 0.0; t < 10.0; t += 1e-3) ASSERT_LE(std::fabs(r.at(t + 1e-3) - r.at(t)), 0.02 * 1e-3 + 1e-12) << t;
}

TEST(ReferenceKinds, NoneAllocatesOrLocks) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  Reference chirp;
  chirp.shape = Reference::Shape::kChirp;
  Reference multi;
  multi.shape = Reference::Shape::kMultiSine;
  multi.sines = 2;
  multi.amplitudes_m = {0.01, 0.01};
  multi.frequencies_hz = {0.1, 0.2};
  const Reference references[] = {move(Reference::Shape::kStep, 0.1, 0.12, {}),
                                  move(Reference::Shape::kTrapezoid, 0.1, 0.12, {0.02, 0.1, 0.0}),
                                  move(Reference::Shape::kSCurve, 0.1, 0.12, {0.02, 0.1, 1.0}), chirp, multi};
  auto table = std::make_unique<ProfileTable>();
  Reference profile = profile_on<3>(*table, {0.0, 1.0, 2.0}, {0.1, 0.11, 0.1});
  double sum = 0.0;
  test::AllocationGuard guard;
  for (int k = 0; k < 1000; ++k) sum += profile.setpoint(0.01 * k).y_m;
  profile.repeat = true;  // five times round its 2 s
  for (int k = 0; k < 1000; ++k) sum += profile.setpoint(0.01 * k).y_m;
  for (const Reference& r : references) {
    for (int k = 0; k < 1000; ++k) sum += r.setpoint(0.01 * k).y_m;
  }
  EXPECT_EQ(guard.calls(), 0U);
  EXPECT_EQ(guard.lock_calls(), 0U);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
}  // namespace ehlc::control
