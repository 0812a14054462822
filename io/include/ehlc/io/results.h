// `ehlc results`: runs every experiment scenario of a directory and writes the results table
// (docs/results.md): what the paper reports beside what this project measures, the targets,
// and the load-pressure comparison.
#pragma once

#include <filesystem>
#include <ostream>

#include "ehlc/io/experiment.h"

namespace ehlc::io {

struct ResultsOptions {
  std::filesystem::path scenarios_dir = "scenarios";
  std::filesystem::path out_dir = "out/results";
  std::filesystem::path table = "docs/results.md";
  ExperimentOptions experiment;  ///< out_dir is set per scenario
};

/// Validates every scenario file first (nothing runs if one is bad), runs them in name order,
/// writes the table. Returns false when a target does not hold (the table says which).
bool run_results(const ResultsOptions& options, std::ostream& out);

}  // namespace ehlc::io
