// `ehlc serve [SCENARIO.toml]`: the controller as a service (io/service/service.h,
// docs/deploy.md): one run of the scenario served as segments on the operator's enables, the
// learnt model carried across them and checkpointed, until SIGTERM.
#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <utility>

#include "commands.h"
#include "dds_options.h"
#include "ehlc/io/base/config.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/names.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/service/dds_axis.h"
#include "ehlc/io/service/local_axis.h"
#include "ehlc/io/service/notify.h"
#include "ehlc/io/service/served_run.h"
#include "ehlc/io/service/service.h"
#include "realtime_options.h"

namespace ehlc::cli {
namespace {

struct ServeArgs {
  std::string scenario;  ///< empty: the embedded default
  std::string run;
  io::ExperimentOptions experiment;
  std::string state_dir;
  bool no_checkpoints = false;
  std::size_t keep = 5;
  double checkpoint_every_s = 60.0;
  bool any_plant = false;
  std::string local_script;  ///< non-empty: in process, this operator
  double local_last_s = 0.0;
  std::uint32_t max_segments = 0;
  DdsNodeArgs node;
  io::LinkTiming timing = io::LinkTiming::kStepped;
  double peer_timeout_s = 20.0;
  double phase_offset_us = 200.0;
  io::TickStart tick = io::TickStart::kArrival;
  io::StateHandoff handoff = io::StateHandoff::kReceiveThread;
  std::uint32_t telemetry_every = 0;
  io::service::RecordingOptions recording;
  double record_part_mb = 64.0;
};

// "enable,stop@600,load@80,enable,trip@900,reset,enable": the in-process operator
// (local_axis.h); the times in seconds into the segment, the load in kg.
std::vector<io::service::OperatorStep> parse_script(const std::string& text, double period_s) {
  using Kind = io::service::OperatorStep::Kind;
  std::vector<io::service::OperatorStep> steps;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const std::size_t at = item.find('@');
    const std::string verb = item.substr(0, at);
    io::service::OperatorStep s;
    static const std::pair<const char*, Kind> kVerbs[] = {
        {"enable", Kind::kEnable}, {"reset", Kind::kReset}, {"stop", Kind::kStop},     {"trip", Kind::kTrip},
        {"freeze", Kind::kFreeze}, {"learn", Kind::kLearn}, {"revert", Kind::kRevert}, {"load", Kind::kLoad}};
    const auto known =
        std::find_if(std::begin(kVerbs), std::end(kVerbs), [&](const auto& v) { return verb == v.first; });
    if (known == std::end(kVerbs)) {
      throw io::ConfigError("--local: '" + item +
                            "' is not enable, reset, freeze, learn, revert@N, load@KG, stop@S or trip@S");
    }
    s.kind = known->second;
    const bool timed = s.kind == Kind::kStop || s.kind == Kind::kTrip;
    const bool numbered = s.kind == Kind::kRevert;
    const bool weighed = s.kind == Kind::kLoad;
    if ((timed || numbered || weighed) != (at != std::string::npos)) {
      throw io::ConfigError("--local: '" + item +
                            "': stop and trip take @SECONDS, revert @CHECKPOINT, load @KG, the others none");
    }
    if (weighed) {
      char* end = nullptr;
      const std::string num = item.substr(at + 1);
      s.kg = std::strtod(num.c_str(), &end);
      if (num.empty() || *end != '\0' || !(s.kg >= 0.0) || s.kg > 1e5)
        throw io::ConfigError("--local: '" + item + "': the load in kg, from 0 to 1e5");
    }
    if (numbered) {
      char* end = nullptr;
      const std::string num = item.substr(at + 1);
      const unsigned long long n = std::strtoull(num.c_str(), &end, 10);
      if (num.empty() || *end != '\0' || n == 0)
        throw io::ConfigError("--local: '" + item + "': a checkpoint number from 1");
      s.ticks = n;
    }
    if (timed) {
      char* end = nullptr;
      const std::string num = item.substr(at + 1);
      const double seconds = std::strtod(num.c_str(), &end);
      if (num.empty() || *end != '\0' || !(seconds >= 0.0) || seconds > 1e9) {
        throw io::ConfigError("--local: '" + item + "': the seconds must be a number from 0 to 1e9");
      }
      s.ticks = static_cast<std::uint64_t>(std::llround(seconds / period_s));
    }
    steps.push_back(s);
  }
  return steps;
}

void add_options(CLI::App& cmd, ServeArgs& a) {
  cmd.add_option("scenario", a.scenario, "Scenario file (TOML) with the run to serve (default: the embedded one)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--run", a.run, "The run to serve ([[variant]] name); default: the scenario's only one");
  cmd.add_option("--time-scale", a.experiment.time_scale, "Multiply the training stage's durations (tests)")
      ->check(io::FiniteRange(1e-3, 1.0));
  cmd.add_flag("--rt", a.experiment.realtime_setup, "The real-time setup, as `ehlc run --rt`");
  cmd.add_flag("--require-rt", a.experiment.require_realtime, "As --rt, and any refused setting is an error (exit 7)");
  cmd.add_option("--state-dir", a.state_dir,
                 "The checkpoints' folder (default: $STATE_DIRECTORY/axisN under systemd, else ./ehlc-state/axisN)");
  cmd.add_flag("--no-checkpoints", a.no_checkpoints, "Keep no checkpoints (and resume from none)");
  cmd.add_option("--keep-checkpoints", a.keep, "Checkpoints kept, the newest")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd.add_option("--checkpoint-every", a.checkpoint_every_s, "Wall-clock seconds between saves in a segment")
      ->check(io::FiniteRange(0.01, 86400.0))
      ->capture_default_str();
  cmd.add_flag("--any-plant", a.any_plant, "Resume from a checkpoint learnt under another plant's parameters");
  cmd.add_option(
      "--local", a.local_script,
      "In process, against the simulated plant with moving setpoints, the operator's script: e.g. "
      "enable,stop@600,load@80,enable,trip@900,reset,enable (seconds into each segment; load@KG between them)");
  cmd.add_option("--local-last", a.local_last_s, "With --local: seconds of a segment the script does not end")
      ->check(io::FiniteRange(0.0, 1e9));
  cmd.add_option("--max-segments", a.max_segments, "End after this many segments (0: no limit)");
  add_choice(cmd, "--timing", a.timing, io::kTimingNames, "Over DDS: stepped or realtime (the plant's clock)");
  cmd.add_option("--peer-timeout", a.peer_timeout_s, "Over DDS: seconds to wait for the plant")
      ->check(io::FiniteRange(0.1, 3600.0))
      ->capture_default_str();
  add_tick_options(cmd, a.tick, a.phase_offset_us, "Over DDS");
  add_handoff_option(cmd, a.handoff, "Over DDS");
  cmd.add_option("--telemetry-every", a.telemetry_every, "Over DDS: telemetry every N ticks")
      ->check(CLI::Range(1, 1000000));
  cmd.add_option("--record", a.recording.dir,
                 "Record the telemetry into this folder: rotating parts (part-NNNNNN/telemetry.csv and figure.json, "
                 "docs/deploy.md), on a low-priority thread; a full disk stops the recorder, never the control");
  cmd.add_option("--record-every", a.recording.every_ticks, "With --record: one tick in N")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd.add_option("--record-part-mb", a.record_part_mb, "With --record: a part's size cap [MB]")
      ->check(io::FiniteRange(0.01, 1e6))
      ->capture_default_str();
  cmd.add_option("--record-parts", a.recording.parts, "With --record: the parts kept, the newest")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  add_dds_node_options(cmd, a.node);
}

std::filesystem::path state_dir_of(const ServeArgs& a, int axis) {
  if (!a.state_dir.empty()) return a.state_dir;
  const char* systemd = std::getenv("STATE_DIRECTORY");  // StateDirectory= in the unit
  const std::filesystem::path base = systemd != nullptr && *systemd != '\0' ? systemd : "ehlc-state";
  return base / ("axis" + std::to_string(axis));
}

int serve(const ServeArgs& a) {
  io::ExperimentOptions options = a.experiment;
  options.realtime_setup = options.realtime_setup || options.require_realtime;
  const auto process = setup_realtime_process(options.realtime_setup, options.require_realtime, std::cout);
  if (options.realtime_setup || a.timing == io::LinkTiming::kRealtime) options.realtime_pacing = true;
  const io::ScenarioDocument doc = io::load_scenario(a.scenario);
  io::StopFlag stop;
  io::stop_on_signals(stop);
  io::service::ServedScenario served = io::service::served_scenario(doc, a.run, options, std::cout);
  io::service::ServiceOptions so;
  DdsNodeArgs node = a.node;
  node.take_defaults(io::read_dds_placement(io::ConfigTable(doc.table, doc.source, "")));
  if (!a.no_checkpoints) so.state_dir = state_dir_of(a, node.axis);
  so.keep_checkpoints = a.keep;
  so.checkpoint_every_s = a.checkpoint_every_s;
  so.any_plant = a.any_plant;
  so.max_segments = a.max_segments;
  so.recording = a.recording;
  so.recording.part_bytes = static_cast<std::uint64_t>(a.record_part_mb * 1e6);
  io::service::Liveness live;
  io::service::SystemdNotifier notifier(live);
  std::cout << "service   " << served.run.name << (a.local_script.empty() ? " over DDS" : " in process")
            << (so.state_dir.empty() ? ", no checkpoints" : ", checkpoints in " + so.state_dir.string())
            << (notifier.watchdog_usec() > 0
                    ? ", systemd watchdog " + std::to_string(notifier.watchdog_usec() / 1000) + " ms"
                    : std::string())
            << "\n";
  io::service::ServiceReport report;
  if (!a.local_script.empty()) {
    const double period_s = static_cast<double>(served.run.runtime.loop.period_ns) * 1e-9;
    if (a.local_last_s > 0.0) so.segment_ticks = static_cast<std::uint64_t>(std::llround(a.local_last_s / period_s));
    io::service::MovesConfig moves;
    moves.start_m = served.start_m;
    io::service::LocalServiceAxis axis(served.plant, moves, served.run.runtime.loop.period_ns,
                                       parse_script(a.local_script, period_s));
    report = io::service::run_service(served.run, axis, so, stop, live, notifier, std::cout);
  } else {
    io::dds::NodeOptions n = controller_node_options(
        node, {a.timing, a.telemetry_every, a.phase_offset_us, a.peer_timeout_s, a.tick, a.handoff});
    n.setpoint_topic = true;
    n.enable = io::EnableMode::kRequest;
    io::dds::Controller controller(n, stop);
    std::cout << "dds       controller of axis " << n.axis << " on domain " << n.domain << ", "
              << io::name_of(io::kTimingNames, n.timing) << " plant, setpoints from ehlc_setpoint\n";
    if (!controller.exposure_warning().empty()) std::cout << "warning   " << controller.exposure_warning() << "\n";
    std::cout << std::flush;
    io::service::DdsServiceAxis axis(controller, served.description, stop);
    report = io::service::run_service(served.run, axis, so, stop, live, notifier, std::cout);
  }
  if (report.exit_code != 0) return report.exit_code;
  return stop.requested() ? io::kExitStopped : 0;
}

}  // namespace

Command add_serve_command(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "serve", "Serve a run as a service: segments on `ehlc axis enable`, learning kept across them (docs/deploy.md)");
  add_options(*cmd, *args);
  return {cmd, [args] { return serve(*args); }};
}

}  // namespace ehlc::cli
