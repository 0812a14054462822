// `ehlc record` (nodes/recorder.h): the DDS loop on the main thread, which only takes samples and
// sorts them into runs; a writer thread that turns each ended run into its files, so that a
// slow training stage or figure never holds up the taking (the telemetry reader keeps 1000).
#include "ehlc/io/nodes/recorder.h"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <iomanip>
#include <memory>
#include <mutex>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "ehlc/io/base/output_dir.h"
#include "ehlc/io/experiments/control_plan.h"
#include "ehlc/io/experiments/run_outputs.h"
#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/files/telemetry.h"
#include "ehlc/io/nodes/remote_plant.h"
#include "ehlc/rt/command_hash.h"

namespace ehlc::io::dds {

// ---- the parts of a recording

CompensationRecord to_record(const ehlc_ControllerTelemetry& t) noexcept {
  CompensationRecord r;
  r.tick = t.tick;
  r.model_version = t.model_version;
  r.command.omega_ref_rad_s = t.command_rad_s;
  r.command.mode = static_cast<control::CommandMode>(t.command_mode);
  r.state = static_cast<rt::AxisState>(t.axis_state);
  r.skipped_before = t.skipped_before;
  control::CompensationSample& s = r.sample;
  s.y_ref_m = t.reference_m;
  s.y_cmd_m = t.position_command_m;
  s.y_m = t.position_m;
  s.v_m_s = t.velocity_m_s;
  s.omega_rad_s = t.motor_speed_rad_s;
  s.load_pressure_pa = t.load_pressure_pa;
  s.omega_p_rad_s = t.regulator_rad_s;
  s.omega_comp_rad_s = t.compensation_rad_s;
  s.omega_ref_rad_s = t.command_rad_s;
  s.null_weight = t.null_weight;
  s.v_asked_m_s = t.asked_velocity_m_s;
  return r;
}

SampleCounts count_samples(const std::vector<CompensationRecord>& samples, std::uint64_t ticks) {
  std::vector<std::uint8_t> seen(ticks, 0);
  SampleCounts c;
  std::optional<std::uint64_t> stride;
  std::optional<std::uint64_t> previous;  // the last distinct tick, in tick order
  for (const CompensationRecord& r : samples) {
    if (r.tick >= ticks || seen[r.tick] != 0) continue;
    seen[r.tick] = 1;
    ++c.samples;
  }
  for (std::uint64_t t = 0; t < ticks; ++t) {
    if (seen[t] == 0) continue;
    if (previous && (!stride || t - *previous < *stride)) stride = t - *previous;
    previous = t;
  }
  c.stride = stride.value_or(1);
  c.expected = (ticks + c.stride - 1) / c.stride;
  c.gaps = c.expected > c.samples ? c.expected - c.samples : 0;
  // Gaps before a sample that says ticks were skipped since the one before it: each skipped
  // tick explains at most one missing sample (the skips need not be in one run: ticks 20 and 30
  // skipped apart, with every 10th tick published, are two samples missing and two ticks).
  std::vector<std::uint64_t> skipped_before(ticks, 0);
  for (const CompensationRecord& r : samples) {
    if (r.tick < ticks) skipped_before[r.tick] = r.skipped_before;
  }
  previous.reset();
  for (std::uint64_t t = 0; t < ticks; ++t) {
    if (seen[t] == 0) continue;
    const std::uint64_t from = previous ? *previous : 0;
    const std::uint64_t missing = t > from ? (t - from - 1) / c.stride : 0;
    const std::uint64_t covered = skipped_before[t];
    c.skipped += missing < covered ? missing : covered;
    previous = t;
  }
  if (c.skipped > c.gaps) c.skipped = c.gaps;
  c.lost = c.gaps - c.skipped;
  return c;
}

CompensationResult result_of(const RecordedRun& r, const fuzzy::RuleBase& initial, std::uint64_t ticks) {
  CompensationResult result(initial);
  std::vector<CompensationRecord> by_tick(ticks);
  std::vector<std::uint8_t> seen(ticks, 0);
  for (const CompensationRecord& s : r.samples) {
    if (s.tick < ticks) {
      by_tick[s.tick] = s;
      seen[s.tick] = 1;
    }
  }
  if (std::all_of(seen.begin(), seen.end(), [](std::uint8_t b) { return b != 0; })) {
    // Every tick came, the last one running: the run went to its end (the stop after it is the
    // controller's business; its events tell it).
    if (ticks > 0 && by_tick.back().state == rt::AxisState::kRunning) result.stop.cause = rt::StopCause::kDone;
    rt::CommandHash hash;
    for (const CompensationRecord& s : by_tick) hash.add(s.command.omega_ref_rad_s);
    result.command_hash = hash.value();
  }
  std::uint64_t version = 0;  // the initial model's
  for (const ehlc_RuleBaseInfo& b : r.rule_bases) {
    ++result.snapshots_published;
    if (b.activation_tick < ticks) ++result.stats.snapshots_applied;
    if (b.version == version) ++result.snapshots_rejected;  // a refused batch republishes the last version
    version = b.version;
  }
  if (r.statistics) {
    result.stats.late_snapshots = r.statistics->late_snapshots;
    result.stats.overruns = r.statistics->overruns;
    result.stats.sensor_misses = r.statistics->sensor_misses;
  }
  result.stats.ticks = ticks;
  return result;
}

// ---- sorting the samples into runs

void RunRouter::on_description(const RunInfo& d) { descriptions_[d.run_index] = d; }

const RunInfo* RunRouter::description(std::uint32_t run_index) const {
  const auto it = descriptions_.find(run_index);
  return it != descriptions_.end() ? &it->second : nullptr;
}

RunRouter::Held* RunRouter::find(std::uint64_t serial) {
  for (Held& h : runs_) {
    if (h.serial == serial) return &h;
  }
  return nullptr;
}

RunRouter::Held* RunRouter::after(std::uint64_t serial) {
  for (Held& h : runs_) {
    if (h.serial > serial) return &h;
  }
  return nullptr;
}

// A sample of tick `tick`: to the stream's run, or the next run's once the tick has gone back.
template <typename T, typename Add>
void RunRouter::route(Stream<T>& s, std::uint64_t tick, const T& sample, Add add) {
  if (s.last_tick && tick <= *s.last_tick) {
    Held* next = s.target ? after(*s.target) : nullptr;
    if (next != nullptr) {
      s.target = next->serial;
    } else {
      s.target.reset();  // the next run has not started yet: keep its samples until it does
      s.early.clear();   // (those kept so far were of a run never started here)
    }
  }
  s.last_tick = tick;
  Held* h = s.target ? find(*s.target) : nullptr;
  if (h != nullptr) {
    add(h->run, sample);
  } else {
    s.early.push_back(sample);
  }
}

// A run starts: it takes the streams no run has, and those whose run stopped without a sample
// of theirs (a stop event replayed to a recorder that joined after that run).
template <typename T, typename Add, typename Count>
void RunRouter::on_start(Stream<T>& s, Held& started, Add add, Count count) {
  if (s.target) {
    const Held* h = find(*s.target);
    if (h != nullptr && !(h->stop_at && count(h->run) == 0)) return;
    s.last_tick.reset();
  }
  s.target = started.serial;
  for (const T& sample : s.early) add(started.run, sample);
  s.early.clear();
}

// A run has been taken: its streams pass to the next run, their ticks begun afresh.
template <typename T>
void RunRouter::on_taken(Stream<T>& s, std::uint64_t serial) {
  if (!s.target || *s.target != serial) return;
  const Held* next = after(serial);
  if (next != nullptr) {
    s.target = next->serial;
  } else {
    s.target.reset();
  }
  s.last_tick.reset();
}

namespace {

void add_sample(RecordedRun& r, const CompensationRecord& s) { r.samples.push_back(s); }
void add_rule_base(RecordedRun& r, const ehlc_RuleBaseInfo& b) { r.rule_bases.push_back(b); }
void add_statistics(RecordedRun& r, const ehlc_LoopStatistics& s) { r.statistics = s; }
std::size_t samples_of(const RecordedRun& r) { return r.samples.size(); }
std::size_t rule_bases_of(const RecordedRun& r) { return r.rule_bases.size(); }
std::size_t statistics_of(const RecordedRun& r) { return r.statistics ? 1 : 0; }

}  // namespace

void RunRouter::on_event(ehlc_EventKind kind, std::uint32_t run_index, Clock::time_point now) {
  if (kind == ehlc_EVENT_START) {
    for (Held& h : runs_) {
      if (!h.stop_at) h.stop_at = now;  // the controller started another run: this one is over
    }
    Held h;
    h.run.run_index = run_index;
    if (const RunInfo* d = description(run_index)) h.run.info = *d;
    h.serial = next_serial_++;
    runs_.push_back(std::move(h));
    Held& started = runs_.back();
    on_start(telemetry_, started, add_sample, samples_of);
    on_start(rule_bases_, started, add_rule_base, rule_bases_of);
    on_start(statistics_, started, add_statistics, statistics_of);
  } else if (kind == ehlc_EVENT_STOP) {
    for (Held& h : runs_) {
      if (h.run.run_index == run_index && !h.stop_at) {
        h.stop_at = now;
        h.run.stopped = true;
      }
    }
  }
}

void RunRouter::on_telemetry(const ehlc_ControllerTelemetry& t) { route(telemetry_, t.tick, to_record(t), add_sample); }

void RunRouter::on_rule_base(const ehlc_RuleBaseInfo& r) { route(rule_bases_, r.activation_tick, r, add_rule_base); }

void RunRouter::on_statistics(const ehlc_LoopStatistics& s) { route(statistics_, s.ticks, s, add_statistics); }

std::vector<RecordedRun> RunRouter::take_if(bool all, Clock::time_point now) {
  std::vector<RecordedRun> taken;
  for (auto it = runs_.begin(); it != runs_.end();) {
    if (!all && !(it->stop_at && now - *it->stop_at >= drain_)) {
      ++it;
      continue;
    }
    if (!it->run.info) {
      if (const RunInfo* d = description(it->run.run_index)) it->run.info = *d;
    }
    const std::uint64_t serial = it->serial;
    taken.push_back(std::move(it->run));
    it = runs_.erase(it);
    on_taken(telemetry_, serial);
    on_taken(rule_bases_, serial);
    on_taken(statistics_, serial);
  }
  return taken;
}

std::vector<RecordedRun> RunRouter::take_ended(Clock::time_point now) { return take_if(false, now); }
std::vector<RecordedRun> RunRouter::take_all() { return take_if(true, Clock::now()); }

namespace {

// ---- the files of a run

// The lines of one thread's report, printed whole: the DDS loop and the writer both report.
class Log {
 public:
  explicit Log(std::ostream& out) : out_(out) {}
  void print(const std::string& text) {
    const std::lock_guard<std::mutex> lock(mutex_);
    out_ << text << std::flush;
  }

