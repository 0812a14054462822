// ehlc: electro-hydraulic learning control, the command line.
//
//   ehlc run [SCENARIO.toml] [--out DIR]   run a scenario (default: the embedded one)
//   ehlc results [--table docs/results.md]  run every experiment, write the results table
//   ehlc model info FILE                   describe a saved rule base
//   ehlc model export-fll FILE [-o OUT]    convert a saved rule base to fuzzylite's FLL
//   ehlc plant [--params FILE] [--out DIR] characterise the simulated actuator, with figures
//   ehlc control [--mode M] [--seconds S]  run the control runtime against the simulated actuator
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "ehlc/io/config.h"
#include "ehlc/fuzzy/persistence.h"
#include "embedded_scenarios.h"
#include "ehlc/io/engine_demo.h"
#include "ehlc/io/experiment.h"
#include "ehlc/io/results.h"
#include "ehlc/io/control_command.h"
#include "ehlc/io/plant_command.h"

namespace {

using namespace ehlc;

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw io::ConfigError("cannot open scenario " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::filesystem::path plot_dir() {
  const char* env = std::getenv("EHLC_PLOT_DIR");
  return env != nullptr ? std::filesystem::path(env) : std::filesystem::path(EHLC_PLOT_DIR);
}

void run(const std::string& scenario_path, const std::string& out_dir, io::ExperimentOptions options) {
  const bool embedded = scenario_path.empty();
  const std::string source = embedded ? std::string("embedded scenario '") + io::kDefaultScenarioName + "'" : scenario_path;
  const std::string text = embedded ? std::string(io::kDefaultScenario) : read_text(scenario_path);
  const toml::table doc = io::ConfigTable::parse(text, source);
  const io::ConfigTable root(doc, source, "");
  const std::filesystem::path base = embedded ? std::filesystem::current_path()
                                              : std::filesystem::absolute(scenario_path).parent_path();
  const io::ScenarioMeta meta = io::read_meta(root, base);
  const std::filesystem::path dir = out_dir.empty() ? std::filesystem::path("out") / meta.name : std::filesystem::path(out_dir);
  if (meta.kind == "engine-demo") {
    if (options.time_scale != 1.0 || options.realtime_pacing || options.realtime_setup) {
      throw io::ConfigError(source + ": --time-scale, --realtime and --rt apply to experiments, not to the engine demo");
    }
    const io::EngineDemoConfig config = io::read_engine_demo(root, meta.name, meta.seed);
    root.reject_unknown_keys();
    std::cout << "ehlc run: " << meta.name << " (" << (embedded ? "embedded default" : scenario_path) << ")\n";
    io::run_engine_demo(config, dir, std::cout);
    return;
  }
  std::cout << "ehlc run: " << meta.name << " (" << (embedded ? "embedded default" : scenario_path) << ")"
            << (meta.figures.empty() ? "" : ", the paper's Fig. " + meta.figures) << "\n         " << meta.title << "\n";
  options.out_dir = dir;
  options.plot_dir = plot_dir();
  (void)io::run_experiment(root, meta, options, std::cout);
  if (meta.kind == "control") {
    std::cout << "output    " << dir.string() << "/: metrics.json, the trained models (*.ehlc); per run <run>/:\n"
              << "          figure.png, telemetry.csv, metrics.json (columns and metrics: docs/scenarios.md)\n";
  } else if (meta.kind == "model") {
    std::cout << "output    " << dir.string() << "/: figure.png, model.csv, metrics.json, the trained models (*.ehlc)\n";
  }
}

void model_info(const std::string& path) {
  const fuzzy::RuleBase rb = fuzzy::load_rule_base(path);
  std::cout << path << ": rule base, format version " << fuzzy::kRuleBaseFormatVersion << "\n";
  std::cout << "  output  " << rb.output_name() << "\n";
  for (const fuzzy::Partition& p : rb.inputs()) {
    std::cout << "  input   " << std::left << std::setw(10) << p.name() << std::right << p.size() << " sets on ["
              << p.min() << ", " << p.max() << "]" << (p.is_uniform() ? ", evenly spaced" : "") << "\n";
  }
  std::size_t interpolated = 0;
  double lo = 0.0;
  double hi = 0.0;
  bool first = true;
  for (const fuzzy::Rule& r : rb.rules()) {
    if (r.is_null()) continue;
    interpolated += (r.flags & fuzzy::kRuleInterpolated) != 0 ? 1U : 0U;
    lo = first ? r.consequent : std::min(lo, r.consequent);
    hi = first ? r.consequent : std::max(hi, r.consequent);
    first = false;
  }
  const std::size_t nulls = rb.null_count();
  std::cout << "  rules   " << rb.cell_count() << " cells: " << rb.cell_count() - nulls - interpolated << " learnt, "
            << interpolated << " interpolated, " << nulls << " null ("
            << (rb.null_policy() == fuzzy::NullPolicy::kExclude ? "left out of inference" : "concluding 0") << ")\n";
  if (!first) std::cout << "  range   consequents in [" << lo << ", " << hi << "]\n";
}

void export_fll(const std::string& path, const std::string& out) {
  const fuzzy::RuleBase rb = fuzzy::load_rule_base(path);
  const std::string name = std::filesystem::path(path).stem().string();
  const std::string fll = fuzzy::to_fll(rb, name.empty() ? "ehlc" : name);
  if (out.empty() || out == "-") {
    std::cout << fll;
    return;
  }
  std::ofstream f(out);
  f << fll;
  if (!f) throw std::runtime_error("cannot write " + out);
  std::cerr << "wrote " << out << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ehlc: fuzzy learning control of an electro-hydraulic actuator"};
  app.set_version_flag("--version", "ehlc 0.1.0");
  app.require_subcommand(1);

  std::string scenario;
  std::string out_dir;
  CLI::App* run_cmd = app.add_subcommand("run", "Run a scenario (default: the embedded engine demo)");
  run_cmd->add_option("scenario", scenario, "Scenario file (TOML), e.g. scenarios/engine-demo.toml")
      ->check(CLI::ExistingFile);
  run_cmd->add_option("-o,--out", out_dir, "Output directory (default: out/<scenario name>)");
  io::ExperimentOptions experiment;
  run_cmd->add_option("--time-scale", experiment.time_scale, "Multiply every duration (0.1: a quick version)")
      ->check(CLI::Range(1e-3, 1.0));
  run_cmd->add_flag("--realtime", experiment.realtime_pacing, "Pace the runs in real time (default: lockstep, faster)");
  run_cmd->add_flag("--rt", experiment.realtime_setup,
                    "Real-time pacing with the real-time setup: fast thread SCHED_FIFO 80 on CPU 1, mlockall");
  bool run_no_plots = false;
  run_cmd->add_flag("--no-plots", run_no_plots, "Write the data and metrics, no figures");

  io::ResultsOptions results;
  bool results_no_plots = false;
  std::string results_scenarios = "scenarios";
  std::string results_out = "out/results";
  std::string results_table = "docs/results.md";
  CLI::App* results_cmd =
      app.add_subcommand("results", "Run every experiment scenario and write the results table (docs/results.md)");
  results_cmd->add_option("--scenarios", results_scenarios, "Directory of scenario files")
      ->check(CLI::ExistingDirectory)
      ->capture_default_str();
  results_cmd->add_option("-o,--out", results_out, "Output directory of the runs")->capture_default_str();
  results_cmd->add_option("--table", results_table, "The Markdown table to write")->capture_default_str();
  results_cmd->add_option("--time-scale", results.experiment.time_scale, "Multiply every duration (0.1: a quick version)")
      ->check(CLI::Range(1e-3, 1.0));
  results_cmd->add_flag("--no-plots", results_no_plots, "Write the data and metrics, no figures");

  CLI::App* model_cmd = app.add_subcommand("model", "Inspect and convert saved rule bases");
  model_cmd->require_subcommand(1);
  std::string model_path;
  CLI::App* info_cmd = model_cmd->add_subcommand("info", "Describe a saved rule base");
  info_cmd->add_option("file", model_path, "Rule base file (.ehlc)")->required()->check(CLI::ExistingFile);
  std::string fll_out;
  CLI::App* fll_cmd = model_cmd->add_subcommand("export-fll", "Write a rule base as fuzzylite FLL");
  fll_cmd->add_option("file", model_path, "Rule base file (.ehlc)")->required()->check(CLI::ExistingFile);
  fll_cmd->add_option("-o,--out", fll_out, "Output file (default: standard output)");

  std::string plant_params;
  std::string plant_out = "out/plant";
  bool no_plots = false;
  CLI::App* plant_cmd = app.add_subcommand("plant", "Characterise the simulated actuator: dead-zone, v x omega, drift, P-only sine");
  plant_cmd->add_option("--params", plant_params, "Plant parameter file (default: embedded scenarios/plant/lab-rig.toml)")
      ->check(CLI::ExistingFile);
  plant_cmd->add_option("-o,--out", plant_out, "Output directory")->capture_default_str();
  plant_cmd->add_flag("--no-plots", no_plots, "Write the CSV files only");

  io::ControlOptions control;
  std::string control_params;
  std::string mode = "lockstep";
  double seconds = 20.0;
  double period_us = 1000.0;
  double learn_from_s = 0.0;
  bool no_learn = false;
  bool no_comp = false;
  CLI::App* control_cmd = app.add_subcommand("control", "Run the control runtime (P + fuzzy compensator, online learning) on the simulated actuator");
  control_cmd->add_option("--mode", mode, "single-thread, lockstep, realtime or legacy")
      ->check(CLI::IsMember({"single-thread", "lockstep", "realtime", "legacy"}))
      ->capture_default_str();
  control_cmd->add_option("--seconds", seconds, "Run length in plant seconds")->check(CLI::Range(0.001, 1e6))->capture_default_str();
  control_cmd->add_option("--period-us", period_us, "Control period (1000 = 1 kHz, 100 = 10 kHz)")
      ->check(CLI::Range(10.0, 1e6))
      ->capture_default_str();
  control_cmd->add_option("--batch", control.runtime.schedule.batch_ticks, "Learning batch in ticks")->check(CLI::Range(1, 4000))->capture_default_str();
  control_cmd->add_option("--lag", control.runtime.schedule.activation_lag_ticks, "Snapshot activation lag in ticks")
      ->check(CLI::Range(1, 4000))
      ->capture_default_str();
  control_cmd->add_option("--learn-from", learn_from_s, "Switch learning on at this time (s)")->check(CLI::Range(0.0, 1e6));
  control_cmd->add_flag("--no-learn", no_learn, "Keep the compensator fixed");
  control_cmd->add_flag("--no-compensation", no_comp, "The P regulator alone");
  control_cmd->add_option("--model", control.model_path, "Initial compensator h*(y_ref, v, y) (.ehlc)")->check(CLI::ExistingFile);
  control_cmd->add_option("--params", control_params, "Plant parameter file")->check(CLI::ExistingFile);
  control_cmd->add_option("--csv", control.csv_path, "Write telemetry, one row per tick");
  control_cmd->add_flag("--rt", control.realtime_setup, "Real-time setup: fast thread SCHED_FIFO 80 on CPU 1, mlockall");

  CLI11_PARSE(app, argc, argv);
  try {
    if (run_cmd->parsed()) {
      experiment.plots = !run_no_plots;
      run(scenario, out_dir, experiment);
    }
    if (results_cmd->parsed()) {
      results.scenarios_dir = results_scenarios;
      results.out_dir = results_out;
      results.table = results_table;
      results.experiment.plots = !results_no_plots;
      results.experiment.plot_dir = plot_dir();
      if (!io::run_results(results, std::cout)) return 2;
    }
    if (info_cmd->parsed()) model_info(model_path);
    if (fll_cmd->parsed()) export_fll(model_path, fll_out);
    if (control_cmd->parsed()) {
      control.runtime.loop.mode = mode == "single-thread" ? rt::Mode::kSingleThread
                             : mode == "realtime"    ? rt::Mode::kRealtime
                             : mode == "legacy"      ? rt::Mode::kLegacy
                                                     : rt::Mode::kLockstep;
      control.runtime.loop.period_ns = static_cast<std::int64_t>(period_us * 1e3);
      control.runtime.loop.ticks = static_cast<std::uint64_t>(std::llround(seconds * 1e6 / period_us));
      control.runtime.schedule.learn = !no_learn;
      if (no_comp) control.law.topology = control::Topology::kPOnly;
      control.runtime.schedule.learn_from_tick = static_cast<std::uint64_t>(std::llround(learn_from_s * 1e6 / period_us));
      std::cout << "ehlc control: P regulator + fuzzy compensator h*(y_ref, v, y) on the simulated actuator\n";
      io::run_control_command(io::load_plant(control_params), control, std::cout);
    }
    if (plant_cmd->parsed()) {
      const io::PlantConfig plant = io::load_plant(plant_params);
      const std::filesystem::path scripts = plot_dir();
      std::cout << "ehlc plant: " << (plant_params.empty() ? "embedded lab-rig" : plant_params) << "\n";
      io::run_plant_command(plant, {plant_out, scripts / "plant_figures.py", !no_plots}, std::cout);
    }
  } catch (const std::exception& e) {
    std::cerr << "ehlc: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
