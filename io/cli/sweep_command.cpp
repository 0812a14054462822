// `ehlc sweep [SCENARIO]`: one controller over a grid of operating points (io/experiments/sweep.h); each
// axis from the command line, or all of them from a TOML file's [sweep].
#include <iostream>
#include <memory>

#include "commands.h"
#include "ehlc/io/experiments/sweep.h"
#include "ehlc/io/files/names.h"

namespace ehlc::cli {
namespace {

struct SweepArgs {
  std::string scenario = "scenarios/eval/sine.toml";
  std::string grid;
  std::vector<double> load_kg, accumulator_bar, temperature_c, amplitude_mm, frequency_hz;
  std::vector<std::string> references;
  std::string out_dir = "out/sweep";
  unsigned jobs = 0;
  bool no_plots = false;
};

void add_options(CLI::App& cmd, SweepArgs& a) {
  cmd.add_option("scenario", a.scenario, "The base: a control scenario whose training and controller each point runs")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  cmd.add_option("--grid", a.grid, "A TOML file whose [sweep] gives the axes (the flags below override it)")
      ->check(CLI::ExistingFile);
  const io::FiniteRange any(-1e12, 1e12);  // each axis's own range is checked with the grid
  cmd.add_option("--load-kg", a.load_kg, "Added loads, kg (default 0,40,80)")->delimiter(',')->check(any);
  cmd.add_option("--accumulator-bar", a.accumulator_bar, "Accumulator charges, bar (default 32,40)")
      ->delimiter(',')
      ->check(any);
  cmd.add_option("--temperature-c", a.temperature_c, "Oil temperatures, C (default 25,45)")->delimiter(',')->check(any);
  cmd.add_option("--reference", a.references, "Reference kinds: sine, triangle (default both)")
      ->delimiter(',')
      ->check(CLI::IsMember({"sine", "triangle"}));
  cmd.add_option("--amplitude-mm", a.amplitude_mm, "Reference amplitudes, mm (default 50)")->delimiter(',')->check(any);
  cmd.add_option("--frequency-hz", a.frequency_hz, "Reference frequencies, Hz (default 0.1)")
      ->delimiter(',')
      ->check(any);
  cmd.add_option("-o,--out", a.out_dir, "Output directory")->capture_default_str();
  cmd.add_option("-j,--jobs", a.jobs, "Points run at once (default: one per core)")->check(CLI::Range(1U, 1024U));
  cmd.add_flag("--no-plots", a.no_plots, "Write the tables, no heat map");
}

int run(const SweepArgs& a) {
  io::SweepOptions o;
  o.scenario = a.scenario;
  o.out_dir = a.out_dir;
  if (!a.grid.empty()) o.grid = io::read_sweep_grid(a.grid, o.grid);
  if (!a.load_kg.empty()) o.grid.load_kg = a.load_kg;
  if (!a.accumulator_bar.empty()) o.grid.accumulator_bar = a.accumulator_bar;
  if (!a.temperature_c.empty()) o.grid.temperature_c = a.temperature_c;
  if (!a.amplitude_mm.empty()) o.grid.amplitude_mm = a.amplitude_mm;
  if (!a.frequency_hz.empty()) o.grid.frequency_hz = a.frequency_hz;
  if (!a.references.empty()) {
    o.grid.references.clear();
    for (const std::string& r : a.references) o.grid.references.push_back(*io::value_of(io::kWaveShapeNames, r));
  }
  o.jobs = a.jobs;
  o.plots = !a.no_plots;
  o.plot_dir = plot_dir();
  io::run_sweep(o, std::cout);
  return 0;
}

}  // namespace

Command add_sweep_command(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run one controller over a grid of operating points: a table (CSV, Markdown) and a heat map");
  add_options(*cmd, *args);
  return {cmd, [args] { return run(*args); }};
}

}  // namespace ehlc::cli
