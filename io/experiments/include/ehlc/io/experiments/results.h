// `ehlc results`: runs every experiment scenario of a directory and writes the results table
// (docs/results.md): what the paper reports beside what this project measures, the targets,
// and the load-pressure comparison. `ehlc results --from DIR` makes the same table of runs
// already on disk (an offline run's out/<scenario>/, a recording, or a folder of them).
#pragma once

#include <filesystem>
#include <ostream>

#include "ehlc/io/experiments/experiment.h"

namespace ehlc::io {

struct ResultsOptions {
  std::filesystem::path scenarios_dir = "scenarios";
  std::filesystem::path out_dir = "out/results";
  std::filesystem::path table = "docs/results.md";  ///< empty: printed on `out`
  ExperimentOptions experiment;                     ///< out_dir is set per scenario
  /// Not empty: nothing is run; the table is of the scenarios' metrics.json under this folder,
  /// its own or its folders', and a target none of their runs is tagged with does not fail.
  std::filesystem::path from;
  /// Scenarios run at once, each on threads of its own; 0: one per core. The output, the
  /// metrics and the table are the same at any number (each run is deterministic by itself).
  /// Each is held to the memory budget on its own, as when one runs at a time.
  unsigned jobs = 0;
};

/// Validates every scenario file first (nothing runs if one is bad), runs them (`jobs` at a
/// time, their output in name order),
/// writes the table. Returns false when a target does not hold (the table says which).
/// With `from`, reads the metrics instead (throws ConfigError when there are none).
bool run_results(const ResultsOptions& options, std::ostream& out);

}  // namespace ehlc::io
