// The recorder's writer thread (run_writer.h): each ended run's scenario read and planned as
// the controller read it, its description checked against it, and its files written by the
// offline run's functions, so that the same records give the same bytes.
#include "run_writer.h"

#include <exception>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "ehlc/io/experiments/control_plan.h"
#include "ehlc/io/experiments/run_outputs.h"
#include "ehlc/io/files/telemetry.h"
#include "ehlc/io/nodes/remote_plant.h"
#include "ehlc/rt/realtime_setup.h"

namespace ehlc::io::dds::recording {

// A description's scenario, read and planned as the controller read it, with its training
// stage: parsed once for the runs of one scenario.
struct Scenario {
  Scenario(const RunInfo& d, std::ostream& out)
      : source("the run description's scenario '" + d.scenario_name + "'"),
        table(ConfigTable::parse(d.scenario_text, source)),
        meta(read_meta(ConfigTable(table, source, ""), std::filesystem::current_path())),
        options(options_for(d)),
        plan(read_plan(ConfigTable(table, source, ""), meta, options)),
        stage(plan.training, plan.rig.config, d.time_scale),
        hash(d.scenario_hash),
        time_scale(d.time_scale),
        timing(d.timing) {
    detail::train(plan, stage, out);
  }

  [[nodiscard]] bool serves(const RunInfo& d) const noexcept {
    return d.scenario_hash == hash && d.time_scale == time_scale && d.timing == timing;
  }

  // What `ehlc run` gives the runs: the description's time scale, real-time pacing on a
  // real-time plant (so that the metrics name the runtime the controller ran).
  static ExperimentOptions options_for(const RunInfo& d) {
    ExperimentOptions o;
    o.time_scale = d.time_scale;
    o.realtime_pacing = d.timing == LinkTiming::kRealtime;
    return o;
  }

  static detail::ControlPlan read_plan(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o) {
    if (meta.kind != ScenarioKind::kControl) {
      throw ConfigError(root.source() + ": not a control scenario (kind = \"control\")");
    }
    (void)root.table("scenario");  // read by read_meta, through another view of the file
    std::ostringstream warnings;   // the controller reported them
    return detail::read_control_plan(root, meta, o, warnings);
  }

  [[nodiscard]] const detail::ControlRun& run(const std::string& name) const {
    for (const detail::ControlRun& r : plan.runs) {
      if (r.spec.name == name) return r;
    }
    throw ConfigError(source + " has no run named '" + name + "'");
  }

  std::string source;
  toml::table table;
  ScenarioMeta meta;
  ExperimentOptions options;
  detail::ControlPlan plan;
  detail::Training stage;
  std::uint64_t hash;
  double time_scale;
  LinkTiming timing;
  std::map<double, plant::DeadZone> dead_zones;
  std::map<std::uint32_t, detail::json> runs;  ///< the metrics of the runs written, by run index
};

namespace {

std::ostringstream report_stream() {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2);  // as the offline run reports
  return s;
}

// The description as the scenario parsed here gives it must be the controller's: otherwise
// the metrics would be of another run (a relative plant file found from another directory).
void check_description(const Scenario& sc, const detail::ControlRun& run, const RunInfo& d) {
  const RunInfo own = describe_for_dds(sc.plan, run, {d.scenario_name, d.scenario_text, d.time_scale, 0, 1});
  std::string diff;
  const auto cmp = [&diff](const char* field, auto a, auto b) {
    if (a != b) diff += std::string(diff.empty() ? "" : ", ") + field;
  };
  cmp("ticks", own.ticks, d.ticks);
  cmp("period_ns", own.period_ns, d.period_ns);
  cmp("parameter_hash", own.parameter_hash, d.parameter_hash);
  cmp("initial_position_m", own.initial_position_m, d.initial_position_m);
  if (!diff.empty()) {
    throw std::runtime_error("run '" + d.run_name + "': the scenario read here gives another " + diff +
                             " than the controller's description (a relative plant file resolves against the "
                             "current directory)");
  }
}

}  // namespace

RunWriter::RunWriter(const RecordOptions& o, std::filesystem::path dir, Log& log)
    : o_(o), dir_(std::move(dir)), log_(log), thread_([this] { loop(); }) {
  (void)rt::name_thread(thread_, "ehlc-writer");
}

RunWriter::~RunWriter() { (void)finish(); }

void RunWriter::push(RecordedRun r) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(r));
  }
  ready_.notify_one();
}

bool RunWriter::finish() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  ready_.notify_one();
  if (thread_.joinable()) thread_.join();
  return !failed_;
}

