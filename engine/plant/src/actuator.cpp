#include "ehlc/plant/actuator.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace ehlc::plant {
namespace {

constexpr double kGravity = 9.80665;
constexpr double kAtmosphere = 1.0e5;
constexpr double kPolytropic = 1.4;      // kappa, adiabatic air
constexpr double kVapourGauge = -0.9e5;  // pressures cannot fall below ~0.1 bar absolute

void require(bool ok, const char* name, const char* rule) {
  if (!ok) throw std::invalid_argument(std::string("actuator parameter ") + name + " " + rule);
}

// [rt-begin] called by step and measure
double clamp(double v, double lo, double hi) noexcept { return v < lo ? lo : (v > hi ? hi : v); }

// A/D conversion: saturates at +-span, then rounds to span / 2^bits.
double quantise(double v, unsigned bits, double span) noexcept {
  if (bits == 0) return v;
  v = clamp(v, -span, span);
  const double q = span / std::ldexp(1.0, static_cast<int>(bits));
  return std::nearbyint(v / q) * q;
}
// [rt-end]

}  // namespace

Actuator::Actuator(const ActuatorParams& p, const ActuatorDrift& drift, const SensorNoise& noise, std::uint64_t seed)
    : params_(p), drift_(drift), noise_(noise), rng_(seed) {
  auto finite = [](double v) { return std::isfinite(v); };
  require(finite(p.motor_time_constant_s) && p.motor_time_constant_s > 0, "motor_time_constant_s", "must be > 0");
  require(finite(p.max_speed_rad_s) && p.max_speed_rad_s > 0, "max_speed_rad_s", "must be > 0");
  require(finite(p.max_accel_rad_s2) && p.max_accel_rad_s2 > 0, "max_accel_rad_s2", "must be > 0");
  require(finite(p.displacement_m3_rad) && p.displacement_m3_rad > 0, "displacement_m3_rad", "must be > 0");
  require(finite(p.internal_leakage_m3_s_pa) && p.internal_leakage_m3_s_pa >= 0, "internal_leakage_m3_s_pa",
          "must be >= 0");
  require(finite(p.external_leakage_m3_s_pa) && p.external_leakage_m3_s_pa >= 0, "external_leakage_m3_s_pa",
          "must be >= 0");
  require(finite(p.bore_m) && p.bore_m > 0, "bore_m", "must be > 0");
  require(finite(p.rod_m) && p.rod_m > 0 && p.rod_m < p.bore_m, "rod_m", "must be > 0 and smaller than bore_m");
  require(finite(p.stroke_m) && p.stroke_m > 0, "stroke_m", "must be > 0");
  require(finite(p.dead_volume_cap_m3) && p.dead_volume_cap_m3 > 0, "dead_volume_cap_m3", "must be > 0");
  require(finite(p.dead_volume_rod_m3) && p.dead_volume_rod_m3 > 0, "dead_volume_rod_m3", "must be > 0");
  require(finite(p.moving_mass_kg) && p.moving_mass_kg > 0, "moving_mass_kg", "must be > 0");
  require(finite(p.load_mass_kg) && p.load_mass_kg >= 0, "load_mass_kg", "must be >= 0");
  require(finite(p.incline_deg) && p.incline_deg >= -90 && p.incline_deg <= 90, "incline_deg", "must be in [-90, 90]");
  require(finite(p.stiction_n) && p.stiction_n >= 0, "stiction_n", "must be >= 0");
  require(finite(p.coulomb_n) && p.coulomb_n >= 0 && p.coulomb_n <= p.stiction_n, "coulomb_n",
          "must be in [0, stiction_n]");
  require(finite(p.stribeck_speed_m_s) && p.stribeck_speed_m_s > 0, "stribeck_speed_m_s", "must be > 0");
  require(finite(p.viscous_n_s_m) && p.viscous_n_s_m >= 0, "viscous_n_s_m", "must be >= 0");
  require(finite(p.accumulator_pa) && p.accumulator_pa > p.makeup_crack_pa, "accumulator_pa",
          "must exceed makeup_crack_pa");
  require(finite(p.makeup_crack_pa) && p.makeup_crack_pa >= 0, "makeup_crack_pa", "must be >= 0");
  require(finite(p.makeup_gain_m3_s_pa) && p.makeup_gain_m3_s_pa > 0, "makeup_gain_m3_s_pa", "must be > 0");
  require(finite(p.relief_pa) && p.relief_pa > p.accumulator_pa, "relief_pa", "must exceed accumulator_pa");
  require(finite(p.relief_gain_m3_s_pa) && p.relief_gain_m3_s_pa > 0, "relief_gain_m3_s_pa", "must be > 0");
  require(finite(p.holding_valve_engage_s) && p.holding_valve_engage_s >= 0, "holding_valve_engage_s", "must be >= 0");
  require(finite(p.holding_valve_release_s) && p.holding_valve_release_s >= 0, "holding_valve_release_s",
          "must be >= 0");
  require(finite(p.holding_valve_leakage_m3_s_pa) && p.holding_valve_leakage_m3_s_pa >= 0,
          "holding_valve_leakage_m3_s_pa", "must be >= 0");
  require(finite(p.oil_bulk_modulus_pa) && p.oil_bulk_modulus_pa > 0, "oil_bulk_modulus_pa", "must be > 0");
  require(finite(p.bulk_modulus_per_k) && p.bulk_modulus_per_k >= 0 && p.bulk_modulus_per_k < 0.01,
          "bulk_modulus_per_k", "must be in [0, 0.01)");
  require(finite(p.air_fraction) && p.air_fraction >= 0 && p.air_fraction < 0.2, "air_fraction", "must be in [0, 0.2)");
  require(finite(p.temperature_c) && p.temperature_c >= -20 && p.temperature_c <= 100, "temperature_c",
          "must be in [-20, 100]");
  require(finite(p.reference_temperature_c), "reference_temperature_c", "must be finite");
  require(finite(p.viscosity_per_k) && p.viscosity_per_k >= 0 && p.viscosity_per_k < 0.2, "viscosity_per_k",
          "must be in [0, 0.2)");
  require(finite(p.substep_s) && p.substep_s > 0 && p.substep_s <= 1e-3, "substep_s", "must be in (0, 1 ms]");
  if (drift_.enabled) {
    require(finite(drift_.duration_s) && drift_.duration_s > 0, "drift.duration_s", "must be > 0");
    require(finite(drift_.accumulator_end_pa) && drift_.accumulator_end_pa > p.makeup_crack_pa &&
                drift_.accumulator_end_pa < p.relief_pa,
            "drift.accumulator_end_pa", "must lie between makeup_crack_pa and relief_pa");
    require(finite(drift_.temperature_end_c) && drift_.temperature_end_c >= -20 && drift_.temperature_end_c <= 100,
            "drift.temperature_end_c", "must be in [-20, 100]");
    // The modulus must stay positive over the drift.
    require(1.0 - p.bulk_modulus_per_k * (drift_.temperature_end_c - p.reference_temperature_c) > 0.1,
            "drift.temperature_end_c", "is so hot that the bulk modulus would vanish");
  }
  require(1.0 - p.bulk_modulus_per_k * (p.temperature_c - p.reference_temperature_c) > 0.1, "temperature_c",
          "is so hot that the bulk modulus would vanish");
  require(noise.adc_bits <= 24, "sensors.adc_bits", "must be in [0, 24]");
  for (const double span :
       {noise.position_span_m, noise.speed_span_m_s, noise.omega_span_rad_s, noise.pressure_span_pa}) {
    require(std::isfinite(span) && span > 0, "sensors span", "must be > 0");
  }
  for (const double std : {noise.position_std_m, noise.speed_std_m_s, noise.omega_std_rad_s, noise.pressure_std_pa}) {
    require(std::isfinite(std) && std >= 0, "sensors noise", "must be >= 0");
  }
  const double pi = std::numbers::pi;
  area_cap_ = pi * p.bore_m * p.bore_m / 4.0;
  area_rod_ = area_cap_ - pi * p.rod_m * p.rod_m / 4.0;
  check_substep(p, drift);
  weight_n_ = (p.moving_mass_kg + p.load_mass_kg) * kGravity * std::sin(p.incline_deg * pi / 180.0);
  update_conditions();
  reset(p.stroke_m / 2.0);
}

