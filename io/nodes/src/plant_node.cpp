// `ehlc plant-node` (plant_node.h).
#include "ehlc/io/nodes/plant_node.h"

#include <sys/prctl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "ehlc/io/base/text_file.h"
#include "ehlc/io/dds/exposure.h"
#include "ehlc/io/dds/transport.h"
#include "ehlc/io/experiments/control_plan.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/files/drive_limits.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/nodes/remote_plant.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/rt/clock.h"

namespace ehlc::io {
namespace {

using dds::RunInfo;

// What the plant node knows of the runs it may serve: its own scenario's plan, or one plant.
class OwnRuns {
 public:
  OwnRuns(const PlantNodeOptions& o, std::ostream& out) : o_(o) {
    if (!o.scenario.empty() || o.embedded_scenario) {
      doc_ = load_scenario(o.embedded_scenario ? std::filesystem::path() : o.scenario);
      const ConfigTable root(doc_->table, doc_->source, "");
      meta_ = read_meta(root, doc_->base_dir);
      if (meta_.kind != ScenarioKind::kControl) {
        throw ConfigError(doc_->source + ": a plant node serves the runs of a control scenario (kind = \"control\")");
      }
      ExperimentOptions eo;
      eo.time_scale = o.time_scale;
      std::ostringstream warnings;  // the controller reports them
      plan_.emplace(detail::read_control_plan(root, meta_, eo, warnings));
      out << "plant     serves the runs of " << doc_->source << "\n";
    } else {
      rig_ = load_plant(o.params);
      out << "plant     " << (o.params.empty() ? "embedded lab-rig" : o.params) << ", any run at " << o.period_us
          << " us from y = " << o.initial_position_m << " m\n";
    }
  }

  struct Plant {
    RunInfo own;
    plant::ActuatorParams params;
    plant::ActuatorDrift drift;
    plant::SensorNoise noise;
  };

  // Every plant this node may run: its scenario's runs', or its one plant.
  [[nodiscard]] std::vector<plant::ActuatorParams> plants() const {
    if (!plan_) return {rig_.params};
    std::vector<plant::ActuatorParams> all;
    for (const detail::ControlRun& r : plan_->runs) all.push_back(detail::run_plant(*plan_, r.spec).params);
    return all;
  }

  // Our description of the run the controller describes, and the plant to run it with.
  [[nodiscard]] Plant plant_for(const RunInfo& ctrl) const {
    if (plan_) {
      const auto it = std::find_if(plan_->runs.begin(), plan_->runs.end(),
                                   [&](const detail::ControlRun& r) { return r.spec.name == ctrl.run_name; });
      if (it == plan_->runs.end()) {
        RunInfo none;
        none.role = ehlc_ROLE_PLANT;
        none.run_index = ctrl.run_index;
        none.scenario_name = meta_.name;
        none.run_name = "(no run '" + ctrl.run_name + "' in " + doc_->source + ")";
        none.timing = o_.timing;
        return {none, {}, {}, {}};
      }
      RunInfo own = dds::describe_for_dds(*plan_, *it, {meta_.name, doc_->text, o_.time_scale, ctrl.run_index, 1});
      own.role = ehlc_ROLE_PLANT;
      own.run_count = ctrl.run_count;
      own.scenario_text.clear();
      own.timing = o_.timing;
      const PlantConfig rig = detail::run_plant(*plan_, it->spec);
      return {own, rig.params, rig.drift, rig.noise};
    }
    // One plant for any run: the scenario is the controller's business.
    RunInfo own = ctrl;
    own.role = ehlc_ROLE_PLANT;
    own.scenario_text.clear();
    own.parameter_hash = dds::parameter_hash(rig_.params, rig_.drift, rig_.noise);
    own.seed = 1;
    own.period_ns = std::llround(o_.period_us * 1e3);
    own.substep_s = rig_.params.substep_s;
    own.initial_position_m = o_.initial_position_m;
    own.timing = o_.timing;
    return {own, rig_.params, rig_.drift, rig_.noise};
  }

