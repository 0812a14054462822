#include "ehlc/io/files/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace ehlc::io {
namespace {

CompensationRecord sample(std::uint64_t t, double error, double omega = 20.0, double command = 20.0) {
  CompensationRecord r{};
  r.tick = t;
  r.sample.y_ref_m = 0.1 + error;
  r.sample.y_m = 0.1;
  r.sample.omega_rad_s = omega;
  r.sample.omega_ref_rad_s = command;
  r.command.omega_ref_rad_s = command;
  return r;
}

RunWindow window() {
  RunWindow w;
  w.period_s = 1e-3;
  w.reference_period_s = 1.0;  // 1000 ticks
  w.amplitude_m = 0.05;
  w.last_periods = 2;
  w.dead_zone = {-5.0, 8.0};
  return w;
}

TEST(Metrics, ErrorsAreInPercentOfTheAmplitude) {
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 5000; ++t) {
    s.push_back(sample(t, 0.005 * std::sin(2.0 * std::numbers::pi * static_cast<double>(t) / 1000.0)));
  }
  const ControlMetrics m = compute_metrics(s, window());
  EXPECT_NEAR(m.rms_percent, 10.0 / std::sqrt(2.0), 1e-9);  // 5 mm of 50 mm, RMS of a sine
  EXPECT_NEAR(m.rms_last_percent, 10.0 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(m.max_percent, 10.0, 1e-6);
  ASSERT_EQ(m.period_rms_percent.size(), 5U);
  EXPECT_FALSE(m.time_to_halve_s);  // no learning
  EXPECT_FALSE(m.unstable());
  EXPECT_FALSE(m.saturated());
  EXPECT_NEAR(m.error_growth, 1.0, 1e-6);  // the same envelope in both steady periods
}

TEST(Metrics, TheSpeedLoopIsTheCompensationsSlopeInVTimesThePlants) {
  // A plant giving 0.4 mm/s per rad/s out of its dead-zone (-5..8 rad/s), and a compensation
  // of 2000 rad/s per m/s of the measured speed, plus terms in y_ref and y: a loop gain of 0.8.
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 5000; ++t) {
    const double phase = 2.0 * std::numbers::pi * static_cast<double>(t) / 1000.0;
    const double omega = 100.0 * std::sin(phase);
    CompensationRecord r = sample(t, 0.0, omega);
    r.sample.y_m = 0.1 + 0.01 * std::sin(2.0 * phase);
    r.sample.y_ref_m = r.sample.y_m + 0.002 * std::cos(3.0 * phase);
    r.sample.v_m_s = r.sample.omega_rad_s > 8.0 || r.sample.omega_rad_s < -5.0 ? 4e-4 * omega : 0.0;
    r.sample.omega_comp_rad_s = 2000.0 * r.sample.v_m_s + 300.0 * r.sample.y_ref_m - 50.0 * r.sample.y_m + 1.0;
    s.push_back(r);
  }
  RunWindow w = window();
  EXPECT_FALSE(compute_metrics(s, w).speed_loop);  // only where asked (indirect, at the measured speed)
  w.speed_loop = true;
  const ControlMetrics m = compute_metrics(s, w);
  ASSERT_TRUE(m.speed_loop);
  EXPECT_NEAR(m.speed_loop->compensation_rad_s_per_m_s, 2000.0, 1e-6);
  EXPECT_NEAR(m.speed_loop->plant_m_s_per_rad_s, 4e-4, 1e-12);
  EXPECT_NEAR(m.speed_loop->gain, 0.8, 1e-9);
  // A compensation that never moves closes no loop.
  for (CompensationRecord& r : s) r.sample.omega_comp_rad_s = 0.0;
  EXPECT_FALSE(compute_metrics(s, w).speed_loop);
}

