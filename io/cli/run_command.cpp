// `ehlc run [SCENARIO.toml]`: one scenario, the embedded default when none is given.
#include <algorithm>
#include <iostream>
#include <memory>

#include "checkpoint_options.h"
#include "commands.h"
#include "dds_options.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/names.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/nodes/remote_plant.h"
#include "embedded_scenarios.h"
#include "realtime_options.h"

namespace ehlc::cli {
namespace {

struct RunArgs {
  std::string scenario;  ///< empty: the embedded default
  std::string out_dir;   ///< empty: out/<scenario name>
  io::ExperimentOptions experiment;
  bool no_plots = false;
  bool dds = false;
  DdsNodeArgs node;
  io::LinkTiming timing = io::LinkTiming::kStepped;
  std::uint32_t telemetry_every = 0;
  double phase_offset_us = 200.0;
  io::TickStart tick = io::TickStart::kArrival;
  io::StateHandoff handoff = io::StateHandoff::kReceiveThread;
  double peer_timeout_s = 20.0;
  bool setpoint_topic = false;
  io::EnableMode enable = io::EnableMode::kAuto;
};

void add_options(CLI::App& cmd, RunArgs& a) {
  cmd.add_option("scenario", a.scenario, "Scenario file (TOML), e.g. scenarios/engine-demo.toml")
      ->check(CLI::ExistingFile);
  cmd.add_option("-o,--out", a.out_dir, "Output directory (default: out/<scenario name>)");
  cmd.add_option("--time-scale", a.experiment.time_scale, "Multiply every duration (0.1: a quick version)")
      ->check(io::FiniteRange(1e-3, 1.0));
  cmd.add_flag("--realtime", a.experiment.realtime_pacing, "Pace the runs in real time (default: lockstep, faster)");
  cmd.add_flag("--rt", a.experiment.realtime_setup,
               "Real-time pacing with the real-time setup: the process's (mlockall, small thread stacks, mallopt, "
               "cpu_dma_latency 0) and the fast thread's (SCHED_FIFO 80 on CPU 1), reported first");
  cmd.add_flag("--require-rt", a.experiment.require_realtime,
               "As --rt, and any refused setting is an error (exit 7) before a command is written");
  cmd.add_flag("--no-plots", a.no_plots, "Write the data and metrics, no figures");
  cmd.add_option("--run", a.experiment.only_runs, "Only these runs ([[variant]] names); default: all");
  add_memory_budget_option(cmd, a.experiment);
  add_checkpoint_options(cmd, a.experiment.checkpoint);  // one run: the scenario's only one, or --run's
}

void add_dds_options(CLI::App& cmd, RunArgs& a) {
  cmd.add_flag("--dds", a.dds,
               "Control a plant that is a DDS participant (`ehlc plant-node`) instead of simulating it");
  add_choice(cmd, "--timing", a.timing, io::kTimingNames,
             "With --dds: stepped (one period per command, deterministic) or realtime (the plant's clock)");
  cmd.add_option("--telemetry-every", a.telemetry_every,
                 "With --dds: telemetry every N ticks (default: every tick up to 1 kHz, one per ms above)")
      ->check(CLI::Range(1, 1000000));
  add_tick_options(cmd, a.tick, a.phase_offset_us, "With --dds");
  add_handoff_option(cmd, a.handoff, "With --dds");
  cmd.add_option("--peer-timeout", a.peer_timeout_s, "With --dds: seconds to wait for the plant")
      ->check(io::FiniteRange(0.1, 3600.0))
      ->capture_default_str();
  cmd.add_flag("--setpoint-topic", a.setpoint_topic,
               "With --dds: follow the setpoint topic (ehlc_setpoint), the scenario's reference until the first");
  add_choice(cmd, "--enable", a.enable, io::kEnableNames,
             "With --dds: who enables each run: auto (the controller, none after a trip or a stop) or request "
             "(an operator's `ehlc axis enable`; `ehlc axis reset` after a trip)");
  add_dds_node_options(cmd, a.node);
}

// The exit code of the runs (main.cpp): a trip in any, else a stop on request, else done; a
// checkpoint that failed to save is an error (exit 1), its run's outputs written.
int finish(const io::StopFlag& stop, const std::vector<rt::StopReport>& stops,
           const std::vector<io::CheckpointReport>& checkpoints) {
  for (const io::CheckpointReport& c : checkpoints) io::throw_if_failed(c);
  int code = 0;
  for (const rt::StopReport& r : stops) code = std::max(code, io::exit_code(r));
  if (stop.requested()) {
    std::cout << "stopped   on " << stop.why() << "\n";
    code = std::max(code, io::kExitStopped);
  }
  return code;
}

int run(const RunArgs& a) {
  io::ExperimentOptions options = a.experiment;
  options.realtime_setup = options.realtime_setup || options.require_realtime;
  // First: before the signal thread, the participant's and the runs' threads exist.
  const auto process = setup_realtime_process(options.realtime_setup, options.require_realtime, std::cout);
  options.plots = !a.no_plots;
  options.plot_dir = plot_dir();
  const io::ScenarioDocument doc = io::load_scenario(a.scenario);
  io::StopFlag stop;
  io::stop_on_signals(stop);  // before any thread starts: SIGINT, SIGTERM, SIGHUP, SIGQUIT stop the run in order
  std::vector<rt::StopReport> stops;
  std::vector<io::CheckpointReport> checkpoints;
  options.stop = &stop;
  options.stops = &stops;
  options.checkpoints = &checkpoints;
  if (!a.dds) {
    io::run_scenario(doc, a.out_dir, options, std::cout);
    return finish(stop, stops, checkpoints);
  }
  DdsNodeArgs node = a.node;
  node.take_defaults(io::read_dds_placement(io::ConfigTable(doc.table, doc.source, "")));
  io::dds::NodeOptions n = controller_node_options(
      node, {a.timing, a.telemetry_every, a.phase_offset_us, a.peer_timeout_s, a.tick, a.handoff});
  n.setpoint_topic = a.setpoint_topic;
  n.enable = a.enable;
  io::dds::Controller controller(n, stop);
  io::dds::DdsRemotePlant remote(controller);
  options.remote = &remote;
  options.progress = false;
  // A real-time plant: the lockstep runs become real-time runs, as --realtime makes them.
  if (n.timing == io::LinkTiming::kRealtime) options.realtime_pacing = true;
  std::cout << "dds       controller of axis " << n.axis << " on domain " << n.domain << ", "
            << io::name_of(io::kTimingNames, n.timing) << " plant\n";
  if (!controller.exposure_warning().empty()) std::cout << "warning   " << controller.exposure_warning() << "\n";
  std::cout << std::flush;  // the nodes are up: what tools and tests wait for
  io::run_scenario(doc, a.out_dir, options, std::cout);
  return finish(stop, stops, checkpoints);
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", std::string("Run a scenario (default: the embedded scenario ") + io::kDefaultScenarioName + ")");
  add_options(*cmd, *args);
  add_dds_options(*cmd, *args);
  return {cmd, [args] { return run(*args); }};
}

}  // namespace ehlc::cli
