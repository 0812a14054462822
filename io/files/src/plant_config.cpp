// Plant files (scenarios/plant/*.toml) into the simulator's parameters, every field required
// and range-checked, the whole checked for consistency by the simulator itself.
#include "ehlc/io/files/plant_config.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "ehlc/io/base/text_file.h"
#include "embedded_scenarios.h"

namespace ehlc::io {
namespace {

using plant::ActuatorDrift;
using plant::ActuatorParams;
using plant::SensorNoise;

struct Field {
  const char* table;
  const char* key;
  double ActuatorParams::*member;
  double min;
  double max;
};

// Loose plausibility ranges; the Actuator constructor checks consistency between fields.
constexpr Field kFields[] = {
    {"motor", "time_constant_s", &ActuatorParams::motor_time_constant_s, 1e-4, 1.0},
    {"motor", "max_speed_rad_s", &ActuatorParams::max_speed_rad_s, 1.0, 1000.0},
    {"motor", "max_accel_rad_s2", &ActuatorParams::max_accel_rad_s2, 1.0, 1e6},
    {"pump", "displacement_m3_rad", &ActuatorParams::displacement_m3_rad, 1e-9, 1e-4},
    {"pump", "internal_leakage_m3_s_pa", &ActuatorParams::internal_leakage_m3_s_pa, 0.0, 1e-9},
    {"pump", "external_leakage_m3_s_pa", &ActuatorParams::external_leakage_m3_s_pa, 0.0, 1e-9},
    {"cylinder", "bore_m", &ActuatorParams::bore_m, 0.005, 0.5},
    {"cylinder", "rod_m", &ActuatorParams::rod_m, 0.002, 0.5},
    {"cylinder", "stroke_m", &ActuatorParams::stroke_m, 0.01, 5.0},
    {"cylinder", "dead_volume_cap_m3", &ActuatorParams::dead_volume_cap_m3, 1e-7, 0.1},
    {"cylinder", "dead_volume_rod_m3", &ActuatorParams::dead_volume_rod_m3, 1e-7, 0.1},
    {"load", "moving_mass_kg", &ActuatorParams::moving_mass_kg, 0.1, 1e5},
    {"load", "load_mass_kg", &ActuatorParams::load_mass_kg, 0.0, 1e5},
    {"load", "incline_deg", &ActuatorParams::incline_deg, -90.0, 90.0},
    {"friction", "stiction_n", &ActuatorParams::stiction_n, 0.0, 1e5},
    {"friction", "coulomb_n", &ActuatorParams::coulomb_n, 0.0, 1e5},
    {"friction", "stribeck_speed_m_s", &ActuatorParams::stribeck_speed_m_s, 1e-5, 1.0},
    {"friction", "viscous_n_s_m", &ActuatorParams::viscous_n_s_m, 0.0, 1e6},
    {"hydraulics", "accumulator_pa", &ActuatorParams::accumulator_pa, 1e5, 400e5},
    {"hydraulics", "makeup_crack_pa", &ActuatorParams::makeup_crack_pa, 0.0, 10e5},
    {"hydraulics", "makeup_gain_m3_s_pa", &ActuatorParams::makeup_gain_m3_s_pa, 1e-13, 1e-6},
    {"hydraulics", "relief_pa", &ActuatorParams::relief_pa, 2e5, 700e5},
    {"hydraulics", "relief_gain_m3_s_pa", &ActuatorParams::relief_gain_m3_s_pa, 1e-13, 1e-6},
    {"holding_valve", "engage_s", &ActuatorParams::holding_valve_engage_s, 0.0, 1.0},
    {"holding_valve", "release_s", &ActuatorParams::holding_valve_release_s, 0.0, 1.0},
    {"holding_valve", "leakage_m3_s_pa", &ActuatorParams::holding_valve_leakage_m3_s_pa, 0.0, 1e-9},
    {"oil", "bulk_modulus_pa", &ActuatorParams::oil_bulk_modulus_pa, 1e7, 3e9},
    {"oil", "bulk_modulus_per_k", &ActuatorParams::bulk_modulus_per_k, 0.0, 0.0099},
    {"oil", "air_fraction", &ActuatorParams::air_fraction, 0.0, 0.19},
    {"oil", "temperature_c", &ActuatorParams::temperature_c, -20.0, 100.0},
    {"oil", "reference_temperature_c", &ActuatorParams::reference_temperature_c, -20.0, 100.0},
    {"oil", "viscosity_per_k", &ActuatorParams::viscosity_per_k, 0.0, 0.19},
    {"integration", "substep_s", &ActuatorParams::substep_s, 1e-6, 1e-3},
};

}  // namespace

PlantConfig read_plant(const ConfigTable& root) {
  PlantConfig c;
  const char* tables[] = {"motor",      "pump",          "cylinder", "load",       "friction",
                          "hydraulics", "holding_valve", "oil",      "integration"};
  for (const char* t : tables) {
    const ConfigTable table = root.table(t);
    for (const Field& f : kFields) {
      if (std::string(f.table) == t) c.params.*f.member = table.number(f.key, f.min, f.max);
    }
    table.reject_unknown_keys();
  }
  const ConfigTable s = root.table("sensors");
  c.noise.position_std_m = s.number("position_std_m", 0.0, 1.0);
  c.noise.speed_std_m_s = s.number("speed_std_m_s", 0.0, 1.0);
  c.noise.omega_std_rad_s = s.number("omega_std_rad_s", 0.0, 100.0);
  c.noise.pressure_std_pa = s.number("pressure_std_pa", 0.0, 1e7);
  c.noise.adc_bits = static_cast<unsigned>(s.integer("adc_bits", 0, 24));
  c.noise.position_span_m = s.number("position_span_m", 1e-3, 10.0);
  c.noise.speed_span_m_s = s.number("speed_span_m_s", 1e-3, 10.0);
  c.noise.omega_span_rad_s = s.number("omega_span_rad_s", 1.0, 1e4);
  c.noise.pressure_span_pa = s.number("pressure_span_pa", 1e4, 1e9);
  s.reject_unknown_keys();
  const ConfigTable d = root.table("drift");
  c.drift.enabled = d.boolean_or("enabled", false);
  c.drift.duration_s = d.number("duration_s", 1e-3, 1e7);
  c.drift.accumulator_end_pa = d.number("accumulator_end_pa", 1e5, 400e5);
  c.drift.temperature_end_c = d.number("temperature_end_c", -20.0, 100.0);
  d.reject_unknown_keys();
  try {
    const plant::Actuator check(c.params, c.drift, c.noise);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(root.source() + ": " + e.what());
  }
  return c;
}

void check_plant_as_run(const plant::ActuatorParams& params, const PlantConfig& rig, const std::string& where) {
  try {
    const plant::Actuator check(params, rig.drift, rig.noise);
  } catch (const std::invalid_argument& e) {
    std::ostringstream s;
    s << where << "with a load of " << params.load_mass_kg << " kg" << (rig.drift.enabled ? " and the drift" : "")
      << ", as run: " << e.what();
    throw ConfigError(s.str());
  }
}

namespace {

using Shape = control::Reference::Shape;

// The reference as a scenario gives it, naming its keys.
std::string describe_range(const control::Reference& r) {
  std::ostringstream s;
  if (r.shape == Shape::kProfile) {
    s << "of the profile in reference.file (from " << r.lowest_m() << " to " << r.highest_m() << " m)";
  } else if (r.is_move()) {
    s << "a " << control::shape_name(r.shape) << " from reference.centre_m = " << r.centre_m
      << " m to reference.target_m = " << r.target_m << " m";
  } else if (r.shape == Shape::kMultiSine) {
    s << "a multi-sine of " << r.centre_m << " +- " << r.scale_m() << " m (the sum of reference.amplitudes_m; from "
      << r.lowest_m() << " to " << r.highest_m() << " m)";
  } else {
    s << r.centre_m << " +- " << r.amplitude_m << " m (from " << r.lowest_m() << " to " << r.highest_m() << " m)";
  }
  return s.str();
}

// The key that sets the reference's peak speed.
const char* speed_key(const control::Reference& r) noexcept {
  switch (r.shape) {
    case Shape::kStep: return "reference.rate_limit_m_s";
    case Shape::kTrapezoid:
    case Shape::kSCurve: return "reference.max_velocity_m_s";
    case Shape::kMultiSine: return "reference.amplitudes_m and frequencies_hz (2 pi sum f_i A_i)";
    case Shape::kChirp: return "reference.amplitude_m and the higher of its frequencies (2 pi f A)";
    case Shape::kProfile: return "the profile in reference.file";
    default: return "reference.amplitude_m and frequency_hz";
  }
}

}  // namespace

void check_reference_in_stroke(const control::Reference& reference, const plant::ActuatorParams& params,
                               const std::string& where) {
  const double lo = reference.lowest_m();
  const double hi = reference.highest_m();
  if (!(lo >= 0.0 && hi <= params.stroke_m)) {
    std::ostringstream s;
    s << where << "the reference " << describe_range(reference) << " leaves the plant's stroke [0, " << params.stroke_m
      << "] m";
    throw ConfigError(s.str());
  }
}

double top_piston_speed_m_s(const plant::ActuatorParams& params) noexcept {
  const double cap_area_m2 = std::numbers::pi / 4.0 * params.bore_m * params.bore_m;
  return params.displacement_m3_rad * params.max_speed_rad_s / cap_area_m2;
}

double top_piston_acceleration_m_s2(const plant::ActuatorParams& params) noexcept {
  const double cap_area_m2 = std::numbers::pi / 4.0 * params.bore_m * params.bore_m;
  return params.displacement_m3_rad * params.max_accel_rad_s2 / cap_area_m2;
}

void check_reference_feasible(const control::Reference& reference, const plant::ActuatorParams& params,
                              const std::string& where) {
  check_reference_in_stroke(reference, params, where);
  // The paper's waves keep the speeds they always had (its training stage asks up to 0.07 m/s
  // of a 0.06 m/s rig, and saturates by design); a step without a rate limit jumps.
  if (reference.shape == Shape::kSine || reference.shape == Shape::kTriangle) return;
  const double v = reference.peak_speed_m_s();
  if (std::isinf(v)) return;
  const double top = top_piston_speed_m_s(params);
  if (v > top) {
    std::ostringstream s;
    s << where << "the reference asks for " << v << " m/s (" << speed_key(reference)
      << "), more than the actuator's top speed of " << top
      << " m/s (the pump's full flow, displacement_m3_rad x max_speed_rad_s, into the cap side)";
    throw ConfigError(s.str());
  }
  if (reference.shape != Shape::kTrapezoid && reference.shape != Shape::kSCurve) return;
  const double top_a = top_piston_acceleration_m_s2(params);
  if (reference.limits.acceleration_m_s2 > top_a) {
    std::ostringstream s;
    s << where << "the reference asks for " << reference.limits.acceleration_m_s2
      << " m/s^2 (reference.max_acceleration_m_s2), more than the actuator's top acceleration of " << top_a
      << " m/s^2 (the motor's limit, displacement_m3_rad x max_accel_rad_s2, into the cap side)";
    throw ConfigError(s.str());
  }
}

PlantConfig load_plant(const std::string& path) {
  const bool embedded = path.empty();
  const std::string source = embedded ? std::string("embedded plant 'lab-rig'") : path;
  const std::string text = embedded ? std::string(kDefaultPlant) : read_text_file(path, "plant file");
  const toml::table doc = ConfigTable::parse(text, source);
  const ConfigTable root(doc, source, "");
  PlantConfig c = read_plant(root);
  root.reject_unknown_keys();
  return c;
}

}  // namespace ehlc::io
