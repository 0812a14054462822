#include "ehlc/io/control_command.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <stdexcept>

#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/compensation_runtime.h"
#include "ehlc/io/simulated_plant.h"

namespace ehlc::io {

void run_control_command(const PlantConfig& plant_config, const ControlOptions& options, std::ostream& out) {
  rt::RuntimeConfig c = options.runtime;
  if (options.realtime_setup) c.threads = rt::ThreadPlacement::two_core();
  const control::CompensationLaw law(options.law);
  const fuzzy::RuleBase initial =
      options.model_path.empty()
          ? fuzzy::RuleBase({fuzzy::Partition::uniform("y_ref", 0.0, 0.25, 15),
                              fuzzy::Partition::uniform("v", -0.05, 0.05, 15), fuzzy::Partition::uniform("y", 0.0, 0.25, 15)},
                             "omega")
          : fuzzy::load_rule_base(options.model_path);
  law.check(initial);
  plant::Actuator actuator(plant_config.params, plant_config.drift, plant_config.noise);
  const control::Reference reference;
  actuator.reset(reference.at(0.0));
  SimulatedPlant plant(actuator, static_cast<double>(c.loop.period_ns) * 1e-9);
  ReferenceSetpoints setpoints(reference, c.loop.period_ns);

  std::ofstream csv;
  if (!options.csv_path.empty()) {
    csv.open(options.csv_path);
    if (!csv) throw std::runtime_error("cannot write " + options.csv_path);
    csv << "tick,y_ref_m,y_m,v_m_s,omega_rad_s,omega_p_rad_s,omega_comp_rad_s,omega_ref_rad_s,null_weight,snapshot\n";
    csv << std::setprecision(9);
  }
  double sum_sq = 0.0;
  std::uint64_t counted = 0;
  const std::uint64_t from = c.loop.ticks / 2;
  const CompensationResult r = rt::run(plant, setpoints, law, initial, c, [&](const CompensationRecord& rec) {
    const control::CompensationSample& s = rec.sample;
    if (rec.tick >= from) {
      sum_sq += (s.y_ref_m - s.y_m) * (s.y_ref_m - s.y_m);
      ++counted;
    }
    if (csv.is_open()) {
      csv << rec.tick << ',' << s.y_ref_m << ',' << s.y_m << ',' << s.v_m_s << ',' << s.omega_rad_s << ','
          << s.omega_p_rad_s << ',' << s.omega_comp_rad_s << ',' << s.omega_ref_rad_s << ',' << s.null_weight << ','
          << rec.model_version << '\n';
    }
  });
  const rt::LoopStats& st = r.stats;
  out << std::fixed << std::setprecision(2);
  out << "mode        " << rt::mode_name(c.loop.mode) << ", " << st.ticks << " ticks of "
      << static_cast<double>(c.loop.period_ns) / 1e3 << " us, batches of " << c.schedule.batch_ticks
      << ", activation lag " << c.schedule.activation_lag_ticks << " ticks\n";
  if (counted > 0) {
    out << "tracking    RMS error over the second half " << 1000.0 * std::sqrt(sum_sq / static_cast<double>(counted))
        << " mm (" << 100.0 * std::sqrt(sum_sq / static_cast<double>(counted)) / reference.amplitude_m
        << " % of the amplitude)\n";
  }
  out << "snapshots   " << r.snapshots_published << " published, " << st.snapshots_applied << " applied, "
      << r.snapshots_rejected << " rejected, " << st.late_snapshots << " late (max " << st.max_snapshot_delay_ticks
      << " ticks), " << r.publish_timeouts << " publish timeouts\n";
  out << "loop        " << st.overruns << " overruns, " << st.sensor_misses << " sensor misses, "
      << st.invalid_frames << " invalid frames, "
      << r.learner_ring_overflows << " learner-ring overflows, " << r.telemetry_ring_overflows
      << " telemetry-ring overflows, " << st.lockstep_waits << " lockstep waits\n";
  if (st.wake_latency.count() > 0) out << "wake-up     " << st.wake_latency.summary_us() << "\n";
  out << "compute     " << st.compute.summary_us() << "\n";
  out << "commands    hash " << std::hex << r.command_hash << std::dec << "\n";
  for (const auto& a : r.realtime.applied) out << "rt          applied: " << a << "\n";
  for (const auto& n : r.realtime.not_applied) out << "rt          NOT applied: " << n << "\n";
}

}  // namespace ehlc::io
