// A scenario file from its text to its outputs, as `ehlc run` and `ehlc results` take it:
// read and parsed (or the embedded default, scenarios/fig23-25-incomplete-sine.toml), then run
// by its kind, the engine demo or one of the experiments.
#pragma once

#include <toml++/toml.h>

#include <filesystem>
#include <iosfwd>
#include <string>

#include "ehlc/io/experiments/experiment.h"

namespace ehlc::io {

/// A scenario file, parsed.
struct ScenarioDocument {
  std::string source;     ///< the path as given, or "embedded scenario 'NAME'": errors name it
  bool embedded = false;  ///< the default compiled into the program
  std::string text;       ///< the file as read
  toml::table table;
  std::filesystem::path base_dir;  ///< the file's directory (the working directory for the embedded one)
};

/// Reads and parses `path`, or the embedded default when it is empty. Throws ConfigError "cannot
/// open scenario PATH", or one with the position of a syntax error.
ScenarioDocument load_scenario(const std::filesystem::path& path);

/// Runs the scenario into `out_dir` (empty: out/<scenario name>) and reports to `out`. An
/// engine demo refuses the experiment options' time scale and real-time pacing.
void run_scenario(const ScenarioDocument& doc, const std::filesystem::path& out_dir, ExperimentOptions options,
                  std::ostream& out);

}  // namespace ehlc::io