 private:
  const PlantNodeOptions& o_;
  std::optional<ScenarioDocument> doc_;
  ScenarioMeta meta_;
  std::optional<detail::ControlPlan> plan_;
  PlantConfig rig_;
};

// The plant node's endpoints.
struct Endpoints {
  explicit Endpoints(const PlantNodeOptions& o)
      : participant(dds::make_node_participant(o.domain)),
        topics(participant.get()),
        states(state_writer(topics, o.timing)),
        commands(reader<ehlc_ActuatorCommand>(topics, topics.command, "ehlc_actuator_command")),
        runs_out(dds::make_writer<ehlc_RunDescription>(topics, topics.run, "ehlc_run")),
        runs_in(dds_create_reader(topics.participant, topics.run.get(), qos("ehlc_run").get(), nullptr),
                "dds_create_reader(topic 'ehlc_run')"),
        events_in(reader<ehlc_Event>(topics, topics.event, "ehlc_event")),
        events(topics, o.axis, ehlc_ROLE_PLANT),
        waitset(dds_create_waitset(topics.participant), "dds_create_waitset(plant node)"),
        command_ready(dds_create_readcondition(commands.get(), DDS_ANY_STATE),
                      "dds_create_readcondition(topic 'ehlc_actuator_command')") {
    (void)dds::check(dds_waitset_attach(waitset.get(), command_ready.get(), 0),
                     "dds_waitset_attach(topic 'ehlc_actuator_command')");
  }

  // Best-effort in real time, reliable in lockstep (dds::state_qos).
  static dds::Writer<ehlc_ActuatorState> state_writer(const dds::Topics& t, LinkTiming timing) {
    dds::Qos q;
    dds::state_qos(timing, q);
    return {t.participant, t.state, q, "ehlc_actuator_state"};
  }
  static std::unique_ptr<dds::Qos> qos_ptr(const char* name) {
    auto q = std::make_unique<dds::Qos>();
    dds::topic_qos(name, *q);
    return q;
  }
  static const dds::Qos& qos(const char* name) {
    static std::map<std::string, std::unique_ptr<dds::Qos>> cache;
    auto& q = cache[name];
    if (!q) q = qos_ptr(name);
    return *q;
  }
  template <typename T>
  static dds::Entity reader(const dds::Topics& t, const dds::Entity& topic, const char* name) {
    return {dds_create_reader(t.participant, topic.get(), qos(name).get(), nullptr),
            std::string("dds_create_reader(topic '") + name + "')"};
  }

  dds::Participant participant;
  dds::Topics topics;
  dds::Writer<ehlc_ActuatorState> states;
  dds::Entity commands;
  dds::Writer<ehlc_RunDescription> runs_out;
  dds::Entity runs_in;
  dds::Entity events_in;
  dds::EventWriter events;
  dds::Entity waitset;
  dds::Entity command_ready;
};

// Round-trip times: state k written -> the first command answering k taken.
class RoundTrips {
 public:
  void written(std::uint64_t sequence, std::int64_t t) { sent_[sequence % sent_.size()] = {sequence, t}; }
  void answered(std::uint64_t sequence, std::int64_t t) {
    auto& s = sent_[sequence % sent_.size()];
    if (s.sequence != sequence || s.time == 0) return;
    histogram_.record(t - s.time);
    s.time = 0;  // the first answer only
  }
  [[nodiscard]] const rt::LatencyHistogram& histogram() const noexcept { return histogram_; }

 private:
  struct Sent {
    std::uint64_t sequence = 0;
    std::int64_t time = 0;
  };
  std::array<Sent, 4096> sent_{};
  rt::LatencyHistogram histogram_;
};

class Node {
 public:
  Node(const PlantNodeOptions& o, StopFlag& stop, std::ostream& out)
      : o_(o), stop_(stop), out_(out), own_(o, out), ep_(o), started_(std::chrono::steady_clock::now()) {
    round_trips_ = std::make_unique<RoundTrips>();
    if (const std::string warning = dds::exposure_warning(dds::exposure_from_environment(static_cast<int>(o.domain)));
        !warning.empty()) {
      out_ << "warning   " << warning << "\n";
      ep_.events.write(ehlc_EVENT_WARNING, 0, warning);
    }
    if (!o.drive.empty()) {
      drive_text_ = read_text_file(o.drive, "drive file");
      // Refused before any run: a drive file that one of the node's plants would refuse.
      for (const plant::ActuatorParams& p : own_.plants()) (void)limits_for(p, 1e-3);
      out_ << "plant     drive limits from " << o.drive.string() << "\n";
    }
  }

  int serve() {
    std::optional<std::uint32_t> last_index;
    for (;;) {
      const std::optional<dds::ReceivedRun> ctrl = await_controller(last_index);
      if (!ctrl) return finish(0);
      last_index = ctrl->info.run_index;
      serve_run(*ctrl);
      if (ctrl->info.run_index + 1 >= ctrl->info.run_count) return finish(0);
    }
  }