TEST(Metrics, TheHalvingTimeCountsFromTheStartOfLearning) {
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 6000; ++t) s.push_back(sample(t, t < 3000 ? 0.01 : 0.001));
  RunWindow w = window();
  w.learning = true;
  w.learn_from_tick = 3000;
  const ControlMetrics m = compute_metrics(s, w);
  EXPECT_NEAR(m.rms_before_learning_percent, 20.0, 1e-9);
  // The 2 s window is clamped to the 1 s period: the first window wholly after the start
  // (3000..3999) has halved against the same phase one period earlier (2000..2999): 1 s.
  ASSERT_TRUE(m.time_to_halve_s);
  EXPECT_NEAR(*m.time_to_halve_s, 1.0, 1e-9);
  EXPECT_NEAR(m.rms_first_period_after_percent, 2.0, 1e-9);
  EXPECT_NEAR(m.rms_last_percent, 2.0, 1e-9);
}

TEST(Metrics, AWindowShorterThanAPeriodResolvesTheHalvingTime) {
  // 10 mm of error until 0.35 s after the start, then 1 mm; a 0.2 s (200 tick) window. The
  // window holding j ticks of 1 mm has a mean square of (j * 1 + (200 - j) * 100) / 200 mm^2,
  // at most a quarter of the baseline's 100 mm^2 from j >= 15000 / 99 = 151.5: j = 152, so
  // 0.35 + 0.152 = 0.502 s (a one-period window would read 1 s).
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 6000; ++t) s.push_back(sample(t, t < 3350 ? 0.01 : 0.001));
  RunWindow w = window();
  w.learning = true;
  w.learn_from_tick = 3000;
  w.halving_window_s = 0.2;
  const ControlMetrics m = compute_metrics(s, w);
  ASSERT_TRUE(m.time_to_halve_s);
  EXPECT_NEAR(*m.time_to_halve_s, 0.502, 1e-9);
  EXPECT_NEAR(m.rms_before_learning_percent, 20.0, 1e-9);  // the last full period, as before
  EXPECT_NEAR(m.rms_first_period_after_percent, std::sqrt(0.35 * 400.0 + 0.65 * 4.0), 1e-9);
}

TEST(Metrics, TheHalvingTimeComparesTheSamePhaseOfAPeriodicError) {
  // 10 mm * sin(2 pi t / 1 s) until 0.3 s after the start, then 2 mm * sin; a 0.1 s window.
  // With S(a, b) the integral of sin^2(2 pi x) from a to b, the window ending at t has halved
  // against the same phase one period earlier when 4 S(0.3, t) + 100 S(t - 0.1, 0.3) <=
  // 25 S(t - 0.1, t), i.e. 75 S(t - 0.1, 0.3) <= 21 S(0.3, t): from t = 0.3827 s, 0.383 s to
  // the tick.
  const auto error = [](std::uint64_t t) {
    const double phase = 2.0 * std::numbers::pi * static_cast<double>(t) / 1000.0;
    return (t < 3300 ? 0.01 : 0.002) * std::sin(phase);
  };
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 6000; ++t) s.push_back(sample(t, error(t)));
  RunWindow w = window();
  w.learning = true;
  w.learn_from_tick = 3000;
  w.halving_window_s = 0.1;
  // The trap: the first window after the start (3000..3099, about the sine's zero crossing)
  // is below half the baseline period's RMS, so a comparison with that would read 0.1 s.
  double first = 0.0;
  for (std::uint64_t t = 3000; t < 3100; ++t) first += error(t) * error(t);
  EXPECT_LT(std::sqrt(first / 100.0), 0.5 * 0.01 / std::sqrt(2.0));
  const ControlMetrics m = compute_metrics(s, w);
  ASSERT_TRUE(m.time_to_halve_s);
  EXPECT_NEAR(*m.time_to_halve_s, 0.383, 1e-3 + 1e-9);
}

TEST(Metrics, AnErrorThatNeverHalvesHasNoHalvingTime) {
  RunWindow w = window();
  w.learning = true;
  w.learn_from_tick = 3000;
  w.halving_window_s = 0.1;
  const auto run = [](double before_m, double after_m) {
    std::vector<CompensationRecord> s;
    for (std::uint64_t t = 0; t < 6000; ++t) {
      const double phase = 2.0 * std::numbers::pi * static_cast<double>(t) / 1000.0;
      s.push_back(sample(t, (t < 3000 ? before_m : after_m) * std::sin(phase)));
    }
    return s;
  };
  // 10 mm to 6 mm: every window's RMS is 0.6 of its baseline's.
  EXPECT_FALSE(compute_metrics(run(0.01, 0.006), w).time_to_halve_s);
  EXPECT_TRUE(compute_metrics(run(0.01, 0.004), w).time_to_halve_s);  // 0.4 does halve
  // No error before the start: nothing to halve, even with none after.
  EXPECT_FALSE(compute_metrics(run(0.0, 0.0), w).time_to_halve_s);
}

