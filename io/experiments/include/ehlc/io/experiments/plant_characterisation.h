// The simulated actuator's characterisation (`ehlc plant`, and scenarios of kind
// "characteristic"): the static dead-zone and the v x omega characteristic at four loads, the
// drift, a P-only sine run, as CSV data and figures.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>

#include "ehlc/io/files/plant_config.h"

namespace ehlc::io {

struct CharacterisationOptions {
  std::filesystem::path out_dir;      ///< where the files are written (a staging directory: output_dir.h)
  std::filesystem::path plot_script;  ///< io/plots/plant_figures.py
  bool plots = true;
  std::filesystem::path shown_dir;  ///< the directory messages name; empty: out_dir
};

/// The rig as the characterisation runs it, checked before anything runs or is written: at each
/// of its loads, and at 60 kg through the drift (the simulator's checks: the substep against the
/// resonance, which a lighter load than the file's makes faster), its sine within the stroke.
/// Throws ConfigError prefixed with `where`.
void check_characterisation(const PlantConfig& config, const std::string& where);

/// Measures the static dead-zone and the v x omega characteristic at 0, 15, 30 and 60 kg, the
/// characteristic before and after the drift, and a P-only sine run; writes CSV files, a
/// summary.json and (with plots) the PNG figures into out_dir, each file durably
/// (text_file.h); prints a summary to `out`. `ehlc plant` gives it a staging directory
/// (output_dir.h); a scenario of kind characteristic, its own.
/// Checks the rig first (check_characterisation).
void characterise_plant(const PlantConfig& config, const CharacterisationOptions& options, std::ostream& out);

}  // namespace ehlc::io