 private:
  bool time_up() {
    if (o_.max_seconds > 0 &&
        std::chrono::steady_clock::now() - started_ > std::chrono::duration<double>(o_.max_seconds)) {
      stop_.request("--max-seconds");
    }
    return stop_.requested();
  }

  // The controller's description of a run other than the last one served; nothing once stopped.
  std::optional<dds::ReceivedRun> await_controller(std::optional<std::uint32_t> last) {
    out_ << "plant     axis " << o_.axis << ": waiting for a controller on domain " << o_.domain << "\n" << std::flush;
    if (std::optional<dds::ReceivedRun> r = std::exchange(next_run_, std::nullopt)) {
      if (!last || r->info.run_index != *last) return r;  // came while a held run went on
    }
    while (!time_up()) {
      // Alive only: a run the controller has ended (a plant node started after it) is not served.
      if (std::optional<dds::ReceivedRun> r = dds::take_run(ep_.runs_in.get(), o_.axis, ehlc_ROLE_CONTROLLER, true)) {
        if (!last || r->info.run_index != *last) return r;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return std::nullopt;
  }

  // The drive's limits for a run's plant: from the drive file over the plant's defaults.
  [[nodiscard]] DriveLimits limits_for(const plant::ActuatorParams& p, double period_s) const {
    const DriveLimits defaults = default_drive_limits(p, period_s);
    if (drive_text_.empty()) return defaults;
    const std::string source = o_.drive.string();
    const toml::table doc = ConfigTable::parse(drive_text_, source);
    return read_drive_limits(ConfigTable(doc, source, ""), defaults, p.stroke_m);
  }

  void serve_run(const dds::ReceivedRun& ctrl) {
    const std::int64_t described = rt::now_ns();  // the controller numbers no command of this run before
    const OwnRuns::Plant p = own_.plant_for(ctrl.info);
    dds::write_run(ep_.runs_out, o_.axis, p.own);
    const std::vector<std::string> diff = dds::differences(ctrl.info, p.own);
    if (!diff.empty()) {
      std::string text = "run '" + ctrl.info.run_name + "' refused: the controller's description differs:";
      for (const std::string& d : diff) text += " " + d + ";";
      ep_.events.write(ehlc_EVENT_WARNING, ctrl.info.run_index, text);
      throw std::runtime_error(text);
    }
    dds::wait_matched({ep_.states.entity().get()}, {ep_.commands.get()}, ctrl.writer_participant,
                      std::chrono::milliseconds(std::llround(o_.peer_timeout_s * 1e3)), "plant node");
    plant::Actuator actuator(p.params, p.drift, p.noise, p.own.seed);
    actuator.reset(p.own.initial_position_m);
    run_index_ = ctrl.info.run_index;
    limits_ = limits_for(p.params, static_cast<double>(p.own.period_ns) * 1e-9);
    bind_to(ctrl.writer_participant, described, p.own.period_ns);
    out_ << "plant     drive: " << describe(limits_) << (drive_text_.empty() ? " (the plant's defaults)" : "") << "\n";
    out_ << "plant     run '" << ctrl.info.run_name << "' (" << ctrl.info.run_index + 1 << " of " << ctrl.info.run_count
         << "): " << p.own.ticks << " ticks of " << p.own.period_ns << " ns, "
         << (o_.timing == LinkTiming::kStepped ? "stepped" : "realtime") << "\n"
         << std::flush;
    ep_.events.write(ehlc_EVENT_START, run_index_, "plant serves run '" + ctrl.info.run_name + "'");
    discard_commands();
    if (o_.timing == LinkTiming::kStepped) {
      serve_stepped(actuator, p.own);
    } else {
      serve_realtime(actuator, p.own);
    }
    ep_.events.write(ehlc_EVENT_STOP, run_index_,
                     "plant ends run '" + ctrl.info.run_name + "' after " + std::to_string(steps_) + " steps");
    report_run(ctrl.info.run_name, actuator);
  }

  // The run's summary: its commands, the drive's holds, where the piston went, the longest
  // waits between commands.
  void report_run(const std::string& name, const plant::Actuator& a) {
    out_ << "plant     run '" << name << "': " << steps_ << " steps, " << commands_ << " commands (" << sequence_.lost()
         << " lost by sequence number; " << passed_over_ << " passed over for a newer one";
    if (const std::uint64_t odd = sequence_.backwards() + sequence_.ahead(); odd > 0)
      out_ << "; " << odd << " out of sequence refused";
    if (sequence_.earlier_run() > 0) out_ << "; " << sequence_.earlier_run() << " of its earlier run dropped";
    if (guard_.not_finite() + guard_.out_of_range() > 0)
      out_ << "; " << guard_.not_finite() << " not finite, " << guard_.out_of_range() << " out of range";
    out_ << "), " << watchdog_trips_ << " watchdog holds";
    if (hold_.active() && watchdog_trips_ == 0) out_ << ", drive held (" << hold_.cause() << ")";
    if (writers_.foreign_writers() > 0) out_ << ", " << writers_.foreign_writers() << " other command writers rejected";
    out_ << "\n";
    {
      std::ostringstream range;  // the drive's own measurement: where the piston went, whatever the network said
      range << std::fixed << std::setprecision(3) << "plant     run '" << name << "': the piston between "
            << low_m_ * 1e3 << " and " << high_m_ * 1e3 << " mm (the drive's window " << limits_.position_min_m * 1e3
            << "-" << limits_.position_max_m * 1e3 << " mm)\n";
      out_ << range.str();
    }
    if (hold_.active()) {
      const std::string line =
          hold_.describe(a.state()[plant::Actuator::kX], a.time_s(), a.holding_valve_closed(), limits_);
      out_ << "plant     " << line << "\n";
      ep_.events.write(ehlc_EVENT_WARNING, run_index_, line);
    }
    if (o_.timing == LinkTiming::kRealtime && gaps_[0].ns > 0) {
      // Where the longest waits for a command went: commands written on time and held back on the
      // way arrive together and old (the first's age near the gap); written late, they arrive young.
      std::ostringstream line;
      line << std::fixed << std::setprecision(3) << "plant     longest gaps between commands:";
      for (const Gap& g : gaps_) {
        if (g.ns == 0) break;
        line << (&g == gaps_.data() ? " " : ", ") << static_cast<double>(g.ns) * 1e-6 << " ms at " << g.at_s << " s ("
             << g.count << " commands to sequence " << g.sequence << ", written "
             << static_cast<double>(g.oldest_age_ns) * 1e-6 << " to " << static_cast<double>(g.newest_age_ns) * 1e-6
             << " ms before they were taken)";
      }
      out_ << line.str() << "\n";
    }
  }

  void publish(plant::Actuator& a, std::uint64_t sequence, std::uint32_t drive = 0) {
    SimulatedPlant sim(a, 0.0);
    control::SensorFrame f;
    (void)sim.read_from_rt(sequence, f);
    f.sequence = sequence;
    f.drive = drive;
    ep_.states.write(dds::to_state(o_.axis, f));
    round_trips_->written(sequence, rt::now_ns());
  }

  // A command taken, with what the drive makes of it (CommandGuard).
  struct Taken {
    ehlc_ActuatorCommand command;
    CommandGuard::Taken drive;
  };

  // Takes the commands that have arrived for this axis from the bound controller, in sequence;
  // the newest, if any. The older ones taken with it were passed over (counted: they were not
  // lost). Each is checked by the drive (its faults counted, the first of each kind named).
  std::optional<Taken> take_commands() {
    std::optional<Taken> newest;
    std::uint64_t taken = 0;
    for (;;) {
      ehlc_ActuatorCommand c{};
      void* samples[1] = {&c};
      dds_sample_info_t info;
      const dds_return_t n =
          dds::check(dds_take(ep_.commands.get(), samples, &info, 1, 1), "dds_take(topic 'ehlc_actuator_command')");
      if (n == 0) break;
      if (!info.valid_data || c.actuator_id != o_.axis) continue;
      if (!from_bound_controller(info.publication_handle)) continue;
      if (!in_sequence(c.sequence_number)) continue;
      ++commands_;
      round_trips_->answered(c.state_sequence, rt::now_ns());
      if (taken == 0) batch_oldest_ns_ = c.controller_time_ns;
      newest = Taken{c, guard_.take(c.motor_speed_rad_s)};
      if (newest->drive.fault != CommandFault::kNone) report_fault(info.publication_handle, newest->drive.fault, c);
      ++taken;
    }
    batch_ = taken;
    if (taken > 1) passed_over_ += taken - 1;
    return newest;
  }

  // The bound controller's commands in sequence: numbered from 0 each run, one per tick, so at
  // most one per period since the run's description came (real time), or one per state (stepped).
  bool in_sequence(std::uint64_t sequence) {
    const std::uint64_t limit =
        o_.timing == LinkTiming::kStepped ? steps_ : realtime_limit(described_ns_, rt::now_ns(), period_ns_);
    const SequenceCheck::Verdict v = sequence_.check(sequence, limit);
    if (v == SequenceCheck::Verdict::kTaken) return true;
    if (v == SequenceCheck::Verdict::kEarlierRun) return false;  // the controller's last run, after our discard
    const bool back = v == SequenceCheck::Verdict::kBackwards;
    if (!std::exchange(back ? told_backwards_ : told_ahead_, true)) {
      const std::string text =
          "commands for axis " + std::to_string(o_.axis) + " from the controller: sequence number " +
          std::to_string(sequence) +
          (back ? " is not above the last one taken (" + std::to_string(sequence_.last()) + ")"
                : " is more than the controller can have sent by now (at most " + std::to_string(limit) + ")") +
          ": refused, and counted out of sequence";
      out_ << "plant     " << text << "\n" << std::flush;
      ep_.events.write(ehlc_EVENT_WARNING, run_index_, text);
    }
    return false;
  }

  // The first command of each kind of fault from each writer, named on stdout and as an event.
  void report_fault(dds_instance_handle_t writer, CommandFault fault, const ehlc_ActuatorCommand& c) {
    for (const auto& [w, f] : faults_told_) {
      if (w == writer && f == fault) return;
    }
    faults_told_.emplace_back(writer, fault);
    std::ostringstream text;
    text << "commands for axis " << o_.axis << " from the controller: " << command_fault_name(fault) << " ("
         << c.motor_speed_rad_s << " rad/s, sequence number " << c.sequence_number << ", at step " << steps_ << "): "
         << (fault == CommandFault::kNotFinite
                 ? "not applied, the last command stays"
                 : "limited to " + std::to_string(limits_.max_motor_speed_rad_s) + " rad/s")
         << "; " << limits_.bad_commands_trip << " bad commands in a row hold the drive";
    out_ << "plant     " << text.str() << "\n" << std::flush;
    ep_.events.write(ehlc_EVENT_WARNING, run_index_, text.str());
  }

  // Everything of the run's own starts here: its controller (the participant that wrote the run
  // description the plant serves: any other writer of commands for this axis is rejected, named
  // once; exclusive ownership would be failover, not this, docs/dds.md), the numbers of its
  // commands, the drive's checks and hold.
  void bind_to(const dds_guid_t& controller, std::int64_t described_ns, std::int64_t period_ns) {
    writers_.bind(controller);
    described_ns_ = described_ns;
    period_ns_ = period_ns;
    steps_ = 0;
    guard_ = CommandGuard(limits_);
    faults_told_.clear();
    hold_ = HoldWatch{};
    controller_stopped_ = false;
    stopped_at_ns_ = 0;
    low_m_ = std::numeric_limits<double>::infinity();
    high_m_ = -std::numeric_limits<double>::infinity();
  }
  bool from_bound_controller(dds_instance_handle_t writer) {
    dds_guid_t participant{};
    switch (writers_.check(ep_.commands.get(), writer, participant)) {
      case dds::WriterBinding::Seen::kBound: return true;
      case dds::WriterBinding::Seen::kNewForeign: {
        const std::string text =
            "commands for axis " + std::to_string(o_.axis) + " from participant " + dds::guid_text(participant) +
            " rejected: the axis is bound to the controller of run " + std::to_string(run_index_ + 1) +
            " (participant " + dds::guid_text(writers_.bound()) + ")";
        out_ << "plant     " << text << "\n" << std::flush;
        ep_.events.write(ehlc_EVENT_WARNING, run_index_, text);
        return false;
      }
      case dds::WriterBinding::Seen::kForeign:
      case dds::WriterBinding::Seen::kGone: return false;
    }
    return false;
  }

  // Before the run's first state: what is left of an earlier run, counted as nothing.
  void discard_commands() {
    while (take_commands()) {
    }
    commands_ = 0;
    passed_over_ = 0;
    sequence_ = SequenceCheck{};
    guard_ = CommandGuard(limits_);
    faults_told_.clear();
    told_backwards_ = told_ahead_ = false;
  }

  // The controller's stop event for the current run has come (remembered for the run).
  bool controller_stopped() {
    bool stopped = controller_stopped_;
    for (;;) {
      void* samples[1] = {nullptr};
      dds_sample_info_t info;
      const dds_return_t n =
          dds::check(dds_take(ep_.events_in.get(), samples, &info, 1, 1), "dds_take(topic 'ehlc_event')");
      if (n == 0) break;
      const auto* e = static_cast<const ehlc_Event*>(samples[0]);
      if (info.valid_data && e->actuator_id == o_.axis && e->role == ehlc_ROLE_CONTROLLER &&
          e->kind == ehlc_EVENT_STOP && e->run_index == run_index_) {
        stopped = true;
      }
      (void)dds::check(dds_return_loan(ep_.events_in.get(), samples, n), "dds_return_loan(topic 'ehlc_event')");
    }
    controller_stopped_ = stopped;
    return stopped;
  }

  // Whether the real-time run is over, asked every 64 periods: the node's time is up, or its
  // controller has stopped. A held drive goes on holding (and the report measures the load's
  // drift) until the run's planned end, kHeldAfterStop at most after the controller's stop, or
  // until its controller describes the next run.
  static constexpr std::int64_t kHeldAfterStop = 30'000'000'000;
  bool run_over() {
    if (time_up()) return true;
    if (!controller_stopped()) return false;
    if (!held()) return true;
    if (stopped_at_ns_ == 0) stopped_at_ns_ = rt::now_ns();
    if (rt::now_ns() - stopped_at_ns_ > kHeldAfterStop) return true;
    if (std::optional<dds::ReceivedRun> r = dds::take_run(ep_.runs_in.get(), o_.axis, ehlc_ROLE_CONTROLLER, true)) {
      if (r->info.run_index != run_index_) {
        next_run_ = std::move(r);
        return true;
      }
    }
    return false;
  }

  void wait_for_command(std::int64_t until_ns) {
    const std::int64_t span = until_ns - rt::now_ns();
    if (span <= 0) return;
    dds_attach_t triggered[1];
    (void)dds::check(dds_waitset_wait(ep_.waitset.get(), triggered, 1, span), "dds_waitset_wait(plant node)");
  }

  // Stepped: state k out, the command answering k in, one period, state k+1 out; past the run's
  // last tick, the controller's safe stop, until its stop event.
  void serve_stepped(plant::Actuator& a, const RunInfo& d) {
    const double period_s = static_cast<double>(d.period_ns) * 1e-9;
    const std::int64_t patience = std::llround(o_.peer_timeout_s * 1e9);
    steps_ = 0;
    watch_motion(a);
    publish(a, 0, held() ? control::kDriveHeld : 0U);
    for (;;) {
      std::optional<Taken> cmd;
      std::int64_t since = rt::now_ns();
      while (!cmd) {
        cmd = take_commands();
        if (cmd && cmd->command.state_sequence != steps_) cmd.reset();  // an older answer repeated
        if (cmd) break;
        if (time_up()) return;
        if (controller_stopped()) return;
        if (rt::now_ns() - since > patience) {
          ep_.events.write(ehlc_EVENT_TRIP, run_index_,
                           "no command for state " + std::to_string(steps_) + " within the peer timeout");
          throw std::runtime_error("the controller stopped answering at state " + std::to_string(steps_) + " (" +
                                   std::to_string(sequence_.backwards() + sequence_.ahead()) +
                                   " of its commands refused out of sequence)");
        }
        wait_for_command(rt::now_ns() + 1'000'000);
      }
      if (!held()) apply(a, *cmd);
      if (!held() && guard_.tripped()) command_hold(a);
      a.step(u_, period_s);
      ++steps_;
      watch_motion(a);
      publish(a, steps_, held() ? control::kDriveHeld : 0U);
    }
  }

  // The drive's contract (docs/dds.md): the motor follows the speed command in every mode (as
  // the drive limits it); COMMAND_BRAKE closes the load-holding valve, the others open it. A
  // command that is not finite changes nothing: the last one stays.
  void apply(plant::Actuator& a, const Taken& t) {
    if (!t.drive.apply) return;
    u_ = t.drive.omega;
    a.command_holding_valve(dds::to_command(t.command).mode == control::CommandMode::kBrake);
  }

  // The drive's hold, whatever its cause: the pump at zero, the load-holding valve closed, an
  // EVENT_TRIP, and DRIVE_HELD in every state from now on; nothing restarts it within the run.
  void hold(plant::Actuator& a, const char* cause, const std::string& why) {
    u_ = 0.0;
    a.command_holding_valve(true);
    hold_.start(cause, steps_, a.state()[plant::Actuator::kX], a.time_s());
    const std::string text = why + "; load-holding valve closed, pump speed 0 (DRIVE_HELD)";
    out_ << "plant     step " << steps_ << ": " << text << "\n" << std::flush;
    ep_.events.write(ehlc_EVENT_TRIP, run_index_, text);
  }

  [[nodiscard]] bool held() const noexcept { return hold_.active(); }

  void watchdog_hold(plant::Actuator& a) {
    ++watchdog_trips_;
    hold(a, "watchdog", "command watchdog: no command for " + std::to_string(o_.watchdog_periods) + " periods");
  }

  void command_hold(plant::Actuator& a) {
    hold(a, "command",
         std::to_string(limits_.bad_commands_trip) + " commands in a row " + command_fault_name(guard_.trip_fault()));
  }

  // The drive's own measurement (the simulator's state, not the sensor card's noisy frame)
  // against its window, speed and braking distance; after a hold, the load watched.
  void watch_motion(plant::Actuator& a) {
    const double y = a.state()[plant::Actuator::kX];
    const double v = a.state()[plant::Actuator::kV];
    low_m_ = std::min(low_m_, y);
    high_m_ = std::max(high_m_, y);
    if (held()) {
      hold_.update(y, v, a.time_s());
      return;
    }
    const DriveTrip t = check_motion(limits_, y, v);
    if (t == DriveTrip::kNone) return;
    std::ostringstream why;
    why << std::fixed << std::setprecision(3) << drive_trip_name(t) << " at y = " << y * 1e3 << " mm, v = " << v * 1e3
        << " mm/s (stopping distance " << stopping_distance_m(limits_, v) * 1e3 << " mm; the window "
        << limits_.position_min_m * 1e3 << "-" << limits_.position_max_m * 1e3 << " mm, speed limit "
        << limits_.max_speed_m_s * 1e3 << " mm/s)";
    hold(a, t == DriveTrip::kOverspeed ? "overspeed" : "braking", why.str());
  }

  // Realtime: its own clock; the command switches at the instant it arrives. The command
  // watchdog (armed by the first command) closes the load-holding valve with the pump at zero,
  // and the plant stays so for the rest of the run: no automatic restart when commands return.
  void serve_realtime(plant::Actuator& a, const RunInfo& d) {
    // Its waits end at the next period's instant: the default 50 us timer slack would publish
    // each state up to 50 us late, and the controller's tick, phased on the earliest arrival,
    // would miss it more often.
    (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    const std::int64_t period = d.period_ns;
    const std::int64_t watchdog = period * o_.watchdog_periods;
    steps_ = 0;
    u_ = 0.0;
    gaps_ = {};
    bool ignored = false;
    std::int64_t last_command = rt::now_ns();
    std::int64_t integrated_to = rt::now_ns();
    std::int64_t next = integrated_to + period;
    const auto advance_to = [&](std::int64_t t) {
      if (t > integrated_to) a.step(u_, static_cast<double>(t - integrated_to) * 1e-9);
      integrated_to = std::max(integrated_to, t);
    };
    watch_motion(a);
    publish(a, 0, held() ? control::kDriveHeld : 0U);
    // Ends when the controller says so, or two seconds after the run's last tick.
    const std::uint64_t limit = d.ticks + static_cast<std::uint64_t>(2'000'000'000 / period);
    std::uint64_t checks = 0;
    while (steps_ < limit) {
      wait_for_command(next);
      const std::int64_t now = rt::now_ns();
      if (const std::optional<Taken> cmd = take_commands()) {
        advance_to(now);
        if (commands_ > batch_) note_gap(now - last_command, a.time_s(), cmd->command);
        last_command = now;
        if (!held()) {
          apply(a, *cmd);
          if (guard_.tripped()) command_hold(a);
        } else if (!ignored && watchdog_trips_ > 0) {
          ignored = true;
          ep_.events.write(ehlc_EVENT_WARNING, run_index_,
                           "commands again at step " + std::to_string(steps_) +
                               ": ignored, the valve stays closed (no automatic restart after a trip)");
        }
      }
      if (now < next) continue;
      advance_to(next);
      ++steps_;
      next += period;
      // Armed by the first command taken, or by the bound controller's commands refused out of
      // sequence: a controller whose every command is refused holds the drive, not nothing.
      const bool armed = commands_ > 0 || sequence_.backwards() + sequence_.ahead() > 0;
      if (!held() && armed && now - last_command > watchdog) watchdog_hold(a);
      watch_motion(a);
      publish(a, steps_, held() ? control::kDriveHeld : 0U);  // from the hold on, every state says so
      if (++checks % 64 == 0 && run_over()) break;
    }
  }

  int finish(int status) {
    if (!o_.latency_out.empty()) {
      const rt::LatencyHistogram& h = round_trips_->histogram();
      std::ostringstream j;
      j << "{\"count\": " << h.count() << ", \"p50_ns\": " << h.quantile_ns(0.5)
        << ", \"p99_ns\": " << h.quantile_ns(0.99) << ", \"p999_ns\": " << h.quantile_ns(0.999)
        << ", \"max_ns\": " << h.max_ns() << "}\n";
      write_text_file_atomically(o_.latency_out, j.str());
    }
    if (stop_.requested()) out_ << "plant     stopped: " << stop_.why() << "\n";
    return status;
  }

  const PlantNodeOptions& o_;
  StopFlag& stop_;
  std::ostream& out_;
  OwnRuns own_;
  Endpoints ep_;
  std::chrono::steady_clock::time_point started_;
  std::unique_ptr<RoundTrips> round_trips_;
  std::uint32_t run_index_ = 0;
  std::uint64_t steps_ = 0;
  std::uint64_t commands_ = 0;
  std::uint64_t passed_over_ = 0;  ///< taken with a newer one, not applied
  dds::WriterBinding writers_;     ///< the run's controller, and the other command writers seen
  SequenceCheck sequence_;         ///< the bound controller's commands
  bool told_backwards_ = false, told_ahead_ = false;
  std::int64_t described_ns_ = 0;  ///< when the run's description came: no command numbered before
  std::int64_t period_ns_ = 0;
  std::string drive_text_;  ///< the drive file (--drive), read once
  DriveLimits limits_;      ///< the run's
  CommandGuard guard_{limits_};
  std::vector<std::pair<dds_instance_handle_t, CommandFault>> faults_told_;  ///< named once per writer and kind
  HoldWatch hold_;
  double low_m_ = 0.0, high_m_ = 0.0;  ///< the run's lowest and highest
  bool controller_stopped_ = false;
  std::int64_t stopped_at_ns_ = 0;            ///< when a held run's controller was seen stopped
  std::optional<dds::ReceivedRun> next_run_;  ///< described while a held run went on
  std::uint64_t watchdog_trips_ = 0;
  std::uint64_t batch_ = 0;           ///< the commands the last take_commands took
  std::int64_t batch_oldest_ns_ = 0;  ///< the controller's clock when it wrote the first of them
  struct Gap {                        // a wait between two commands taken, in real time
    std::int64_t ns = 0;              ///< how long
    double at_s = 0.0;                ///< the plant's time at its end
    std::int64_t oldest_age_ns = 0;   ///< the commands ending it, at the take's end: the first this long old,
    std::int64_t newest_age_ns = 0;   ///< the last this long
    std::uint64_t count = 0;          ///< how many
    std::uint64_t sequence = 0;       ///< the last one's sequence number
  };
  std::array<Gap, 3> gaps_{};  ///< the run's three longest, longest first
  // The wait of `ns` before the batch just taken, its last command `newest`. The ages from the
  // take's end: the take, one sample at a time, may pick up a command written while it ran (after
  // the wait ended), as the receive thread delivers a backlog.
  void note_gap(std::int64_t ns, double at_s, const ehlc_ActuatorCommand& newest) noexcept {
    if (ns <= gaps_.back().ns) return;
    const std::int64_t taken_at = rt::now_ns();
    const Gap g{
        ns, at_s, taken_at - batch_oldest_ns_, taken_at - newest.controller_time_ns, batch_, newest.sequence_number};
    gaps_.back() = g;
    for (std::size_t i = gaps_.size() - 1; i > 0 && gaps_[i].ns > gaps_[i - 1].ns; --i)
      std::swap(gaps_[i], gaps_[i - 1]);
  }
  double u_ = 0.0;  // the pump speed being applied
};

}  // namespace

int run_plant_node(const PlantNodeOptions& options, StopFlag& stop, std::ostream& out) {
  Node node(options, stop, out);
  return node.serve();
}

}  // namespace ehlc::io
