// kind = "control": the controllers on the runtime against the simulated actuator, one run per
// [[variant]] (read and checked by experiments/src/control_plan.cpp), each with its telemetry, figure and
// metrics (made as experiments/run_outputs.h says), and a comparison figure when there are several.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "ehlc/io/base/progress.h"
#include "ehlc/io/base/realtime_report.h"
#include "ehlc/io/experiments/control_plan.h"
#include "ehlc/io/experiments/remote_plant.h"
#include "ehlc/io/experiments/run_outputs.h"
#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/files/checkpoint.h"
#include "ehlc/io/files/metrics.h"
#include "ehlc/io/files/telemetry.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/io/rig/simulated_plant.h"

namespace ehlc::io::detail {
namespace {

// ---------------------------------------------------------------- one run

// Where a run's plant is: simulated in this process, or a DDS participant (`ehlc run --dds`).
struct PlantSide {
  const PlantConfig& rig;
  RemotePlant* remote = nullptr;
  const ControlPlan* plan = nullptr;  ///< with remote
  RunIdentity id;                     ///< with remote
  StopFlag* stop = nullptr;           ///< in process: a signal stops the run in order
};

// Runs the law on the runtime against a fresh simulated actuator, or the DDS plant, recording
// every tick.
Recording simulate(const ControlRun& run, const control::CompensationLaw& law, const fuzzy::RuleBase& model,
                   const PlantSide& plant, const std::string& label, bool progress, CheckpointSaver* saver,
                   std::ostream& out) {
  const ControlSpec& s = run.spec;
  const rt::RuntimeConfig& c = run.runtime;
  TelemetryRecorder recorder(c.loop.ticks);
  Progress bar(label, c.loop.ticks, s.seconds, progress && plant.remote == nullptr);
  const auto sink = [&](const CompensationRecord& record) {
    if (recorder.record_from_telemetry(record)) bar.update(recorder.received());
  };
  CompensationResult result = [&] {
    const rt::SnapshotSink<fuzzy::RuleBase> snapshots = saver != nullptr ? saver->observer() : nullptr;
    if (plant.remote != nullptr) {
      ReferenceSetpoints setpoints(s.reference, c.loop.period_ns);
      return plant.remote->run(*plant.plan, run, plant.id, law, model, setpoints, sink, snapshots, out);
    }
    LocalRig rig(plant.rig, s.reference, c.loop.period_ns);
    rt::AxisControl axis;
    const AttachedAxis attached(plant.stop, axis);
    rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> observers;
    observers.records = sink;
    observers.snapshots = snapshots;
    observers.realtime = [&out](const rt::RealtimeReport& r) {  // before tick 0 (--rt)
      print_realtime_report(r, out);
    };
    return rt::run(rig.plant, rig.setpoints, law, model, c, observers, &axis);
  }();
  bar.finish();
  // Lost: ticks run, not skipped after an overrun, whose record the ring dropped (a run that
  // ended early has no records after its end, and they are not lost).
  const std::uint64_t ran = std::min(result.stats.ticks, c.loop.ticks);
  const std::uint64_t not_sent = (c.loop.ticks - ran) + result.stats.skipped_ticks;
  const std::uint64_t lost = recorder.lost() > not_sent ? recorder.lost() - not_sent : 0;
  Recording rec{std::move(result), recorder.take_filled(), lost, nullptr};
  if (plant.remote != nullptr) rec.dds = plant.remote->report_link(out);
  if (rec.lost > 0) {
    out << "warning   " << s.name << ": " << rec.lost << " of the " << ran
        << " ticks run lost their telemetry sample (ring overflow); the metrics hold the last sample over each gap\n";
  }
  return rec;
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

// --checkpoint and --resume take one run that uses a model (and, to checkpoint, learns).
void check_checkpoint_runs(const std::vector<const ControlRun*>& runs, const ControlPlan& plan,
                           const ExperimentOptions& o) {
  const CheckpointOptions& k = o.checkpoint;
  if (!k.saving() && !k.resuming()) return;
  const std::string flag = k.saving() ? "--checkpoint" : "--resume";
  if (runs.size() != 1) {
    std::string names;
    for (const ControlRun& r : plan.runs) names += (names.empty() ? "" : ", ") + r.spec.name;
    throw ConfigError(flag + " takes one run; choose it with --run (the runs: " + names + ")");
  }
  const ControlRun& run = *runs.front();
  if (!run.compensates()) throw ConfigError(flag + ": run '" + run.spec.name + "' uses no model");
  if (k.saving() && !run.runtime.schedule.learn) {
    throw ConfigError("--checkpoint: run '" + run.spec.name + "' does not learn (nothing to save)");
  }
  if (k.resuming()) (void)load_checkpoint(k.resume);  // a file that is no model: refused before training
}

// The run's starting model, or the checkpoint it resumes from, checked against it.
StartingModel start_of(const ControlRun& run, const control::CompensationLaw& law, Session& session,
                       std::uint64_t& versions_before, std::ostream& out) {
  StartingModel start = starting_model(run, law, session.stage, session.meta.seed);
  versions_before = 0;
  if (!session.o.checkpoint.resuming()) return start;
  const std::filesystem::path& path = session.o.checkpoint.resume;
  ResumedModel resumed = load_checkpoint(path);
  check_resumed_model(resumed.model, start.model, law, path);
  out << "resume    " << run.spec.name << ": " << describe_resume(resumed, path) << "\n";
  if (resumed.info) versions_before = resumed.info->total_version;
  resumed.model.set_null_policy(start.model.null_policy());  // the run's inference, as configured
  return {std::move(resumed.model), 0};
}

// One run: its model, the run itself, its metrics, files and report; returns its metrics.json.
json run_variant(const ControlRun& run, Session& session, std::ostream& out) {
  const ControlSpec& s = run.spec;
  const control::CompensationLaw law(run.law);
  const PlantConfig rig = run_plant(session.plan, s);
  const plant::ActuatorParams& params = rig.params;
  if (!std::isnan(s.load_mass_kg) || !std::isnan(s.accumulator_pa) || !std::isnan(s.oil_temperature_c) || s.drift) {
    out << "plant     " << s.name << ": load " << params.load_mass_kg << " kg, accumulator "
        << params.accumulator_pa * 1e-5 << " bar, oil " << params.temperature_c << " C"
        << (rig.drift.enabled ? ", drifting" : "") << "\n";
  }
  const plant::DeadZone dz = dead_zone_at(session.dead_zones, params);
  std::uint64_t versions_before = 0;
  const StartingModel start = start_of(run, law, session, versions_before, out);
  std::optional<CheckpointSaver> saver;  // before tick 0: the starting model saved, the path proven
  if (session.o.checkpoint.saving()) {
    saver.emplace(session.o.checkpoint, session.meta.name + "/" + s.name, start.model, versions_before,
                  checkpoint_cpu(run.runtime));
  }
  const PlantSide plant{
      rig,
      session.o.remote,
      &session.plan,
      {session.meta.name, session.o.scenario_text, session.o.time_scale, session.index++, session.count},
      session.o.stop};
  const Recording rec = simulate(run, law, start.model, plant, session.meta.name + "/" + s.name, session.o.progress,
                                 saver ? &*saver : nullptr, out);
  if (saver) {
    const CheckpointReport saved = saver->finish();  // the last snapshot saved
    out << "checkpoint " << s.name << ": " << describe(saved, session.o.checkpoint.every_s) << "\n";
    if (session.o.checkpoints != nullptr) session.o.checkpoints->push_back(saved);
  }
  const ControlMetrics m = compute_metrics(rec.records, run_window(run, dz));
  const std::filesystem::path dir = session.o.out_dir / s.name;
  const bool several = session.plan.runs.size() > 1;
  write_run_files(dir, figure_title(session.meta) + (several ? " [" + s.name + "]" : ""), run, rec.records, dz,
                  session.o);
  if (run.runtime.schedule.learn) fuzzy::save_rule_base(rec.result.final_model, dir / "final-model.ehlc");
  json j = run_metrics_json(m, run, start, rig, dz, rec);
  if (session.o.checkpoint.resuming()) {
    j["resumed_from"] = {{"path", session.o.checkpoint.resume.string()}, {"versions_before", versions_before}};
  }
  write_json(dir / "metrics.json", j);
  report_run(run, m, rec, start.nulled, out);
  if (session.o.stops != nullptr) session.o.stops->push_back(rec.result.stop);
  return j;
}

}  // namespace

json run_control(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out) {
  const ControlPlan plan = read_control_plan(root, meta, o, out);  // everything checked before anything runs
  const std::vector<const ControlRun*> runs = selected_runs(plan, o, root.source());
  check_checkpoint_runs(runs, plan, o);
  if (o.check_only) return json::object();
  std::filesystem::create_directories(o.out_dir);
  out << std::fixed << std::setprecision(2);
  out << "plant     " << plan.rig.source << ", load " << plan.rig.config.params.load_mass_kg << " kg"
      << (plan.rig.config.drift.enabled ? ", drifting" : "") << "\n";
  Training stage(plan.training, plan.rig.config, o.time_scale, o.training_records, o.training_key);
  train(plan, stage, out);
  Session session{plan, meta, o, stage, {}, 0, static_cast<std::uint32_t>(runs.size())};
  json result = {{"runs", json::array()}};
  Comparison comparison;
  for (const ControlRun* run : runs) {
    if (o.remote != nullptr) o.remote->await_enable(run->spec.name, out);  // a real plant: each run on its enable
    if (o.stop != nullptr && o.stop->requested()) {
      out << "stopped   (" << o.stop->why() << "): run '" << run->spec.name << "' and those after it not run\n";
      break;
    }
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
