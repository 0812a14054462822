// characterise_plant: the simulated rig at four loads, through its drift, and under the P
// regulator alone, with the CSV columns of docs/actuator.md.
#include "ehlc/io/experiments/plant_characterisation.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <iomanip>
#include <numbers>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "ehlc/control/reference.h"
#include "ehlc/io/base/plot_script.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/plant/dead_zone.h"
#include "ehlc/training/closed_loop.h"

namespace ehlc::io {
namespace {

using control::PRegulator;
using control::Reference;
using plant::Actuator;
using plant::ActuatorDrift;
using plant::ActuatorParams;
using plant::DeadZone;
using training::TraceRow;

constexpr Reference kSine{Reference::Shape::kSine, 0.125, 0.05, 0.1};  // 50 mm at 0.1 Hz about mid-stroke
constexpr double kRunSeconds = 40.0;
constexpr double kSettleSeconds = 20.0;  // the characteristic is drawn from the second half
constexpr double kLoadsKg[] = {0.0, 15.0, 30.0, 60.0};
constexpr double kDriftLoadKg = 60.0;

// One row per `every` ticks from `from_s` on; documented columns.
void write_csv(const std::filesystem::path& path, const std::vector<TraceRow>& rows, double from_s, std::size_t every) {
  std::ostringstream f;
  f << "t_s,y_ref_m,y_m,v_m_s,omega_rad_s,omega_ref_rad_s,load_pressure_pa,p1_pa,p2_pa,accumulator_pa,temperature_c\n";
  f << std::setprecision(9);
  for (std::size_t i = 0; i < rows.size(); i += every) {
    const TraceRow& r = rows[i];
    if (r.t_s < from_s) continue;
    f << r.t_s << ',' << r.y_ref_m << ',' << r.y_m << ',' << r.v_m_s << ',' << r.omega_rad_s << ',' << r.omega_ref_rad_s
      << ',' << r.load_pressure_pa << ',' << r.p1_pa << ',' << r.p2_pa << ',' << r.accumulator_pa << ','
      << r.temperature_c << '\n';
  }
  write_text_file_atomically(path, f.view());
}

void describe_rig(const ActuatorParams& p, std::ostream& out) {
  out << "plant   " << p.bore_m * 1000 << "/" << p.rod_m * 1000 << " mm cylinder, "
      << p.displacement_m3_rad * 2 * std::numbers::pi * 1e6 << " cc/rev pump, accumulator " << p.accumulator_pa / 1e5
      << " bar, oil " << p.temperature_c << " C\n";
}

// One load: its dead-zone, and its characteristic from a P-regulated sine (Fig. 29).
void characterise_load(const PlantConfig& config, double kg, const CharacterisationOptions& options,
                       std::ostream& zones, nlohmann::json& summary, std::ostream& out) {
  ActuatorParams p = config.params;
  p.load_mass_kg = kg;
  const DeadZone dz = plant::measure_dead_zone(p);
  Actuator actuator(p, ActuatorDrift{}, config.noise, config.noise_seed);
  const auto rows = training::run_p_sine(actuator, PRegulator{}, kSine, kRunSeconds);
  const double area = training::hysteresis_area(rows, kSettleSeconds);
  write_csv(options.out_dir / ("characteristic_" + std::to_string(static_cast<int>(kg)) + "kg.csv"), rows,
            kSettleSeconds, 5);
  if (kg == 0.0) write_csv(options.out_dir / "p_sine.csv", rows, 0.0, 5);
  zones << kg << ',' << dz.lower_rad_s << ',' << dz.upper_rad_s << ',' << area << '\n';
  const double rpm = 30.0 / std::numbers::pi;
  out << "load " << std::setw(3) << static_cast<int>(kg) << " kg: at rest for omega in [" << std::setw(6)
      << dz.lower_rad_s << ", " << std::setw(6) << dz.upper_rad_s << "] rad/s ([" << std::setw(6)
      << dz.lower_rad_s * rpm << ", " << std::setw(6) << dz.upper_rad_s * rpm << "] rpm)"
      << (dz.lower_rad_s > 0 ? ", sinks with no flow" : "") << "; v x omega hysteresis " << std::setprecision(4) << area
      << std::setprecision(2) << "\n";
  summary["loads"].push_back({{"load_kg", kg},
                              {"dead_zone_lower_rad_s", dz.lower_rad_s},
                              {"dead_zone_upper_rad_s", dz.upper_rad_s},
                              {"hysteresis_area", area}});
}

// Fig. 30: 60 kg through the drift of the parameter file (enabled here whatever the file says).
void characterise_drift(const PlantConfig& config, const CharacterisationOptions& options, nlohmann::json& summary,
                        std::ostream& out) {
  ActuatorParams heavy = config.params;
  heavy.load_mass_kg = kDriftLoadKg;
  ActuatorDrift drift = config.drift;
  drift.enabled = true;
  Actuator drifting(heavy, drift, config.noise, config.noise_seed);
  const auto drift_rows = training::run_p_sine(drifting, PRegulator{}, kSine, drift.duration_s + kSettleSeconds);
  write_csv(options.out_dir / "drift.csv", drift_rows, 0.0, 5);
  out << "drift   60 kg over " << drift.duration_s << " s: accumulator " << heavy.accumulator_pa / 1e5 << " -> "
      << drift.accumulator_end_pa / 1e5 << " bar, oil " << heavy.temperature_c << " -> " << drift.temperature_end_c
      << " C\n";
  summary["drift"] = {{"duration_s", drift.duration_s},
                      {"accumulator_end_pa", drift.accumulator_end_pa},
                      {"temperature_end_c", drift.temperature_end_c}};
}

}  // namespace

void check_characterisation(const PlantConfig& config, const std::string& where) {
  PlantConfig still = config;
  still.drift.enabled = false;
  for (const double kg : kLoadsKg) {
    ActuatorParams p = config.params;
    p.load_mass_kg = kg;
    check_plant_as_run(p, still, where);
    check_reference_in_stroke(kSine, p, where);
  }
  PlantConfig drifting = config;
  drifting.drift.enabled = true;
  ActuatorParams heavy = config.params;
  heavy.load_mass_kg = kDriftLoadKg;
  check_plant_as_run(heavy, drifting, where);
}

void characterise_plant(const PlantConfig& config, const CharacterisationOptions& options, std::ostream& out) {
  check_characterisation(config, "the characterisation: ");
  std::filesystem::create_directories(options.out_dir);
  nlohmann::json summary;
  out << std::fixed << std::setprecision(2);
  describe_rig(config.params, out);
  std::ostringstream zones;
  zones << "load_kg,lower_rad_s,upper_rad_s,hysteresis_area\n";
  for (const double kg : kLoadsKg) characterise_load(config, kg, options, zones, summary, out);
  write_text_file_atomically(options.out_dir / "dead_zones.csv", zones.view());
  characterise_drift(config, options, summary, out);
  write_text_file_atomically(options.out_dir / "summary.json", summary.dump(2) + "\n");
  const std::filesystem::path& shown = options.shown_dir.empty() ? options.out_dir : options.shown_dir;
  if (options.plots) {
    run_plot_script(options.plot_script, options.out_dir);
    out << "figures " << (shown / "characteristic.png").string() << ", drift.png, p_sine.png\n";
  }
  out << "data    CSV per run (columns: t_s, y_ref_m, y_m, v_m_s, omega_rad_s, omega_ref_rad_s, load_pressure_pa,\n"
      << "        p1_pa, p2_pa, accumulator_pa, temperature_c), dead_zones.csv, summary.json in " << shown.string()
      << "\n";
}

}  // namespace ehlc::io
