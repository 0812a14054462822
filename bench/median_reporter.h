// Shared by the Google Benchmark programs: the usual console table (without colour, so no
// escape codes end up before the figure lines), plus the median of every benchmark in ns,
// and a runner that leaves stdout flushed for the `figure` lines that follow.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

namespace ehlc::bench {

class MedianReporter : public benchmark::ConsoleReporter {
 public:
  MedianReporter() : ConsoleReporter(OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.aggregate_name != "median") continue;
      medians_ns_[r.run_name.function_name] =
          r.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r.time_unit) * 1e9;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  /// Median in ns of a benchmark function, -1 when it did not run.
  [[nodiscard]] double median_ns(const std::string& function) const {
    const auto it = medians_ns_.find(function);
    return it == medians_ns_.end() ? -1.0 : it->second;
  }

 private:
  std::map<std::string, double> medians_ns_;
};

/// Runs the registered benchmarks with the reporter; false on unrecognised arguments.
inline bool run_benchmarks(int argc, char** argv, MedianReporter& reporter) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return false;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  std::cout.flush();
  benchmark::Shutdown();
  std::fflush(stdout);
  return true;
}

}  // namespace ehlc::bench
