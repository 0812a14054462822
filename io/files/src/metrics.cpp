// compute_metrics: a control run's figures from its records, window by window.
#include "ehlc/io/files/metrics.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace ehlc::io {

bool ControlMetrics::saturated() const noexcept { return saturation_fraction > kSaturatedFraction; }

bool ControlMetrics::unstable() const noexcept {
  return !(omega_oscillation_rad_s < kUnstableOscillation) ||
         command_reversals > kUnstableReversals * reference_reversals + 2 ||
         (error_growth > kUnstableGrowth && max_last_percent > kUnstableGrowthFloor);
}

namespace {

double error_m(const CompensationRecord& r) { return r.sample.y_ref_m - r.sample.y_m; }

// Where the windows of a run lie, in ticks.
struct Layout {
  std::size_t per_period = 1;  ///< ticks per reference period
  std::size_t n = 0;           ///< ticks in the run
  std::size_t periods = 0;     ///< whole reference periods in the run
  std::size_t last_from = 0;   ///< the first tick of the steady state
  double scale = 1.0;          ///< metres of error to % of the amplitude
};

Layout layout(std::size_t n, const RunWindow& w) {
  Layout l;
  l.per_period = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(w.reference_period_s / w.period_s)));
  l.n = n;
  l.scale = 100.0 / w.amplitude_m;
  l.periods = n / l.per_period;
  // The steady-state window: the last N periods, or the whole run when it is shorter.
  const std::size_t last = std::min<std::size_t>(w.last_periods, l.periods);
  l.last_from = last > 0 ? n - last * l.per_period : 0;
  return l;
}

// The errors over the whole run and the steady state, the dead-zone and saturation shares.
void error_figures(const std::vector<CompensationRecord>& samples, const RunWindow& w, const Layout& l,
                   ControlMetrics& m) {
  double sum = 0.0;
  double sum_last = 0.0;
  double sum_saturated = 0.0;
  std::size_t saturated = 0;
  std::size_t in_band = 0;
  for (std::size_t i = 0; i < l.n; ++i) {
    const double e = error_m(samples[i]);
    sum += e * e;
    m.max_percent = std::max(m.max_percent, std::abs(e) * l.scale);
    if (i >= l.last_from) {
      sum_last += e * e;
      m.max_last_percent = std::max(m.max_last_percent, std::abs(e) * l.scale);
      if (std::abs(samples[i].sample.omega_ref_rad_s) >= 0.999 * w.command_limit_rad_s) {
        ++saturated;
        sum_saturated += e * e;
      }
    }
    in_band += w.dead_zone.contains(samples[i].sample.omega_rad_s) ? 1U : 0U;
  }
  const std::size_t steady = l.n - l.last_from;
  if (w.settle_s > 0.0) {
    const std::size_t half = std::max<std::size_t>(1, l.per_period / 2);
    const auto settle = static_cast<std::size_t>(std::llround(w.settle_s / w.period_s));
    double sum_settled = 0.0;
    std::size_t settled = 0;
    for (std::size_t i = l.last_from; i < l.n; ++i) {
      if (i % half < settle) continue;
      const double e = error_m(samples[i]);
      sum_settled += e * e;
      ++settled;
    }
    if (settled > 0) m.rms_settled_percent = std::sqrt(sum_settled / static_cast<double>(settled)) * l.scale;
  }
  m.rms_percent = std::sqrt(sum / static_cast<double>(l.n)) * l.scale;
  m.rms_last_percent = std::sqrt(sum_last / static_cast<double>(steady)) * l.scale;
  m.dead_zone_fraction = static_cast<double>(in_band) / static_cast<double>(l.n);
  m.saturation_fraction = static_cast<double>(saturated) / static_cast<double>(steady);
  if (saturated > 0) m.rms_saturated_percent = std::sqrt(sum_saturated / static_cast<double>(saturated)) * l.scale;
  if (saturated < steady) {
    m.rms_unsaturated_percent =
        std::sqrt((sum_last - sum_saturated) / static_cast<double>(steady - saturated)) * l.scale;
  }
}