void Actuator::check_substep(const ActuatorParams& p, const ActuatorDrift& drift) const {
  // The piston against the oil springs is integrated explicitly: h * omega_n must stay well
  // below 2. Stiffest case: piston at either end (smallest chamber), oil at its stiffest.
  const double pi = std::numbers::pi;
  const double coldest = drift.enabled ? std::min(p.temperature_c, drift.temperature_end_c) : p.temperature_c;
  const double beta = p.oil_bulk_modulus_pa * (1.0 - p.bulk_modulus_per_k * (coldest - p.reference_temperature_c));
  const double k_cap = beta * area_cap_ * area_cap_ / p.dead_volume_cap_m3;
  const double k_rod = beta * area_rod_ * area_rod_ / p.dead_volume_rod_m3;
  const double omega_n = std::sqrt((k_cap + k_rod) / (p.moving_mass_kg + p.load_mass_kg));
  if (p.substep_s * omega_n > 0.5) {
    throw std::invalid_argument("actuator parameter substep_s is too long for the hydraulic resonance (" +
                                std::to_string(omega_n / (2 * pi)) + " Hz at the stroke ends): use at most " +
                                std::to_string(0.5 / omega_n) + " s");
  }
}

void Actuator::set_load_mass_kg(double kg) {
  require(std::isfinite(kg) && kg >= 0, "load_mass_kg", "must be >= 0");
  ActuatorParams p = params_;
  p.load_mass_kg = kg;
  try {
    check_substep(p, drift_);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("actuator parameter load_mass_kg " + std::to_string(kg) +
                                " kg is too light: " + e.what());
  }
  params_.load_mass_kg = kg;
  weight_n_ = (p.moving_mass_kg + kg) * kGravity * std::sin(p.incline_deg * std::numbers::pi / 180.0);
}

