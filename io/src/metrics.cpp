#include "ehlc/io/metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ehlc::io {

bool ControlMetrics::stable() const noexcept {
  return omega_oscillation_rad_s < kMaxStableOscillation && saturation_fraction <= kMaxStableSaturation;
}

ControlMetrics compute_metrics(const std::vector<CompensationRecord>& samples, const RunWindow& w) {
  const auto per_period =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(w.reference_period_s / w.period_s)));
  if (samples.empty()) throw std::invalid_argument("metrics: no samples");
  const double scale = 100.0 / w.amplitude_m;
  ControlMetrics m;
  const std::size_t n = samples.size();
  const std::size_t periods = n / per_period;
  // The steady-state window: the last N periods, or the whole run when it is shorter.
  const std::size_t last = std::min<std::size_t>(w.last_periods, periods);
  const std::size_t last_from = last > 0 ? n - last * per_period : 0;
  double sum = 0.0;
  double sum_last = 0.0;
  std::size_t in_band = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = samples[i].sample.y_ref_m - samples[i].sample.y_m;
    sum += e * e;
    m.max_percent = std::max(m.max_percent, std::abs(e) * scale);
    if (i >= last_from) {
      sum_last += e * e;
      m.max_last_percent = std::max(m.max_last_percent, std::abs(e) * scale);
    }
    if (i >= last_from && std::abs(samples[i].sample.omega_ref_rad_s) >= 0.999 * w.command_limit_rad_s) {
      m.saturation_fraction += 1.0;
    }
    in_band += w.dead_zone.contains(samples[i].sample.omega_rad_s) ? 1U : 0U;
  }
  m.rms_percent = std::sqrt(sum / static_cast<double>(n)) * scale;
  m.rms_last_percent = std::sqrt(sum_last / static_cast<double>(n - last_from)) * scale;
  m.dead_zone_fraction = static_cast<double>(in_band) / static_cast<double>(n);
  m.saturation_fraction /= static_cast<double>(n - last_from);

  for (std::size_t p = 0; p < periods; ++p) {
    double s = 0.0;
    for (std::size_t i = p * per_period; i < (p + 1) * per_period; ++i) {
      const double e = samples[i].sample.y_ref_m - samples[i].sample.y_m;
      s += e * e;
    }
    m.period_rms_percent.push_back(std::sqrt(s / static_cast<double>(per_period)) * scale);
  }
  // The baseline: the last full period that ends at or before learning starts.
  const std::size_t start = static_cast<std::size_t>(w.learn_from_tick);
  if (w.learning && start >= per_period) {
    const std::size_t base_end = start - start % per_period;  // a period boundary
    double s = 0.0;
    for (std::size_t i = base_end - per_period; i < base_end && i < n; ++i) {
      const double e = samples[i].sample.y_ref_m - samples[i].sample.y_m;
      s += e * e;
    }
    m.rms_before_learning_percent = std::sqrt(s / static_cast<double>(per_period)) * scale;
    // The RMS over one reference period (the error is periodic with it), for windows that lie
    // wholly after the start, stepped by 100 ms: the first end at which it is at most half the
    // baseline. It can read no less than one period.
    std::vector<double> sq(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const double e = samples[i].sample.y_ref_m - samples[i].sample.y_m;
      sq[i + 1] = sq[i] + e * e;
    }
    if (start + per_period <= n) {
      m.rms_first_period_after_percent =
          std::sqrt((sq[start + per_period] - sq[start]) / static_cast<double>(per_period)) * scale;
    }
    const std::size_t step = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(0.1 / w.period_s)));
    for (std::size_t end = start + per_period; end <= n; end += step) {
      const double rms = std::sqrt((sq[end] - sq[end - per_period]) / static_cast<double>(per_period)) * scale;
      if (rms <= 0.5 * m.rms_before_learning_percent) {
        m.time_to_halve_s = static_cast<double>(end - start) * w.period_s;
        break;
      }
    }
  }
  // Oscillation: pump speed about its centred moving mean (prefix sums), over the last periods.
  const auto half = static_cast<std::size_t>(std::llround(0.05 / w.period_s));
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + samples[i].sample.omega_rad_s;
  double osc = 0.0;
  std::size_t counted = 0;
  for (std::size_t i = std::max(last_from, half); i + half < n; ++i) {
    const double mean = (prefix[i + half + 1] - prefix[i - half]) / static_cast<double>(2 * half + 1);
    const double d = samples[i].sample.omega_rad_s - mean;
    osc += d * d;
    ++counted;
  }
  m.omega_oscillation_rad_s = counted > 0 ? std::sqrt(osc / static_cast<double>(counted)) : 0.0;
  return m;
}

}  // namespace ehlc::io