// The error envelope's growth over the steady state: the largest |e| of its last period over
// that of its first; 1 with fewer than two periods in it, or a first period without error.
double error_growth(const std::vector<CompensationRecord>& samples, const Layout& l) {
  const std::size_t periods = (l.n - l.last_from) / l.per_period;
  if (periods < 2) return 1.0;
  const auto envelope = [&](std::size_t from) {
    double m = 0.0;
    for (std::size_t i = from; i < from + l.per_period; ++i) m = std::max(m, std::abs(error_m(samples[i])));
    return m;
  };
  const double first = envelope(l.last_from);
  const double last = envelope(l.n - l.per_period);
  return first > 0.0 ? last / first : 1.0;
}

std::vector<double> period_rms(const std::vector<CompensationRecord>& samples, const Layout& l) {
  std::vector<double> rms;
  for (std::size_t p = 0; p < l.periods; ++p) {
    double s = 0.0;
    for (std::size_t i = p * l.per_period; i < (p + 1) * l.per_period; ++i) {
      const double e = error_m(samples[i]);
      s += e * e;
    }
    rms.push_back(std::sqrt(s / static_cast<double>(l.per_period)) * l.scale);
  }
  return rms;
}

// Ticks in the halving window: halving_window_s, at least one tick and at most one period.
std::size_t halving_window_ticks(const RunWindow& w, const Layout& l) {
  const double ticks = std::round(w.halving_window_s / w.period_s);
  if (!(ticks >= 1.0)) return 1;  // also NaN
  if (ticks >= static_cast<double>(l.per_period)) return l.per_period;
  return static_cast<std::size_t>(ticks);
}

// The first tick t (stepped by one tick) with the window [t - W, t) wholly after the start
// whose RMS error is at most half the RMS of the baseline window at the same phase: the window
// [b - W, b) with b = t - k * P for the smallest whole k that gives b <= start. A t whose
// baseline window would begin before tick 0 (learning from within the first period), or
// whose baseline is zero, is skipped. Sums of squares are compared: sum_t <= 0.25 * sum_b.
std::optional<double> halving_time(const std::vector<double>& sq, const RunWindow& w, const Layout& l,
                                   std::size_t start) {
  const std::size_t win = halving_window_ticks(w, l);
  if (start < win) return std::nullopt;  // no baseline window of that length at all
  const std::size_t p = l.per_period;
  for (std::size_t t = start + win; t <= l.n; ++t) {
    const std::size_t k = (t - start + p - 1) / p;  // the smallest k with t - k * p <= start
    if (k * p > t - win) continue;                  // the baseline window begins before tick 0
    const std::size_t b = t - k * p;
    const double base = sq[b] - sq[b - win];
    if (!(base > 0.0)) continue;  // no error at that phase: nothing to halve
    if (sq[t] - sq[t - win] <= 0.25 * base) return static_cast<double>(t - start) * w.period_s;
  }
  return std::nullopt;
}

// The baseline, the first period after learning starts, and how soon the error halves.
void learning_figures(const std::vector<CompensationRecord>& samples, const RunWindow& w, const Layout& l,
                      ControlMetrics& m) {
  if (!w.learning) return;
  const auto start = static_cast<std::size_t>(w.learn_from_tick);
  std::vector<double> sq(l.n + 1, 0.0);  // prefix sums of the squared error
  for (std::size_t i = 0; i < l.n; ++i) {
    const double e = error_m(samples[i]);
    sq[i + 1] = sq[i] + e * e;
  }
  m.time_to_halve_s = halving_time(sq, w, l, start);
  if (start < l.per_period) return;
  // The baseline: the last full period that ends at or before learning starts (the ticks of
  // it inside the run, when learning would start after the run's end).
  const std::size_t base_end = start - start % l.per_period;  // a period boundary
  const double base_sum = sq[std::min(base_end, l.n)] - sq[std::min(base_end - l.per_period, l.n)];
  m.rms_before_learning_percent = std::sqrt(base_sum / static_cast<double>(l.per_period)) * l.scale;
  if (start + l.per_period <= l.n) {
    m.rms_first_period_after_percent =
        std::sqrt((sq[start + l.per_period] - sq[start]) / static_cast<double>(l.per_period)) * l.scale;
  }
}