 private:
  std::ostream& out_;
  std::mutex mutex_;
};

std::ostringstream report_stream() {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2);  // as the offline run reports
  return s;
}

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

// Turns the ended runs into their files, one after the other, on a thread of its own.
class RunWriter {
 public:
  /// Writes into `dir`, the staging directory of o.out_dir (output_dir.h); messages name o.out_dir.
  RunWriter(const RecordOptions& o, std::filesystem::path dir, Log& log)
      : o_(o), dir_(std::move(dir)), log_(log), thread_([this] { loop(); }) {}
  RunWriter(const RunWriter&) = delete;
  RunWriter& operator=(const RunWriter&) = delete;
  ~RunWriter() { (void)finish(); }

  void push(RecordedRun r) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(r));
    }
    ready_.notify_one();
  }

  /// Writes what is queued and ends the thread; false when a run could not be written.
  bool finish() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      closing_ = true;
    }
    ready_.notify_one();
    if (thread_.joinable()) thread_.join();
    return !failed_;
  }

 private:
  void loop() {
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

  Scenario& scenario_for(const RunInfo& d, std::ostream& out) {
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

  void write(const RecordedRun& r, std::ostream& out) {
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

  static void report_recording(const RecordedRun& r, const SampleCounts& c, const detail::json& j, std::ostream& out) {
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

  const RecordOptions& o_;
  const std::filesystem::path dir_;
  Log& log_;
  std::unique_ptr<Scenario> scenario_;  // the writer thread's
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<RecordedRun> queue_;
  bool closing_ = false;
  bool failed_ = false;  // the writer thread's until it is joined
  std::thread thread_;   // last: starts once the rest is there
};

// ---- the DDS side

// A reader with the table's QoS for its topic; `depth`, when given, deepens its history (not a
// policy the writer's must match), so that no sample is replaced before it is taken.
template <typename T>
Reader<T> make_reader(const Topics& t, const Entity& topic, const std::string& name, std::int32_t depth = 0) {
  Qos q;
  topic_qos(name, q);
  if (depth > 0) q.keep_last(depth);
  return Reader<T>(t.participant, topic, q, name);
}

// The recorder's readers, each with the table's QoS, and a waitset on all of them.
struct Endpoints {
  explicit Endpoints(const RecordOptions& o)
      : participant(make_node_participant(o.domain)),
        topics(participant.get()),
        runs(run_reader(topics)),
        events(make_reader<ehlc_Event>(topics, topics.event, "ehlc_event")),
        telemetry(make_reader<ehlc_ControllerTelemetry>(topics, topics.telemetry, "ehlc_telemetry")),
        // Keep-last 1 in the table; each version counts for the snapshot counts.
        rule_bases(make_reader<ehlc_RuleBaseInfo>(topics, topics.rule_base, "ehlc_rule_base", 256)),
        statistics(make_reader<ehlc_LoopStatistics>(topics, topics.loop_statistics, "ehlc_loop_statistics")),
        waitset(dds_create_waitset(topics.participant), "dds_create_waitset(recorder)") {
    for (const dds_entity_t r : {runs.get(), events.entity().get(), telemetry.entity().get(), rule_bases.entity().get(),
                                 statistics.entity().get()}) {
      conditions.emplace_back(dds_create_readcondition(r, DDS_ANY_STATE), "dds_create_readcondition(recorder)");
      (void)check(dds_waitset_attach(waitset.get(), conditions.back().get(), 0), "dds_waitset_attach(recorder)");
    }
  }

  static Entity run_reader(const Topics& t) {
    Qos q;
    topic_qos("ehlc_run", q);
    return {dds_create_reader(t.participant, t.run.get(), q.get(), nullptr), "dds_create_reader(topic 'ehlc_run')"};
  }

  // Waits up to `timeout` for a sample on any reader.
  void wait(std::chrono::milliseconds timeout) const {
    dds_attach_t triggered[1];
    (void)check(dds_waitset_wait(waitset.get(), triggered, 1, DDS_MSECS(timeout.count())),
                "dds_waitset_wait(recorder)");
  }

  Participant participant;
  Topics topics;
  Entity runs;
  Reader<ehlc_Event> events;
  Reader<ehlc_ControllerTelemetry> telemetry;
  Reader<ehlc_RuleBaseInfo> rule_bases;
  Reader<ehlc_LoopStatistics> statistics;
  Entity waitset;
  std::vector<Entity> conditions;
};

// Takes everything the readers hold into the router; reports starts and stops on `log`.
void take_samples(Endpoints& e, RunRouter& router, std::uint16_t axis, Log& log) {
  if (std::optional<ReceivedRun> d = take_run(e.runs.get(), axis, ehlc_ROLE_CONTROLLER)) router.on_description(d->info);
  while (e.events.take_each([&](const ehlc_Event& ev) {
    if (ev.actuator_id != axis || ev.role != ehlc_ROLE_CONTROLLER) return;
    const auto now = RunRouter::Clock::now();
    router.on_event(ev.kind, ev.run_index, now);
    if (ev.kind != ehlc_EVENT_START && ev.kind != ehlc_EVENT_STOP) return;
    const RunInfo* d = router.description(ev.run_index);
    std::ostringstream line;
    line << "record    run " << ev.run_index + 1;
    if (d != nullptr) line << " of " << d->run_count << " '" << d->run_name << "' (" << d->scenario_name << ")";
    line << (ev.kind == ehlc_EVENT_START ? " started" : " stopped") << "\n";
    log.print(line.str());
  }) > 0) {
  }
  while (e.telemetry.take_each([&](const ehlc_ControllerTelemetry& t) {
    if (t.actuator_id == axis) router.on_telemetry(t);
  }) > 0) {
  }
  while (e.rule_bases.take_each([&](const ehlc_RuleBaseInfo& r) {
    if (r.actuator_id == axis) router.on_rule_base(r);
  }) > 0) {
  }
  while (e.statistics.take_each([&](const ehlc_LoopStatistics& s) {
    if (s.actuator_id == axis) router.on_statistics(s);
  }) > 0) {
  }
}

// Whether a run ended counts towards the runs asked for: one that arrived, with its
// description. Sets `last` when it was the session's last run.
bool counts(const RecordedRun& r, bool& last) {
  if (!r.info || r.samples.empty()) return false;
  last = r.info->run_index + 1 >= r.info->run_count;
  return true;
}

}  // namespace

int record(const RecordOptions& o, StopFlag& stop, std::ostream& out) {
  Log log(out);
  // Written into DIR.tmp-PID, which replaces DIR once every run is written: a recorder killed
  // or failing leaves the previous recording (output_dir.h).
  OutputDir output(o.out_dir, "record");
  Endpoints endpoints(o);
  RunRouter router(o.drain);
  RunWriter writer(o, output.staging(), log);
  log.print("record    axis " + std::to_string(o.axis) + " on domain " + std::to_string(o.domain) + " into " +
            o.out_dir.string() + "/\n");
  const auto started = std::chrono::steady_clock::now();
  std::uint32_t recorded = 0;
  bool done = false;
  while (!done && !stop.requested()) {
    if (o.max_seconds > 0 &&
        std::chrono::steady_clock::now() - started > std::chrono::duration<double>(o.max_seconds)) {
      stop.request("--max-seconds");
      break;
    }
    endpoints.wait(std::chrono::milliseconds(20));
    take_samples(endpoints, router, o.axis, log);
    for (RecordedRun& r : router.take_ended(RunRouter::Clock::now())) {
      bool last = false;
      if (counts(r, last)) {
        ++recorded;
        done = o.runs > 0 ? recorded >= o.runs : last;
      }
      writer.push(std::move(r));
      if (done) break;  // a run after it is not this recording's
    }
  }
  if (!done) {  // stopped: what has stopped is written now, what is still running is not
    for (RecordedRun& r : router.take_all()) {
      if (r.stopped) {
        writer.push(std::move(r));
      } else if (!r.samples.empty()) {
        log.print("record    run " + std::to_string(r.run_index + 1) +
                  " still running: " + std::to_string(r.samples.size()) + " samples not written\n");
      }
    }
    log.print(std::string("record    stopped (") + stop.why() + ") after " + std::to_string(recorded) + " runs\n");
  }
  const bool written = writer.finish();
  if (written) {
    output.commit();
  } else {
    log.print("record    nothing written to " + o.out_dir.string() + ": a run could not be written\n");
  }
  const bool timed_out = !done && std::string(stop.why()) == "--max-seconds";
  return written && !timed_out ? 0 : 1;
}

}  // namespace ehlc::io::dds
