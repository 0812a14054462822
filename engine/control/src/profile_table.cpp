#include "ehlc/control/profile_table.h"

#include <algorithm>
#include <cmath>

namespace ehlc::control {

// [rt-begin] the profile, evaluated every tick
Setpoint ProfileTable::at(double t) const noexcept {
  Setpoint s;
  s.has_velocity = true;
  if (points == 0) return s;
  if (points == 1 || t <= t_s[0]) {
    s.y_m = y_m[0];
    return s;
  }
  const std::size_t last = points - 1;
  if (t >= t_s[last]) {
    s.y_m = y_m[last];
    return s;
  }
  // The segment [t_lo, t_hi) holding t: t_s[lo] <= t < t_s[hi].
  std::size_t lo = 0;
  std::size_t hi = last;
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    (t_s[mid] <= t ? lo : hi) = mid;
  }
  const double span = t_s[hi] - t_s[lo];
  const double u = (t - t_s[lo]) / span;
  s.y_m = y_m[lo] + (y_m[hi] - y_m[lo]) * u;
  s.v_m_s = has_velocity ? v_m_s[lo] + (v_m_s[hi] - v_m_s[lo]) * u : (y_m[hi] - y_m[lo]) / span;
  return s;
}

double ProfileTable::wrapped(double t) const noexcept {
  const double span = duration_s();
  if (points < 2 || !(span > 0.0) || t <= t_s[0]) return t;
  return t_s[0] + std::fmod(t - t_s[0], span);
}
// [rt-end]

double ProfileTable::lowest_m() const noexcept {
  return points == 0 ? 0.0 : *std::min_element(y_m.begin(), y_m.begin() + static_cast<std::ptrdiff_t>(points));
}

double ProfileTable::highest_m() const noexcept {
  return points == 0 ? 0.0 : *std::max_element(y_m.begin(), y_m.begin() + static_cast<std::ptrdiff_t>(points));
}

double ProfileTable::peak_speed_m_s() const noexcept {
  double peak = 0.0;
  for (std::size_t i = 0; i < points; ++i) {
    if (has_velocity) peak = std::max(peak, std::fabs(v_m_s[i]));
    if (!has_velocity && i + 1 < points)
      peak = std::max(peak, std::fabs((y_m[i + 1] - y_m[i]) / (t_s[i + 1] - t_s[i])));
  }
  return peak;
}

}  // namespace ehlc::control