TEST(Metrics, LearningFromWithinTheFirstPeriodCountsOnlyPhasesWithABaseline) {
  // 10 mm until tick 100, then none; learning from tick 100 (0.1 s into the 1 s period).
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 3000; ++t) s.push_back(sample(t, t < 100 ? 0.01 : 0.0));
  RunWindow w = window();
  w.learning = true;
  w.learn_from_tick = 100;
  w.halving_window_s = 0.2;  // longer than the 0.1 s before the start: no baseline window
  EXPECT_FALSE(compute_metrics(s, w).time_to_halve_s);
  // 0.05 s: the first window with its same-phase baseline inside 0..100 is 1000..1049
  // (baseline 0..49): 1050 - 100 ticks, 0.95 s.
  w.halving_window_s = 0.05;
  const ControlMetrics m = compute_metrics(s, w);
  ASSERT_TRUE(m.time_to_halve_s);
  EXPECT_NEAR(*m.time_to_halve_s, 0.95, 1e-9);
  EXPECT_EQ(m.rms_before_learning_percent, 0.0);  // no full period before the start
}

TEST(Metrics, DeadZoneSaturationAndOscillation) {
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 4000; ++t) {
    const double omega = t % 4 == 0 ? 0.0 : 30.0;                  // a quarter inside [-5, 8]
    const double command = t >= 3000 && t < 3100 ? 157.08 : 30.0;  // 5 % of the last 2000 ticks
    s.push_back(sample(t, 0.0, omega, command));
  }
  const ControlMetrics m = compute_metrics(s, window());
  EXPECT_NEAR(m.dead_zone_fraction, 0.25, 1e-12);
  EXPECT_NEAR(m.saturation_fraction, 0.05, 1e-12);
  // omega alternates 0, 30, 30, 30 about a mean of 22.5: RMS deviation sqrt(3) * 7.5.
  EXPECT_NEAR(m.omega_oscillation_rad_s, std::sqrt(3.0) * 7.5, 0.1);
  EXPECT_TRUE(m.unstable());  // by the oscillation
  EXPECT_TRUE(m.saturated());
}

TEST(Metrics, SaturationAloneIsAtCapacityNotUnstableAndItsErrorIsGivenApart) {
  // A smooth pump speed; the command at the limit for the last 300 ticks of each period with
  // 4 mm of error there, 1 mm elsewhere.
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 4000; ++t) {
    const bool at_limit = t % 1000 >= 700;
    const double omega = 100.0 * std::sin(2.0 * std::numbers::pi * static_cast<double>(t) / 1000.0);
    s.push_back(sample(t, at_limit ? 0.004 : 0.001, omega, at_limit ? -157.08 : 50.0));
  }
  const ControlMetrics m = compute_metrics(s, window());
  EXPECT_NEAR(m.saturation_fraction, 0.3, 1e-12);
  EXPECT_NEAR(m.rms_saturated_percent, 8.0, 1e-9);  // 4 mm of 50 mm
  EXPECT_NEAR(m.rms_unsaturated_percent, 2.0, 1e-9);
  EXPECT_NEAR(m.rms_last_percent, std::sqrt(0.3 * 64.0 + 0.7 * 4.0), 1e-9);
  EXPECT_TRUE(m.saturated());
  EXPECT_FALSE(m.unstable());
}

