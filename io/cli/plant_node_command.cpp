// `ehlc plant-node [SCENARIO]`: the simulated actuator as a DDS participant (io/nodes/plant_node.h).
#include <iostream>
#include <memory>

#include "commands.h"
#include "dds_options.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/files/names.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/nodes/plant_node.h"
#include "realtime_options.h"

namespace ehlc::cli {
namespace {

struct PlantNodeArgs {
  io::PlantNodeOptions node;
  DdsNodeArgs dds;
  std::string scenario;
  bool default_scenario = false;
};

int run(PlantNodeArgs& a) {
  if (!a.scenario.empty() || a.default_scenario) {
    const io::ScenarioDocument doc = io::load_scenario(a.scenario);
    a.dds.take_defaults(io::read_dds_placement(io::ConfigTable(doc.table, doc.source, "")));
  }
  // Before any thread (the signal thread, Cyclone's) exists, as the controller's `--rt`.
  a.node.realtime = a.node.realtime || a.node.require_realtime;
  const auto realtime = setup_realtime_process(a.node.realtime, a.node.require_realtime, std::cout);
  io::StopFlag stop;
  io::stop_on_signals(stop);  // before any thread starts
  io::PlantNodeOptions o = a.node;
  o.domain = static_cast<dds_domainid_t>(a.dds.domain);
  o.axis = static_cast<std::uint16_t>(a.dds.axis);
  o.max_seconds = a.dds.max_seconds;
  o.scenario = a.scenario;
  o.embedded_scenario = a.default_scenario;
  std::cout << "ehlc plant-node: the simulated actuator, axis " << o.axis << " on DDS domain " << o.domain << "\n";
  return io::run_plant_node(o, stop, std::cout);
}

}  // namespace

Command add_plant_node_command(CLI::App& app) {
  auto a = std::make_shared<PlantNodeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "plant-node", "Run the simulated actuator as a DDS participant: state out, commands in (docs/dds.md)");
  CLI::Option* scenario = cmd->add_option("scenario", a->scenario,
                                          "Serve the runs of this scenario (TOML), checked against the controller's")
                              ->check(CLI::ExistingFile);
  CLI::Option* embedded =
      cmd->add_flag("--default-scenario", a->default_scenario, "Serve the runs of the embedded default scenario");
  cmd->add_option("--time-scale", a->node.time_scale, "As the controller's `ehlc run --time-scale`")
      ->check(io::FiniteRange(1e-3, 1.0));
  CLI::Option* params =
      cmd->add_option("--params", a->node.params, "Without a scenario: the plant file (default: the embedded lab rig)")
          ->check(CLI::ExistingFile);
  cmd->add_option("--period-us", a->node.period_us, "Without a scenario: the period")
      ->check(io::FiniteRange(10.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--initial-position-m", a->node.initial_position_m, "Without a scenario: y at tick 0")
      ->check(io::FiniteRange(0.0, 10.0))
      ->capture_default_str();
  add_choice(*cmd, "--timing", a->node.timing, io::kTimingNames,
             "stepped: one period per command (deterministic); realtime: its own clock");
  cmd->add_option("--watchdog-periods", a->node.watchdog_periods,
                  "Realtime: no command for this many periods -> hold (pump speed 0) and an event")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--peer-timeout", a->node.peer_timeout_s,
                  "Seconds to wait for the controller's endpoints and commands")
      ->check(io::FiniteRange(0.1, 3600.0))
      ->capture_default_str();
  cmd->add_option("--latency-out", a->node.latency_out, "Write the round-trip times (state out -> command in) as JSON");
  cmd->add_option("--drive", a->node.drive,
                  "The drive's own limits, a [drive] table (window, speed, braking, commands; docs/dds.md); "
                  "default: from the plant's parameters")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--service", a->node.service,
                "A service's plant (`ehlc serve`): segments without end against one actuator, each from where the "
                "last left the piston");
  cmd->add_option("--clock-ppm", a->node.clock_ppm,
                  "Realtime: the plant's clock runs this many ppm fast (negative: slow), as another machine's")
      ->check(io::FiniteRange(-500.0, 500.0));  // within the sequence checks' 1000 ppm (sequence_check.h)
  cmd->add_option("--clock-offset-s", a->node.clock_offset_s,
                  "Realtime: the plant's clock starts this many seconds ahead of this machine's")
      ->check(io::FiniteRange(-1e7, 1e7));
  cmd->add_flag("--rt", a->node.realtime,
                "The real-time setup: mlockall, the node's loop at SCHED_FIFO 62, Cyclone's receive threads at 65 "
                "(docs/deploy.md)");
  cmd->add_flag("--require-rt", a->node.require_realtime,
                "As --rt, and any refused setting is an error (exit 7) before the first run");
  add_dds_node_options(*cmd, a->dds);
  scenario->excludes(params)->excludes(embedded);
  embedded->excludes(params);
  return {cmd, [a] { return run(*a); }};
}

}  // namespace ehlc::cli