// [rt-begin] the simulator runs on the fast thread (io::SimulatedPlant)
void Actuator::update_conditions() noexcept {
  double accumulator = params_.accumulator_pa;
  double temperature = params_.temperature_c;
  if (drift_.enabled) {
    const double s = clamp(time_s_ / drift_.duration_s, 0.0, 1.0);
    accumulator += s * (drift_.accumulator_end_pa - params_.accumulator_pa);
    temperature += s * (drift_.temperature_end_c - params_.temperature_c);
  }
  accumulator_pa_ = accumulator;
  temperature_c_ = temperature;
  const double dt = temperature - params_.reference_temperature_c;
  leak_scale_ = std::exp(params_.viscosity_per_k * dt);  // mu_ref / mu(T)
  oil_modulus_ = params_.oil_bulk_modulus_pa * (1.0 - params_.bulk_modulus_per_k * dt);
}
// [rt-end]

// [rt-begin] called by substep
double Actuator::bulk_modulus(double p_pa) const noexcept {
  const double p_abs = std::max(p_pa + kAtmosphere, 0.05 * kAtmosphere);
  const double air = params_.air_fraction * std::pow(kAtmosphere / p_abs, 1.0 / kPolytropic) / (kPolytropic * p_abs);
  return 1.0 / (1.0 / oil_modulus_ + air);
}
// [rt-end]

void Actuator::reset(double x_m) noexcept {
  clock_ns_ = 0;
  time_s_ = 0.0;
  update_conditions();
  state_.setZero();
  state_[kX] = clamp(x_m, 0.0, params_.stroke_m);
  // Static equilibrium: the low side at the make-up level, the other side carrying the
  // difference between weight and charge force.
  const double makeup = accumulator_pa_ - params_.makeup_crack_pa;
  double p1 = (weight_n_ + makeup * area_rod_) / area_cap_;
  double p2 = makeup;
  if (p1 < makeup) {
    p1 = makeup;
    p2 = (makeup * area_cap_ - weight_n_) / area_rod_;
  }
  state_[kP1] = p1;
  state_[kP2] = p2;
  stuck_ = true;
  valve_closed_ = false;
  valve_commanded_closed_ = false;
  valve_delay_left_s_ = 0.0;
}

