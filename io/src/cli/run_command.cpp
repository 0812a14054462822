// `ehlc run [SCENARIO.toml]`: one scenario, the embedded default when none is given.
#include <iostream>
#include <memory>

#include "commands.h"
#include "ehlc/io/scenario.h"
#include "embedded_scenarios.h"

namespace ehlc::cli {
namespace {

struct RunArgs {
  std::string scenario;  ///< empty: the embedded default
  std::string out_dir;   ///< empty: out/<scenario name>
  io::ExperimentOptions experiment;
  bool no_plots = false;
};

void add_options(CLI::App& cmd, RunArgs& a) {
  cmd.add_option("scenario", a.scenario, "Scenario file (TOML), e.g. scenarios/engine-demo.toml")
      ->check(CLI::ExistingFile);
  cmd.add_option("-o,--out", a.out_dir, "Output directory (default: out/<scenario name>)");
  cmd.add_option("--time-scale", a.experiment.time_scale, "Multiply every duration (0.1: a quick version)")
      ->check(CLI::Range(1e-3, 1.0));
  cmd.add_flag("--realtime", a.experiment.realtime_pacing, "Pace the runs in real time (default: lockstep, faster)");
  cmd.add_flag("--rt", a.experiment.realtime_setup,
               "Real-time pacing with the real-time setup: fast thread SCHED_FIFO 80 on CPU 1, mlockall");
  cmd.add_flag("--no-plots", a.no_plots, "Write the data and metrics, no figures");
}

int run(const RunArgs& a) {
  io::ExperimentOptions options = a.experiment;
  options.plots = !a.no_plots;
  options.plot_dir = plot_dir();
  const io::ScenarioDocument doc = io::load_scenario(a.scenario);
  io::run_scenario(doc, a.out_dir, options, std::cout);
  return 0;
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", std::string("Run a scenario (default: the embedded scenario ") + io::kDefaultScenarioName + ")");
  add_options(*cmd, *args);
  return {cmd, [args] { return run(*args); }};
}

}  // namespace ehlc::cli