// The pump speed about its centred moving mean (prefix sums), over the steady state.
double omega_oscillation(const std::vector<CompensationRecord>& samples, const RunWindow& w, const Layout& l) {
  const auto half = static_cast<std::size_t>(std::llround(0.05 / w.period_s));
  std::vector<double> prefix(l.n + 1, 0.0);
  for (std::size_t i = 0; i < l.n; ++i) prefix[i + 1] = prefix[i] + samples[i].sample.omega_rad_s;
  double osc = 0.0;
  std::size_t counted = 0;
  for (std::size_t i = std::max(l.last_from, half); i + half < l.n; ++i) {
    const double mean = (prefix[i + half + 1] - prefix[i - half]) / static_cast<double>(2 * half + 1);
    const double d = samples[i].sample.omega_rad_s - mean;
    osc += d * d;
    ++counted;
  }
  return counted > 0 ? std::sqrt(osc / static_cast<double>(counted)) : 0.0;
}

// Sign changes over the steady state of a signal that counts only beyond +-threshold (a
// hysteresis: a signal that dwells between the thresholds keeps its last side).
template <typename Signal>
std::uint64_t reversals(const Layout& l, double threshold, Signal signal) {
  std::uint64_t count = 0;
  int side = 0;
  for (std::size_t i = l.last_from; i < l.n; ++i) {
    const double x = signal(i);
    const int now = x > threshold ? 1 : (x < -threshold ? -1 : 0);
    if (now != 0 && side != 0 && now != side) ++count;
    if (now != 0) side = now;
  }
  return count;
}

// The command's swings across half its limit, and the reference's reversals of direction.
void reversal_figures(const std::vector<CompensationRecord>& samples, const RunWindow& w, const Layout& l,
                      ControlMetrics& m) {
  m.command_reversals =
      reversals(l, 0.5 * w.command_limit_rad_s, [&](std::size_t i) { return samples[i].sample.omega_ref_rad_s; });
  m.reference_reversals = reversals(
      l, 0.0, [&](std::size_t i) { return i > 0 ? samples[i].sample.y_ref_m - samples[i - 1].sample.y_ref_m : 0.0; });
}

// The least-squares coefficients from the normal equations xtx b = xty, or empty where they
// are singular.
template <int N>
std::optional<Eigen::Matrix<double, N, 1>> least_squares(const Eigen::Matrix<double, N, N>& xtx,
                                                         const Eigen::Matrix<double, N, 1>& xty) {
  const Eigen::FullPivLU<Eigen::Matrix<double, N, N>> lu(xtx);
  if (!lu.isInvertible()) return std::nullopt;
  return lu.solve(xty);
}

std::optional<SpeedLoop> speed_loop(const std::vector<CompensationRecord>& samples, const RunWindow& w,
                                    const Layout& l) {
  Eigen::Matrix4d comp_xtx = Eigen::Matrix4d::Zero();
  Eigen::Vector4d comp_xty = Eigen::Vector4d::Zero();
  Eigen::Matrix2d plant_xtx = Eigen::Matrix2d::Zero();
  Eigen::Vector2d plant_xty = Eigen::Vector2d::Zero();
  for (std::size_t i = l.last_from; i < l.n; ++i) {
    const control::CompensationSample& s = samples[i].sample;
    const Eigen::Vector4d x(s.v_m_s, s.y_ref_m, s.y_m, 1.0);
    comp_xtx += x * x.transpose();
    comp_xty += x * s.omega_comp_rad_s;
    if (w.dead_zone.contains(s.omega_rad_s)) continue;
    const Eigen::Vector2d p(s.omega_rad_s, 1.0);
    plant_xtx += p * p.transpose();
    plant_xty += p * s.v_m_s;
  }
  const auto comp = least_squares<4>(comp_xtx, comp_xty);
  const auto plant = least_squares<2>(plant_xtx, plant_xty);
  if (!comp || !plant || !((*comp)(0) != 0.0)) return std::nullopt;
  return SpeedLoop{(*comp)(0), (*plant)(0), (*comp)(0) * (*plant)(0)};
}

}  // namespace

ControlMetrics compute_metrics(const std::vector<CompensationRecord>& samples, const RunWindow& w) {
  if (samples.empty()) throw std::invalid_argument("metrics: no samples");
  const Layout l = layout(samples.size(), w);
  ControlMetrics m;
  error_figures(samples, w, l, m);
  m.period_rms_percent = period_rms(samples, l);
  learning_figures(samples, w, l, m);
  m.omega_oscillation_rad_s = omega_oscillation(samples, w, l);
  m.error_growth = error_growth(samples, l);
  reversal_figures(samples, w, l, m);
  if (w.speed_loop) m.speed_loop = speed_loop(samples, w, l);
  return m;
}

}  // namespace ehlc::io