double Actuator::net_force_n() const noexcept { return state_[kP1] * area_cap_ - state_[kP2] * area_rod_ - weight_n_; }

// [rt-begin] the simulator's step, on the fast thread
void Actuator::step(double omega_ref_rad_s, double dt_s) noexcept {
  if (!(dt_s > 0.0)) return;
  const double n = std::ceil(dt_s / params_.substep_s - 1e-9);
  const auto steps = static_cast<long>(n < 1.0 ? 1.0 : (n > 1e7 ? 1e7 : n));  // bounded
  const double h = dt_s / static_cast<double>(steps);
  const double ref = std::isfinite(omega_ref_rad_s) ? omega_ref_rad_s : 0.0;
  // The clock in whole nanoseconds, the sub-steps' time from the step's start: no time summed
  // in floating point, so a week or a month of steps keeps its timestamps to the nanosecond.
  const double start_s = static_cast<double>(clock_ns_) / 1e9;
  for (long i = 0; i < steps; ++i) {
    substep(ref, h);
    time_s_ = start_s + static_cast<double>(i + 1) * h;
    if (valve_closed_ != valve_commanded_closed_) advance_holding_valve(h);
  }
  clock_ns_ += std::llround(dt_s * 1e9);
  time_s_ = static_cast<double>(clock_ns_) / 1e9;  // correctly rounded: whole seconds exact
}

void Actuator::command_holding_valve(bool close) noexcept {
  if (close == valve_commanded_closed_) return;  // the same command: the delay runs on
  valve_commanded_closed_ = close;
  // The opposite command while a change was under way cancels it; otherwise the delay starts.
  valve_delay_left_s_ = close ? params_.holding_valve_engage_s : params_.holding_valve_release_s;
  if (close == valve_closed_ || !(valve_delay_left_s_ > 0.0)) {
    valve_closed_ = close;
    valve_delay_left_s_ = 0.0;
  }
}

// The valve switches at the end of the sub-step that completes its delay (a millionth of a
// sub-step early at most, so that the rounding of the sum of the sub-steps cannot add one).
void Actuator::advance_holding_valve(double h) noexcept {
  valve_delay_left_s_ -= h;
  if (valve_delay_left_s_ <= 1e-6 * h) {
    valve_closed_ = valve_commanded_closed_;
    valve_delay_left_s_ = 0.0;
  }
}
// [rt-end]

