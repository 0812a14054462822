// The "engine-demo" scenario: train a fuzzy inverse model on a generated data set, report
// what it learnt, then relearn it online after the dynamics change.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>

#include "ehlc/fuzzy/extraction.h"
#include "ehlc/fuzzy/online_learner.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/io/base/config.h"
#include "ehlc/training/datasets.h"

namespace ehlc::io {

struct EngineDemoConfig {
  std::string name;
  std::uint64_t seed = 1;
  training::Dataset function = training::Dataset::kPumpInverse;
  std::size_t train_samples = 0;
  std::size_t test_samples = 0;
  double noise_std = 0.0;
  std::vector<std::size_t> sets;
  fuzzy::ExtractionMethod method = fuzzy::ExtractionMethod::kWangMendel;
  fuzzy::NullPolicy null_policy = fuzzy::NullPolicy::kExclude;
  bool complete = true;
  double load_factor = 1.0;
  std::size_t online_samples = 0;
  fuzzy::LearningConfig learning;
};

/// Reads the scenario's tables (the [scenario] table has been read by the caller).
EngineDemoConfig read_engine_demo(const ConfigTable& root, std::string name, std::uint64_t seed);

/// Runs the demo, prints its report to `out` and writes model.ehlc, model.fll and
/// metrics.json into `dir` (created if missing), each durably (text_file.h); the report names
/// `shown_dir` (the directory `dir` will become: output_dir.h), or `dir` when it is empty.
void run_engine_demo(const EngineDemoConfig& config, const std::filesystem::path& dir, std::ostream& out,
                     const std::filesystem::path& shown_dir = {});

}  // namespace ehlc::io