TEST(Metrics, ACommandCyclingThroughItsLimitsIsUnstableOneFollowingItsReferenceIsAtCapacity) {
  // A 1 Hz sine reference (two reversals a period, four in the steady state) tracked within
  // 1 mm, the pump speed smooth; the command at the limit throughout, its sign either the
  // reference's direction or a 5 Hz square wave.
  const auto run = [](bool cycling) {
    std::vector<CompensationRecord> s;
    for (std::uint64_t t = 0; t < 4000; ++t) {
      const double phase = 2.0 * std::numbers::pi * static_cast<double>(t) / 1000.0;
      const double rising = std::cos(phase);
      const double square = std::sin(5.0 * phase + 0.5);
      CompensationRecord r = sample(t, 0.001, 20.0, 157.08 * ((cycling ? square : rising) >= 0.0 ? 1.0 : -1.0));
      r.sample.y_ref_m = 0.1 + 0.05 * std::sin(phase);
      r.sample.y_m = r.sample.y_ref_m - 0.001;
      s.push_back(r);
    }
    return compute_metrics(s, window());
  };
  const ControlMetrics following = run(false);
  EXPECT_EQ(following.reference_reversals, 4U);
  EXPECT_EQ(following.command_reversals, 4U);
  EXPECT_TRUE(following.saturated());
  EXPECT_FALSE(following.unstable());
  const ControlMetrics cycling = run(true);
  EXPECT_EQ(cycling.reference_reversals, 4U);
  EXPECT_EQ(cycling.command_reversals, 20U);  // ten a second
  EXPECT_TRUE(cycling.unstable());
}

TEST(Metrics, AGrowingErrorEnvelopeIsUnstableAboveItsFloorOnly) {
  // A sine error whose amplitude doubles each period: 1.6, 3.2, 6.4, 12.8 mm.
  const auto growing = [](double start_m) {
    std::vector<CompensationRecord> s;
    for (std::uint64_t t = 0; t < 4000; ++t) {
      const double a = start_m * std::pow(2.0, static_cast<double>(t / 1000));
      s.push_back(sample(t, a * std::sin(2.0 * std::numbers::pi * static_cast<double>(t) / 1000.0)));
    }
    return compute_metrics(s, window());
  };
  const ControlMetrics big = growing(0.0016);  // the steady state's last period peaks at 25.6 %
  EXPECT_NEAR(big.error_growth, 2.0, 1e-6);
  EXPECT_TRUE(big.unstable());
  const ControlMetrics small = growing(0.0001);  // grows as much, but peaks at 1.6 %
  EXPECT_NEAR(small.error_growth, 2.0, 1e-6);
  EXPECT_FALSE(small.unstable());
  EXPECT_FALSE(small.saturated());
}

TEST(Metrics, TheSteadyStateIsTheLastWholePeriods) {
  // 2.5 periods with last_periods = 2: the steady state is ticks 500..2499.
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 2500; ++t) s.push_back(sample(t, t < 500 ? 0.01 : 0.0025));
  const ControlMetrics m = compute_metrics(s, window());
  EXPECT_NEAR(m.rms_last_percent, 5.0, 1e-9);
  EXPECT_EQ(m.period_rms_percent.size(), 2U);
  // Learning from tick 1700 (not on a period boundary): the baseline is period 0 (ticks 0..999),
  // the last that ends before it; the first window wholly after it ends at 2700 > 2500: never.
  RunWindow w = window();
  w.learning = true;
  w.learn_from_tick = 1700;
  const ControlMetrics later = compute_metrics(s, w);
  EXPECT_NEAR(later.rms_before_learning_percent, std::sqrt(0.5 * 400.0 + 0.5 * 25.0), 1e-9);
  EXPECT_FALSE(later.time_to_halve_s);
  w.learn_from_tick = 1200;  // the window 1200..2199 is wholly after it and has halved
  EXPECT_NEAR(*compute_metrics(s, w).time_to_halve_s, 1.0, 1e-9);
}

TEST(Metrics, AShortRunHasTheWholeRunAsItsSteadyState) {
  std::vector<CompensationRecord> s;
  for (std::uint64_t t = 0; t < 300; ++t) s.push_back(sample(t, 0.0025));
  const ControlMetrics m = compute_metrics(s, window());
  EXPECT_NEAR(m.rms_last_percent, 5.0, 1e-9);
  EXPECT_TRUE(m.period_rms_percent.empty());
  EXPECT_THROW((void)compute_metrics({}, window()), std::invalid_argument);
}

}  // namespace
}  // namespace ehlc::io