// [rt-begin] called by step
void Actuator::substep(double omega_ref, double h) noexcept {
  const ActuatorParams& p = params_;
  if (drift_.enabled) update_conditions();
  State& s = state_;

  // Motor speed loop.
  const double target = clamp(omega_ref, -p.max_speed_rad_s, p.max_speed_rad_s);
  // (tau + h) instead of tau: the backward-Euler form, stable for any sub-step.
  const double accel =
      clamp((target - s[kOmega]) / (p.motor_time_constant_s + h), -p.max_accel_rad_s2, p.max_accel_rad_s2);
  s[kOmega] += accel * h;

  // Chamber pressures, linearly implicit in the chamber's own pressure:
  //   dp/dt = k (a - b p)  ->  p' = (p + h k a) / (1 + h k b)
  const double q_pump = p.displacement_m3_rad * s[kOmega];
  const double ci = p.internal_leakage_m3_s_pa * leak_scale_;
  const double ce = p.external_leakage_m3_s_pa * leak_scale_;
  const double makeup = accumulator_pa_ - p.makeup_crack_pa;
  const double v = s[kV];
  auto advance = [&](double pj, double other, double inflow, double volume) {
    const double k = bulk_modulus(pj) / volume;
    auto solve = [&](bool makeup_open, bool relief_open) {
      double a = inflow + ci * other;
      double b = ci + ce;
      if (makeup_open) {
        a += p.makeup_gain_m3_s_pa * makeup;
        b += p.makeup_gain_m3_s_pa;
      }
      if (relief_open) {
        a += p.relief_gain_m3_s_pa * p.relief_pa;
        b += p.relief_gain_m3_s_pa;
      }
      return (pj + h * k * a) / (1.0 + h * k * b);
    };
    bool makeup_open = pj < makeup;
    bool relief_open = pj > p.relief_pa;
    double next = solve(makeup_open, relief_open);
    // A valve that the step carries the pressure across opens within the step.
    if (!makeup_open && next < makeup) next = solve(true, relief_open);
    if (!relief_open && next > p.relief_pa) next = solve(makeup_open, true);
    return next < kVapourGauge ? kVapourGauge : next;
  };
  // Behind a closed holding valve only the piston's displacement and the seat leakage act.
  const double cv = p.holding_valve_leakage_m3_s_pa * leak_scale_;
  auto trapped = [&](double pj, double inflow, double volume) {
    const double k = bulk_modulus(pj) / volume;
    const double next = (pj + h * k * inflow) / (1.0 + h * k * cv);
    return next < kVapourGauge ? kVapourGauge : next;
  };
  const double v1 = p.dead_volume_cap_m3 + area_cap_ * s[kX];
  const double v2 = p.dead_volume_rod_m3 + area_rod_ * (p.stroke_m - s[kX]);
  const double p1 =
      valve_closed_ ? trapped(s[kP1], -area_cap_ * v, v1) : advance(s[kP1], s[kP2], q_pump - area_cap_ * v, v1);
  const double p2 =
      valve_closed_ ? trapped(s[kP2], area_rod_ * v, v2) : advance(s[kP2], s[kP1], -q_pump + area_rod_ * v, v2);
  s[kP1] = p1;
  s[kP2] = p2;

  // Piston: stiction, then Coulomb + Stribeck + viscous friction, symplectic Euler.
  const double force = p1 * area_cap_ - p2 * area_rod_ - weight_n_;
  const double mass = p.moving_mass_kg + p.load_mass_kg;
  if (stuck_) {
    if (std::abs(force) <= p.stiction_n) return;
    stuck_ = false;
  }
  const double direction = v != 0.0 ? (v > 0.0 ? 1.0 : -1.0) : (force > 0.0 ? 1.0 : -1.0);
  const double ratio = v / p.stribeck_speed_m_s;
  const double viscous = p.viscous_n_s_m / leak_scale_;  // mu(T) / mu_ref
  const double friction = direction * (p.coulomb_n + (p.stiction_n - p.coulomb_n) * std::exp(-ratio * ratio));
  // Viscous friction at the new speed (backward Euler), so thick, cold oil cannot destabilise it.
  double v_next = (v + h * (force - friction) / mass) / (1.0 + h * viscous / mass);
  if (v_next * direction <= 0.0 && std::abs(force) <= p.stiction_n) {
    // The speed crossed zero and the net force cannot break stiction: the piston sticks.
    s[kV] = 0.0;
    stuck_ = true;
    return;
  }
  double x_next = s[kX] + h * v_next;
  if (x_next <= 0.0 || x_next >= p.stroke_m) {
    // Inelastic end stop.
    x_next = clamp(x_next, 0.0, p.stroke_m);
    v_next = 0.0;
    stuck_ = true;
  }
  s[kV] = v_next;
  s[kX] = x_next;
}
// [rt-end]

// [rt-begin] the simulated sensors, on the fast thread
SensorSample Actuator::measure() noexcept {
  SensorSample out;
  const bool noisy =
      noise_.position_std_m > 0 || noise_.speed_std_m_s > 0 || noise_.omega_std_rad_s > 0 || noise_.pressure_std_pa > 0;
  auto noise = [&](double std) { return noisy && std > 0 ? std * rng_.normal() : 0.0; };
  out.y_m = quantise(state_[kX] + noise(noise_.position_std_m), noise_.adc_bits, noise_.position_span_m);
  out.v_m_s = quantise(state_[kV] + noise(noise_.speed_std_m_s), noise_.adc_bits, noise_.speed_span_m_s);
  out.omega_rad_s = quantise(state_[kOmega] + noise(noise_.omega_std_rad_s), noise_.adc_bits, noise_.omega_span_rad_s);
  out.load_pressure_pa =
      quantise(state_[kP1] - state_[kP2] + noise(noise_.pressure_std_pa), noise_.adc_bits, noise_.pressure_span_pa);
  return out;
}
// [rt-end]

}  // namespace ehlc::plant