void RunWriter::loop() {
  for (;;) {
    RecordedRun r;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait(lock, [this] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;
      r = std::move(queue_.front());
      queue_.pop_front();
    }
    std::ostringstream report = report_stream();
    try {
      write(r, report);
    } catch (const std::exception& e) {
      report << "error     run " << r.run_index << (r.info ? " '" + r.info->run_name + "'" : std::string())
             << " not written: " << e.what() << "\n";
      failed_ = true;
    }
    log_.print(report.str());
  }
}

Scenario& RunWriter::scenario_for(const RunInfo& d, std::ostream& out) {
  if (!scenario_ || !scenario_->serves(d)) {
    if (scenario_ && !scenario_->runs.empty()) {
      out << "warning   run '" << d.run_name
          << "' is of another scenario or time scale: " << (o_.out_dir / "metrics.json").string() << " now describes "
          << d.scenario_name << "\n";
    }
    scenario_.reset();
    scenario_ = std::make_unique<Scenario>(d, out);
  }
  return *scenario_;
}

void RunWriter::write(const RecordedRun& r, std::ostream& out) {
  if (!r.info) {
    out << "record    run " << r.run_index << ": no description arrived (the recording began after it); "
        << r.samples.size() << " samples not written\n";
    return;
  }
  const RunInfo& d = *r.info;
  Scenario& sc = scenario_for(d, out);
  const detail::ControlRun& run = sc.run(d.run_name);
  check_description(sc, run, d);
  const std::uint64_t ticks = run.runtime.loop.ticks;
  const control::CompensationLaw law(run.law);
  const PlantConfig rig = detail::run_plant(sc.plan, run.spec);
  const plant::ActuatorParams& params = rig.params;
  const plant::DeadZone dz = detail::dead_zone_at(sc.dead_zones, params);
  const detail::StartingModel start = detail::starting_model(run, law, sc.stage, sc.meta.seed);

  const SampleCounts counts = count_samples(r.samples, ticks);
  TelemetryRecorder recorder(ticks);
  for (const CompensationRecord& s : r.samples) (void)recorder.record_from_telemetry(s);
  const detail::Recording rec{result_of(r, start.model, ticks), recorder.take_filled(), counts.gaps, nullptr};
  const ControlMetrics m = compute_metrics(rec.records, detail::run_window(run, dz));

  const std::filesystem::path dir = dir_ / run.spec.name;
  ExperimentOptions files = sc.options;
  files.plots = o_.plots;
  files.plot_dir = o_.plot_dir;
  const bool several = sc.plan.runs.size() > 1;
  detail::write_run_files(dir, detail::figure_title(sc.meta) + (several ? " [" + run.spec.name + "]" : ""), run,
                          rec.records, dz, files);
  detail::json j = detail::run_metrics_json(m, run, start, rig, dz, rec);
  if (!counts.every_tick()) j["command_hash"] = nullptr;  // not every command is known
  j["recording"] = {{"samples", counts.samples}, {"expected", counts.expected}, {"gaps", counts.gaps},
                    {"skipped", counts.skipped}, {"lost", counts.lost},         {"stride", counts.stride}};
  detail::write_json(dir / "metrics.json", j);
  detail::report_run(run, m, rec, start.nulled, out);
  report_recording(r, counts, j, out);

  sc.runs[d.run_index] = j;
  detail::json scenario = {{"runs", detail::json::array()}};
  for (const auto& [index, metrics] : sc.runs) scenario["runs"].push_back(metrics);
  if (sc.stage.present()) scenario["training"] = sc.stage.summary();
  detail::describe_scenario(scenario, sc.meta, sc.time_scale);
  detail::write_json(dir_ / "metrics.json", scenario);
  out << "output    " << (o_.out_dir / run.spec.name).string() << "/: telemetry.csv, metrics.json, figure.json"
      << (o_.plots ? ", figure.png" : "") << "\n";
}

void RunWriter::report_recording(const RecordedRun& r, const SampleCounts& c, const detail::json& j,
                                 std::ostream& out) {
  out << "recording " << c.samples << " of " << c.expected << " samples (every " << c.stride
      << (c.stride == 1 ? " tick" : " ticks") << "), " << c.gaps << " gaps (" << c.skipped
      << " skipped by the controller after overruns, " << c.lost << " lost)"
      << (r.stopped ? "" : "; no stop event: cut short") << "\n";
  if (c.every_tick()) {
    out << "          command hash " << j["command_hash"].get<std::string>() << " (every tick received)\n";
  } else {
    out << "          no command hash: not every tick was received (\"command_hash\": null)\n";
  }
}

}  // namespace ehlc::io::dds::recording
