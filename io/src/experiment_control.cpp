// kind = "control": the controllers on the runtime against the simulated actuator, one run per
// [[variant]] (read and checked by control_spec.cpp), each with its telemetry, figure and
// metrics, and a comparison figure when there are several.
#include <algorithm>
#include <map>
#include <sstream>

#include "control_spec.h"
#include "ehlc/io/compensation_runtime.h"
#include "ehlc/io/dds_controller.h"
#include "ehlc/io/metrics.h"
#include "ehlc/io/simulated_plant.h"
#include "ehlc/io/telemetry.h"
#include "experiment_detail.h"
#include "progress.h"

namespace ehlc::io::detail {
namespace {

// ---------------------------------------------------------------- the models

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

struct StartingModel {
  fuzzy::RuleBase model;
  std::size_t nulled = 0;  ///< rules nulled at random (null_fraction)
};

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

struct Recording {
  CompensationResult result;
  std::vector<CompensationRecord> records;  ///< one per tick, gaps filled
  std::uint64_t lost = 0;                   ///< records the runtime dropped
  json dds;                                 ///< over DDS: what the link did (null otherwise)
};

// What a run over DDS adds to its metrics: the link's counts and the controller's own latency.
json link_json(const dds::LinkReport& r) {
  const auto us = [](std::uint64_t ns) { return static_cast<double>(ns) / 1e3; };
  const rt::LatencyHistogram& a = r.pump.added_latency;
  const rt::LatencyHistogram& h = r.pump.handoff;
  return {{"states", r.pump.states},
          {"commands", r.pump.commands},
          {"states_skipped", r.states_skipped},
          {"state_ring_overflows", r.state_overflows},
          {"command_ring_overflows", r.command_overflows},
          {"telemetry_written", r.telemetry_written},
          {"ended_early", r.ended_early},
          {"added_latency_us",
           {{"p50", us(a.quantile_ns(0.5))},
            {"p99", us(a.quantile_ns(0.99))},
            {"p999", us(a.quantile_ns(0.999))},
            {"max", us(a.max_ns())}}},
          {"handoff_us", {{"p50", us(h.quantile_ns(0.5))}, {"p99", us(h.quantile_ns(0.99))}, {"max", us(h.max_ns())}}},
          {"phase_us",
           {{"p1", us(r.pump.phase.quantile_ns(0.01))},
            {"p50", us(r.pump.phase.quantile_ns(0.5))},
            {"p99", us(r.pump.phase.quantile_ns(0.99))}}}};
}

// The static dead-zone at each load, measured once.
const plant::DeadZone& dead_zone_at(std::map<double, plant::DeadZone>& measured, const plant::ActuatorParams& p) {
  if (measured.count(p.load_mass_kg) == 0) measured[p.load_mass_kg] = plant::measure_dead_zone(p);
  return measured[p.load_mass_kg];
}

// Where a run's plant is: simulated in this process, or a DDS participant (`ehlc run --dds`).
struct PlantSide {
  const PlantConfig& rig;
  dds::Controller* remote = nullptr;
  const dds::RunInfo* description = nullptr;  ///< with remote
};

// Runs the law on the runtime against a fresh simulated actuator, or the DDS plant, recording
// every tick.
Recording simulate(const ControlRun& run, const control::CompensationLaw& law, const fuzzy::RuleBase& model,
                   const plant::ActuatorParams& params, const PlantSide& plant, const std::string& label, bool progress,
                   std::ostream& out) {
  const ControlSpec& s = run.spec;
  const rt::RuntimeConfig& c = run.runtime;
  ReferenceSetpoints setpoints(s.reference, c.loop.period_ns);
  TelemetryRecorder recorder(c.loop.ticks);
  Progress bar(label, c.loop.ticks, s.seconds, progress && plant.remote == nullptr);
  const auto sink = [&](const CompensationRecord& record) {
    if (recorder.record_from_telemetry(record)) bar.update(recorder.received());
  };
  CompensationResult result = [&] {
    if (plant.remote != nullptr) return plant.remote->run(*plant.description, law, model, c, setpoints, sink, out);
    plant::Actuator actuator(params, plant.rig.drift, plant.rig.noise);
    actuator.reset(s.reference.at(0.0));
    SimulatedPlant sim(actuator, run.period_s());
    return rt::run(sim, setpoints, law, model, c, rt::RecordSink<control::CompensationSample>(sink));
  }();
  bar.finish();
  Recording rec{std::move(result), recorder.take_filled(), recorder.lost(), nullptr};
  if (plant.remote != nullptr) {
    rec.dds = link_json(plant.remote->last_report());
    rec.dds["timing"] = name_of(kTimingNames, plant.remote->timing());
    const json& a = rec.dds["added_latency_us"];
    out << "dds       " << rec.dds["states"].get<std::uint64_t>() << " states, "
        << rec.dds["commands"].get<std::uint64_t>() << " commands; the controller's added latency p50 "
        << a["p50"].get<double>() << " us, p99 " << a["p99"].get<double>() << " us, max " << a["max"].get<double>()
        << " us\n";
  }
  if (rec.lost > 0) {
    out << "warning   " << s.name << ": " << rec.lost << " of " << c.loop.ticks
        << " telemetry samples were dropped (ring overflow); the metrics hold the last sample over each gap\n";
  }
  return rec;
}

RunWindow run_window(const ControlRun& run, const plant::DeadZone& dz) {
  RunWindow w;
  w.period_s = run.period_s();
  w.reference_period_s = run.spec.reference.period_s();
  w.amplitude_m = run.spec.reference.amplitude_m;
  w.learn_from_tick = std::max(run.runtime.schedule.learn_from_tick, run.law.compensate_from_tick);
  w.learning = run.runtime.schedule.learn;
  w.last_periods = run.spec.last_periods;
  w.dead_zone = dz;
  w.command_limit_rad_s = run.law.regulator.limit_rad_s;
  return w;
}

// ---------------------------------------------------------------- a run's files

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
  if (run.runtime.loop.mode == rt::Mode::kLegacy || !run.compensates()) {
    panels.push_back({{"ylabel", "piston speed [mm/s]"}, {"series", {series("v_m_s", "v", 1000.0)}}});
  }
  return {{"title", title},      {"csv", "telemetry.csv"},
          {"png", "figure.png"}, {"x", {{"column", "t_s"}, {"label", "time [s]"}}},
          {"panels", panels},    {"events", events(run)}};
}

std::string figure_title(const ScenarioMeta& meta) {
  return (meta.figures.empty() ? "" : "Fig. " + meta.figures + ": ") + meta.title;
}

void write_run_files(const std::filesystem::path& dir, const std::string& title, const ControlRun& run,
                     const Recording& rec, const plant::DeadZone& dz, const ExperimentOptions& o) {
  std::filesystem::create_directories(dir);
  write_telemetry_csv(dir / "telemetry.csv", rec.records, run.period_s(), run.spec.telemetry_every, dz);
  if (run.runtime.schedule.learn) fuzzy::save_rule_base(rec.result.final_model, dir / "final-model.ehlc");
  write_json(dir / "figure.json", control_figure(title, run, dz));
  plot(o, dir / "figure.json");
}

// ---------------------------------------------------------------- a run's metrics.json

json to_json(const ControlMetrics& m) {
  json j = {{"rms_error_percent", m.rms_percent},
            {"rms_error_last_periods_percent", m.rms_last_percent},
            {"max_error_percent", m.max_percent},
            {"max_error_last_periods_percent", m.max_last_percent},
            {"dead_zone_fraction", m.dead_zone_fraction},
            {"omega_oscillation_rad_s", m.omega_oscillation_rad_s},
            {"saturation_fraction", m.saturation_fraction},
            {"stable", m.stable()},
            {"period_rms_error_percent", m.period_rms_percent}};
  if (m.rms_before_learning_percent > 0) {
    j["rms_error_before_learning_percent"] = m.rms_before_learning_percent;
    j["rms_error_first_period_after_percent"] = m.rms_first_period_after_percent;
  }
  j["time_to_halve_s"] = m.time_to_halve_s ? json(*m.time_to_halve_s) : json(nullptr);
  return j;
}

// What the run was: its controller, reference, timing, load and starting model.
void describe_run(json& j, const ControlRun& run, const StartingModel& start, double load_mass_kg,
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
  if (run.runtime.loop.mode == rt::Mode::kLegacy) {
    j["serial_cycle"] = {{"regulator", name_of(kRegulatorRateNames, s.regulator)},
                         {"extrapolation_gain", s.extrapolation_gain},
                         {"cycle_s", run.period_s() * s.batch}};
  }
  j["load_pressure_input"] = s.load_pressure_input;
  j["runtime"] = name_of(kRuntimeNames, run.runtime.loop.mode);
  j["reference"] = {{"shape", name_of(kShapeNames, s.reference.shape)},
                    {"amplitude_m", s.reference.amplitude_m},
                    {"frequency_hz", s.reference.frequency_hz}};
  j["seconds"] = s.seconds;
  j["compensate_from_s"] = s.compensate_from_s;
  j["learn_from_s"] = s.learn_from_s;
  j["load_mass_kg"] = load_mass_kg;
  j["dead_zone_rad_s"] = {dz.lower_rad_s, dz.upper_rad_s};
  j["model"] = {{"source", name_of(kModelSourceNames, s.model)},
                {"nulled_rules", start.nulled},
                {"null_policy", name_of(kNullPolicyNames, s.null_policy)},
                {"speed_sets", name_of(kSpeedSetsNames, s.speed_sets.value_or(SpeedSets::kDenseNearZero))},
                {"interpolated", s.interpolate.value_or(true)},
                {"cells", start.model.cell_count()}};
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
  if (!rec.dds.is_null()) j["dds"] = rec.dds;
  std::ostringstream hash;
  hash << std::hex << r.command_hash;
  j["command_hash"] = hash.str();
}

// ---------------------------------------------------------------- a run's report

void report_run_line(const ControlRun& run, std::size_t nulled, std::ostream& out) {
  const ControlSpec& s = run.spec;
  out << "run       " << s.name << ": " << describe_controller(s) << ", " << name_of(kShapeNames, s.reference.shape)
      << " " << s.reference.amplitude_m * 1000 << " mm at " << s.reference.frequency_hz << " Hz, " << s.seconds
      << " s, " << name_of(kRuntimeNames, run.runtime.loop.mode) << " runtime"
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

void report_run(const ControlRun& run, const ControlMetrics& m, const Recording& rec, std::size_t nulled,
                std::ostream& out) {
  report_run_line(run, nulled, out);
  const std::size_t steady_periods = std::min<std::size_t>(run.spec.last_periods, m.period_rms_percent.size());
  out << "          error " << m.rms_last_percent << " % RMS over "
      << (steady_periods > 0 ? "the last " + std::to_string(steady_periods) + " periods" : std::string("the run"))
      << " (whole run " << m.rms_percent << " %, max " << m.max_last_percent << " %)";
  report_learning(run, m, out);
  const rt::LoopStats& st = rec.result.stats;
  out << "\n          pump in the dead-zone " << 100.0 * m.dead_zone_fraction << " % of the time, omega oscillation "
      << m.omega_oscillation_rad_s << " rad/s, saturated " << 100.0 * m.saturation_fraction << " %"
      << (m.stable() ? "" : " (UNSTABLE)") << ",\n          " << st.snapshots_applied << " rule-base versions applied, "
      << st.late_snapshots + st.overruns << " deadline misses\n";
}

// ---------------------------------------------------------------- the scenario

// Every run's error and pump speed in one figure.
struct Comparison {
  json error = json::array();
  json omega = json::array();

  void add(const std::string& run) {
    error.push_back({{"column", "e_m"}, {"label", run}, {"scale", 1000.0}, {"csv", run + "/telemetry.csv"}});
    omega.push_back({{"column", "omega_rad_s"}, {"label", run}, {"csv", run + "/telemetry.csv"}});
  }

  void write(const std::string& title, const ExperimentOptions& o) const {
    const json fig = {{"title", title},
                      {"png", "comparison.png"},
                      {"x", {{"column", "t_s"}, {"label", "time [s]"}}},
                      {"panels",
                       {{{"ylabel", "error y_ref - y [mm]"}, {"series", error}},
                        {{"ylabel", "pump speed [rad/s]"}, {"series", omega}}}}};
    write_json(o.out_dir / "comparison.json", fig);
    plot(o, o.out_dir / "comparison.json");
  }
};

// What the runs of a scenario share while they run one after the other.
struct Session {
  const ControlPlan& plan;
  const ScenarioMeta& meta;
  const ExperimentOptions& o;
  Training& stage;
  std::map<double, plant::DeadZone> dead_zones;
  std::uint32_t index = 0;  ///< the next run's place in the session
  std::uint32_t count = 0;  ///< runs in the session
};

// The runs `ehlc run --run` names, in the plan's order; all of them when it names none.
std::vector<const ControlRun*> selected_runs(const ControlPlan& plan, const ExperimentOptions& o,
                                             const std::string& source) {
  std::vector<const ControlRun*> runs;
  for (const std::string& name : o.only_runs) {
    const bool known =
        std::any_of(plan.runs.begin(), plan.runs.end(), [&](const ControlRun& r) { return r.spec.name == name; });
    if (!known) {
      std::string names;
      for (const ControlRun& r : plan.runs) {
        names += names.empty() ? "" : ", ";
        names += r.spec.name;
      }
      std::string what = source;
      what += ": no run named '";
      what += name;
      what += "' (the runs: ";
      what += names;
      what += ")";
      throw ConfigError(what);
    }
  }
  for (const ControlRun& r : plan.runs) {
    if (o.only_runs.empty() || std::find(o.only_runs.begin(), o.only_runs.end(), r.spec.name) != o.only_runs.end()) {
      runs.push_back(&r);
    }
  }
  return runs;
}

// One run: its model, the run itself, its metrics, files and report; returns its metrics.json.
json run_variant(const ControlRun& run, Session& session, std::ostream& out) {
  const ControlSpec& s = run.spec;
  const control::CompensationLaw law(run.law);
  const plant::ActuatorParams params = run_params(session.plan, s);
  const plant::DeadZone dz = dead_zone_at(session.dead_zones, params);
  const StartingModel start = starting_model(run, law, session.stage, session.meta.seed);
  const dds::RunInfo description = describe_for_dds(
      session.plan, run,
      {session.meta.name, session.o.scenario_text, session.o.time_scale, session.index++, session.count});
  const PlantSide plant{session.plan.rig.config, session.o.dds, &description};
  const Recording rec =
      simulate(run, law, start.model, params, plant, session.meta.name + "/" + s.name, session.o.progress, out);
  const ControlMetrics m = compute_metrics(rec.records, run_window(run, dz));
  const std::filesystem::path dir = session.o.out_dir / s.name;
  const bool several = session.plan.runs.size() > 1;
  write_run_files(dir, figure_title(session.meta) + (several ? " [" + s.name + "]" : ""), run, rec, dz, session.o);
  json j = to_json(m);
  describe_run(j, run, start, params.load_mass_kg, dz);
  describe_loop(j, rec);
  write_json(dir / "metrics.json", j);
  report_run(run, m, rec, start.nulled, out);
  return j;
}

}  // namespace

json run_control(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out) {
  const ControlPlan plan = read_control_plan(root, meta, o, out);  // everything checked before anything runs
  const std::vector<const ControlRun*> runs = selected_runs(plan, o, root.source());
  if (o.check_only) return json::object();
  std::filesystem::create_directories(o.out_dir);
  out << std::fixed << std::setprecision(2);
  out << "plant     " << plan.rig.source << ", load " << plan.rig.config.params.load_mass_kg << " kg"
      << (plan.rig.config.drift.enabled ? ", drifting" : "") << "\n";
  Training stage(plan.training, plan.rig.config, o.time_scale);
  train(plan, stage, out);
  Session session{plan, meta, o, stage, {}, 0, static_cast<std::uint32_t>(runs.size())};
  json result = {{"runs", json::array()}};
  Comparison comparison;
  for (const ControlRun* run : runs) {
    result["runs"].push_back(run_variant(*run, session, out));
    comparison.add(run->spec.name);
  }
  if (stage.present()) {
    stage.save(o.out_dir);
    result["training"] = stage.summary();
  }
  if (runs.size() > 1) comparison.write(figure_title(meta), o);
  return result;
}

}  // namespace ehlc::io::detail
