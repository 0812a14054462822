// `ehlc plant [--params FILE] [-o DIR]`: the simulated actuator's characterisation.
#include <iostream>
#include <memory>

#include "commands.h"
#include "ehlc/io/base/output_dir.h"
#include "ehlc/io/experiments/plant_characterisation.h"

namespace ehlc::cli {
namespace {

struct PlantArgs {
  std::string params;  ///< empty: the embedded lab-rig
  std::string out_dir = "out/plant";
  bool no_plots = false;
};

void add_options(CLI::App& cmd, PlantArgs& a) {
  cmd.add_option("--params", a.params, "Plant parameter file (default: embedded scenarios/plant/lab-rig.toml)")
      ->check(CLI::ExistingFile);
  cmd.add_option("-o,--out", a.out_dir, "Output directory")->capture_default_str();
  cmd.add_flag("--no-plots", a.no_plots, "Write the CSV files only");
}

int run(const PlantArgs& a) {
  const io::PlantConfig plant = io::load_plant(a.params);
  const std::string source = a.params.empty() ? "embedded lab-rig" : a.params;
  io::check_characterisation(plant, source + ": ");  // at every load it runs, before anything is written
  std::cout << "ehlc plant: " << source << "\n";
  io::OutputDir output(a.out_dir, "plant");  // written whole, replacing the previous (output_dir.h)
  io::characterise_plant(plant, {output.staging(), plot_dir() / "plant_figures.py", !a.no_plots, a.out_dir}, std::cout);
  output.commit();
  return 0;
}

}  // namespace

Command add_plant_command(CLI::App& app) {
  auto args = std::make_shared<PlantArgs>();
  CLI::App* cmd =
      app.add_subcommand("plant", "Characterise the simulated actuator: dead-zone, v x omega, drift, P-only sine");
  add_options(*cmd, *args);
  return {cmd, [args] { return run(*args); }};
}

}  // namespace ehlc::cli
