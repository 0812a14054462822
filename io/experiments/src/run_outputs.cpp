// What a control run's files are made of (experiments/run_outputs.h).
#include "ehlc/io/experiments/run_outputs.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/telemetry.h"

namespace ehlc::io::detail {
namespace {

fuzzy::RuleBase empty_like(const fuzzy::RuleBase& model) {
  return fuzzy::RuleBase(model.inputs(), model.output_name(), model.null_policy());
}

// A model with no rules and the compensator's number of inputs, for runs that never use one.
fuzzy::RuleBase placeholder(const control::CompensationLaw& law) {
  std::vector<fuzzy::Partition> inputs;
  for (std::size_t j = 0; j < law.input_count(); ++j) {
    inputs.push_back(fuzzy::Partition::uniform("x" + std::to_string(j), 0.0, 1.0, 2));
  }
  return fuzzy::RuleBase(std::move(inputs), "u");
}

// metrics.json's "reference": the paper's waves as they always were, the others with their keys.
json reference_json(const control::Reference& r) {
  json j = {{"shape", name_of(kShapeNames, r.shape)}};
  if (r.is_move()) {
    j.update({{"centre_m", r.centre_m},
              {"target_m", r.target_m},
              {"frequency_hz", r.frequency_hz},
              {"max_velocity_m_s", r.limits.velocity_m_s},
              {"max_acceleration_m_s2", r.limits.acceleration_m_s2},
              {"max_jerk_m_s3", r.limits.jerk_m_s3},
              {"move_s", r.move_plan().duration_s()}});
  } else if (r.shape == control::Reference::Shape::kMultiSine) {
    j.update({{"centre_m", r.centre_m},
              {"amplitudes_m", std::vector<double>(r.amplitudes_m.begin(), r.amplitudes_m.begin() + r.sines)},
              {"frequencies_hz", std::vector<double>(r.frequencies_hz.begin(), r.frequencies_hz.begin() + r.sines)}});
  } else if (r.shape == control::Reference::Shape::kProfile) {
    j.update({{"points", r.profile != nullptr ? r.profile->points : 0},
              {"duration_s", r.period_s()},
              {"lowest_m", r.lowest_m()},
              {"highest_m", r.highest_m()},
              {"repeat", r.repeat}});
  } else if (r.shape == control::Reference::Shape::kChirp) {
    j.update({{"centre_m", r.centre_m},
              {"amplitude_m", r.amplitude_m},
              {"start_frequency_hz", r.frequency_hz},
              {"end_frequency_hz", r.end_frequency_hz},
              {"sweep_s", r.sweep_s}});
  } else {
    j.update({{"amplitude_m", r.amplitude_m}, {"frequency_hz", r.frequency_hz}});
  }
  return j;
}

// The summary's words for the reference.
std::string describe_reference(const control::Reference& r) {
  std::ostringstream s;
  s << name_of(kShapeNames, r.shape) << " ";
  if (r.is_move()) {
    s << r.centre_m * 1000 << " to " << r.target_m * 1000 << " mm and back every " << r.period_s() << " s ("
      << r.move_plan().duration_s() << " s a move)";
  } else if (r.shape == control::Reference::Shape::kMultiSine) {
    s << r.sines << " sines, " << r.scale_m() * 1000 << " mm in all, the slowest at " << 1.0 / r.period_s() << " Hz";
  } else if (r.shape == control::Reference::Shape::kProfile) {
    s << (r.profile != nullptr ? r.profile->points : 0) << " points over " << r.period_s() << " s"
      << (r.repeat ? ", repeated" : "");
  } else if (r.shape == control::Reference::Shape::kChirp) {
    s << r.amplitude_m * 1000 << " mm from " << r.frequency_hz << " to " << r.end_frequency_hz << " Hz over "
      << r.sweep_s << " s";
  } else {
    s << r.amplitude_m * 1000 << " mm at " << r.frequency_hz << " Hz";
  }
  return s.str();
}

json events(const ControlRun& run) {
  json e = json::array();
  if (run.compensates() && run.spec.compensate_from_s > 0) {
    e.push_back({{"x", run.spec.compensate_from_s}, {"label", "compensation on"}});
  }
  if (run.runtime.schedule.learn && run.spec.learn_from_s > 0) {
    e.push_back({{"x", run.spec.learn_from_s}, {"label", "learning on"}});
  }
  return e;
}

// The figure spec of a run (io/plots/experiment_figure.py): position, error, pump speed, and
// the piston speed where the loop may ring (the serial cycle, the P regulator alone).
json control_figure(const std::string& title, const ControlRun& run, const plant::DeadZone& dz) {
  const control::Topology controller = run.spec.controller;
  json panels = json::array();
  json pos = {{"ylabel", "position [mm]"},
              {"series", {series("y_ref_m", "y_ref", 1000.0, "dashed"), series("y_m", "y", 1000.0)}}};
  if (controller == control::Topology::kDirect)
    pos["series"].push_back(series("y_cmd_m", "y*_ref (g*)", 1000.0, "dotted"));
  panels.push_back(pos);
  panels.push_back({{"ylabel", "error y_ref - y [mm]"},
                    {"series", {series("e_m", "error", 1000.0)}},
                    {"shade", {{"column", "in_dead_zone"}, {"label", "pump in the dead-zone"}}}});
  json omega = {{"ylabel", "pump speed [rad/s]"},
                {"series", {series("omega_rad_s", "omega"), series("omega_ref_rad_s", "omega_ref", 1.0, "dotted")}},
                {"band", {{"low", dz.lower_rad_s}, {"high", dz.upper_rad_s}, {"label", "dead-zone"}}}};
  if (controller == control::Topology::kIndirect) {
    omega["series"].push_back(series("omega_comp_rad_s", "omega_comp", 1.0, "dashed"));
  }
  panels.push_back(omega);
  if (run.runtime.loop.mode == rt::Mode::kSerialCycle || !run.compensates()) {
    panels.push_back({{"ylabel", "piston speed [mm/s]"}, {"series", {series("v_m_s", "v", 1000.0)}}});
  }
  return {{"title", title},      {"csv", "telemetry.csv"},
          {"png", "figure.png"}, {"x", {{"column", "t_s"}, {"label", "time [s]"}}},
          {"panels", panels},    {"events", events(run)}};
}

json to_json(const ControlMetrics& m) {
  json j = {{"rms_error_percent", m.rms_percent},
            {"rms_error_last_periods_percent", m.rms_last_percent},
            {"max_error_percent", m.max_percent},
            {"max_error_last_periods_percent", m.max_last_percent},
            {"dead_zone_fraction", m.dead_zone_fraction},
            {"omega_oscillation_rad_s", m.omega_oscillation_rad_s},
            {"saturation_fraction", m.saturation_fraction},
            {"rms_error_saturated_percent", m.rms_saturated_percent},
            {"rms_error_unsaturated_percent", m.rms_unsaturated_percent},
            {"error_growth", m.error_growth},
            {"command_reversals", m.command_reversals},
            {"reference_reversals", m.reference_reversals},
            {"saturated", m.saturated()},
            {"unstable", m.unstable()},
            {"period_rms_error_percent", m.period_rms_percent}};
  if (m.rms_before_learning_percent > 0) {
    j["rms_error_before_learning_percent"] = m.rms_before_learning_percent;
    j["rms_error_first_period_after_percent"] = m.rms_first_period_after_percent;
  }
  j["time_to_halve_s"] = m.time_to_halve_s ? json(*m.time_to_halve_s) : json(nullptr);
  j["rms_error_settled_percent"] = m.rms_settled_percent ? json(*m.rms_settled_percent) : json(nullptr);
  if (m.speed_loop) {
    j["speed_loop"] = {{"compensation_rad_s_per_m_s", m.speed_loop->compensation_rad_s_per_m_s},
                       {"plant_m_s_per_rad_s", m.speed_loop->plant_m_s_per_rad_s},
                       {"gain", m.speed_loop->gain}};
  }
  return j;
}

// What the run was: its controller, reference, timing, load and starting model.
void describe_run(json& j, const ControlRun& run, const StartingModel& start, const PlantConfig& rig,
                  const plant::DeadZone& dz) {
  const ControlSpec& s = run.spec;
  j["name"] = s.name;
  j["label"] = s.label;
  j["target"] = s.target == Target::kNone ? json(nullptr) : json(name_of(kTargetNames, s.target));
  j["figure"] = s.figure.empty() ? json(nullptr) : json(s.figure);
  j["profile"] = name_of(kProfileNames, s.profile);
  j["controller"] = name_of(kControllerNames, s.controller);
  j["learning"] = name_of(kLearningNames, run.runtime.schedule.learn ? s.learning : Learning::kOff);
  j["conflict"] = name_of(kConflictNames, s.conflict);
  j["samples"] = name_of(kSampleRateNames, s.samples);
  if (run.runtime.loop.mode == rt::Mode::kSerialCycle) {
    j["serial_cycle"] = {{"regulator", name_of(kRegulatorRateNames, s.regulator)},
                         {"extrapolation_gain", s.extrapolation_gain},
                         {"cycle_s", run.period_s() * s.batch}};
  }
  j["load_pressure_input"] = s.load_pressure_input;
  j["anticipation"] = name_of(kAnticipationNames, s.anticipation.value_or(control::Anticipation::kNone));
  j["anticipation_lead_s"] = s.anticipation_lead_s.value_or(0.0);
  j["kp_rad_s_per_m"] = run.law.regulator.gain_rad_s_per_m;
  if (run.compensates()) j["training_kp_rad_s_per_m"] = s.training_kp_rad_s_per_m;
  j["runtime"] = name_of(kRuntimeNames, run.runtime.loop.mode);
  j["reference"] = reference_json(s.reference);
  j["seconds"] = s.seconds;
  j["compensate_from_s"] = s.compensate_from_s;
  j["learn_from_s"] = s.learn_from_s;
  j["load_mass_kg"] = rig.params.load_mass_kg;
  j["accumulator_pa"] = rig.params.accumulator_pa;  // the run's plant at its start
  j["oil_temperature_c"] = rig.params.temperature_c;
  j["drift"] = rig.drift.enabled;
  j["sensor_seed"] = rig.noise_seed;
  j["dead_zone_rad_s"] = {dz.lower_rad_s, dz.upper_rad_s};
  j["model"] = {{"source", name_of(kModelSourceNames, s.model)},
                {"nulled_rules", start.nulled},
                {"null_policy", name_of(kNullPolicyNames, s.null_policy)},
                {"speed_sets", name_of(kSpeedSetsNames, s.speed_sets.value_or(SpeedSets::kDenseNearZero))},
                {"interpolated", s.interpolate.value_or(true)},
                {"cells", start.model.cell_count()}};
}

json stop_json(const CompensationResult& r) {
  const rt::StopReport& stop = r.stop;
  json j = {{"final_state", rt::axis_state_name(stop.final_state)},
            {"cause", rt::stop_cause_name(stop.cause)},
            {"stop_tick", stop.stop_tick},
            {"hold_tick", stop.hold_tick},
            {"brake_tick", stop.brake_tick},
            {"last_tick", stop.last_tick},
            {"ticks_after_the_run", stop.tail_ticks},
            {"skipped_ticks", stop.skipped_ticks},
            {"frames_refused", stop.frames_refused},
            {"setpoints_refused", stop.setpoints_refused},
            {"commands_limited", stop.commands_limited},
            {"learner_degraded", stop.learner_degraded}};
  if (!r.learner_error.empty()) j["learner_error"] = r.learner_error;
  if (!r.telemetry_error.empty()) j["telemetry_error"] = r.telemetry_error;
  return j;
}

// What the runtime did: snapshots, deadline misses, lost telemetry, the command stream's hash.
void describe_loop(json& j, const Recording& rec) {
  const CompensationResult& r = rec.result;
  const rt::LoopStats& st = r.stats;
  j["snapshots"] = {{"published", r.snapshots_published},
                    {"applied", st.snapshots_applied},
                    {"rejected", r.snapshots_rejected},
                    {"late", st.late_snapshots},
                    {"publish_timeouts", r.publish_timeouts}};
  j["deadline_misses"] = st.late_snapshots + st.overruns;
  j["overruns"] = st.overruns;
  j["sensor_misses"] = st.sensor_misses;
  j["telemetry_samples_lost"] = rec.lost;
  // How the axis stopped, where it was not the run's end as planned (a recording of the run
  // over DDS knows only that: it gives the same file).
  if (r.stop.cause != rt::StopCause::kDone || r.stop.learner_degraded || !r.telemetry_error.empty()) {
    j["stop"] = stop_json(r);
  }
  if (!rec.dds.is_null()) j["dds"] = rec.dds;
  std::ostringstream hash;
  hash << std::hex << r.command_hash;
  j["command_hash"] = hash.str();
}

void report_run_line(const ControlRun& run, std::size_t nulled, std::ostream& out) {
  const ControlSpec& s = run.spec;
  out << "run       " << s.name << ": " << describe_controller(s) << ", " << describe_reference(s.reference) << ", "
      << s.seconds << " s, " << name_of(kRuntimeNames, run.runtime.loop.mode) << " runtime"
      << (nulled > 0 ? ", " + std::to_string(nulled) + " rules nulled" : std::string()) << "\n";
}

// How learning went: the error before it started and how soon it halved.
void report_learning(const ControlRun& run, const ControlMetrics& m, std::ostream& out) {
  const rt::LearningSchedule& schedule = run.runtime.schedule;
  if (!schedule.learn) return;
  if (m.rms_before_learning_percent > 0) {
    const std::uint64_t comp_from = run.law.compensate_from_tick;
    const bool together = comp_from >= schedule.learn_from_tick && comp_from > 0;
    const std::string start = together ? "compensation and learning" : "learning";
    std::ostringstream halve;
    halve << std::fixed << std::setprecision(1);
    if (m.time_to_halve_s)
      halve << "halved " << *m.time_to_halve_s << " s after " << start << " started";
    else
      halve << "never halved";
    out << "; " << m.rms_before_learning_percent << " % in the period before " << start << ", " << halve.str();
  } else {
    out << "; learning from "
        << (schedule.learn_from_tick == 0 ? std::string("the start") : fmt(run.spec.learn_from_s) + " s");
  }
}

}  // namespace

// ---------------------------------------------------------------- the models

// The compensator's starting model: trained, emptied or partly nulled as the run says (the P
// regulator alone gets an empty placeholder).
StartingModel starting_model(const ControlRun& run, const control::CompensationLaw& law, Training& stage,
                             std::uint64_t seed) {
  const ControlSpec& s = run.spec;
  StartingModel start{run.compensates() ? stage.model(model_kind(s), model_build(s)) : placeholder(law), 0};
  if (s.model == ModelSource::kEmpty) start.model = empty_like(start.model);
  if (s.null_fraction > 0) start.nulled = fuzzy::perturb_to_null(start.model, s.null_fraction, seed);
  start.model.set_null_policy(s.null_policy);
  law.check(start.model);
  return start;
}

// The training stage first, once for every run that compensates.
void train(const ControlPlan& plan, Training& stage, std::ostream& out) {
  for (const ControlRun& run : plan.runs) {
    if (run.compensates()) (void)stage.model(model_kind(run.spec), model_build(run.spec));
  }
  if (stage.present()) stage.describe(out);
}

// ---------------------------------------------------------------- one run

// The static dead-zone at each load, measured once.
const plant::DeadZone& dead_zone_at(std::map<double, plant::DeadZone>& measured, const plant::ActuatorParams& p) {
  if (measured.count(p.load_mass_kg) == 0) measured[p.load_mass_kg] = plant::measure_dead_zone(p);
  return measured[p.load_mass_kg];
}

RunWindow run_window(const ControlRun& run, const plant::DeadZone& dz) {
  RunWindow w;
  w.period_s = run.period_s();
  w.reference_period_s = run.spec.reference.period_s();
  w.amplitude_m = run.spec.reference.scale_m();  // the amplitude, a move's length, a multi-sine's peak
  w.learn_from_tick = std::max(run.runtime.schedule.learn_from_tick, run.law.compensate_from_tick);
  w.learning = run.runtime.schedule.learn;
  w.last_periods = run.spec.last_periods;
  w.dead_zone = dz;
  w.command_limit_rad_s = run.law.regulator.limit_rad_s;
  w.settle_s = run.spec.settle_s;
  w.speed_loop = run.compensates() && run.law.topology == control::Topology::kIndirect &&
                 run.law.anticipation == control::Anticipation::kNone;
  return w;
}

// ---------------------------------------------------------------- a run's files

std::string figure_title(const ScenarioMeta& meta) {
  return (meta.figures.empty() ? "" : "Fig. " + meta.figures + ": ") + meta.title;
}

void write_run_files(const std::filesystem::path& dir, const std::string& title, const ControlRun& run,
                     const std::vector<CompensationRecord>& records, const plant::DeadZone& dz,
                     const ExperimentOptions& o) {
  std::filesystem::create_directories(dir);
  write_telemetry_csv(dir / "telemetry.csv", records, run.period_s(), run.spec.telemetry_every, dz);
  write_json(dir / "figure.json", control_figure(title, run, dz));
  plot(o, dir / "figure.json");
}

json run_metrics_json(const ControlMetrics& m, const ControlRun& run, const StartingModel& start,
                      const PlantConfig& rig, const plant::DeadZone& dz, const Recording& rec) {
  json j = to_json(m);
  describe_run(j, run, start, rig, dz);
  describe_loop(j, rec);
  return j;
}

void report_run(const ControlRun& run, const ControlMetrics& m, const Recording& rec, std::size_t nulled,
                std::ostream& out) {
  report_run_line(run, nulled, out);
  const std::size_t steady_periods = std::min<std::size_t>(run.spec.last_periods, m.period_rms_percent.size());
  out << "          error " << m.rms_last_percent << " % RMS over "
      << (steady_periods > 0 ? "the last " + std::to_string(steady_periods) + " periods" : std::string("the run"))
      << " (whole run " << m.rms_percent << " %, max " << m.max_last_percent << " %)";
  if (m.rms_settled_percent) {
    out << ",\n          settled " << *m.rms_settled_percent << " % RMS (" << run.spec.settle_s
        << " s after each move's start left out)";
  }
  report_learning(run, m, out);
  const rt::LoopStats& st = rec.result.stats;
  out << "\n          pump in the dead-zone " << 100.0 * m.dead_zone_fraction << " % of the time, omega oscillation "
      << m.omega_oscillation_rad_s << " rad/s, saturated " << 100.0 * m.saturation_fraction << " %";
  if (m.saturation_fraction > 0.0) out << " (error there " << m.rms_saturated_percent << " % RMS)";
  out << (m.saturated() ? " (AT CAPACITY)" : "") << ",\n          command reversals " << m.command_reversals
      << " against the reference's " << m.reference_reversals << ", error envelope x" << m.error_growth
      << (m.unstable() ? " (UNSTABLE)" : "") << ",\n          " << st.snapshots_applied
      << " rule-base versions applied, " << st.late_snapshots + st.overruns << " deadline misses\n";
  // The stop, where it was not the run's end (done) as planned.
  const rt::StopReport& stop = rec.result.stop;
  if (stop.cause != rt::StopCause::kDone || stop.learner_degraded) {
    out << "          stop: " << describe(stop, run.period_s()) << "\n";
    for (const rt::AxisEvent& e : rec.result.events) {
      if (e.kind == rt::AxisEvent::Kind::kTrip || e.kind == rt::AxisEvent::Kind::kLearnerDegraded) {
        out << "          " << describe(e, run.period_s()) << "\n";
      }
    }
  }
}

}  // namespace ehlc::io::detail
