// The figures the benchmarks' speed-ups are measured from: the landed release build's medians on
// this 2-core VM when issue 31 was filed, before its work (its "Why" table). Each benchmark
// prints its headline figures' ratio to them, `figure <name>_speedup_vs_baseline <x> x` (above 1:
// faster now). Another day's machine runs at a speed of its own: fuzzylite's figure, whose code
// has not changed, says by how much (`fuzzylite_speedup_vs_baseline`, in the engine's benchmark,
// beside ours in the same run).
#pragma once

#include <cstdio>

namespace ehlc::bench::baseline {

inline constexpr double kControlTickNs = 79.7;
inline constexpr double kControlTickDirectNs = 82.8;
inline constexpr double kControlTickPlNs = 89.3;
inline constexpr double kEngineInferNs = 16.7;
inline constexpr double kEngineInferIncompleteNs = 25.2;
inline constexpr double kFuzzyliteProcessNs = 254'700.0;  // 15,252x the inference's 16.7 ns
inline constexpr double kPlantSecondDefaultNs = 0.93e6;
inline constexpr double kSnapshotPublishNs = 632.0;

/// The figure line of `name`'s speed-up over its baseline; nothing when it did not run (`now_ns` <= 0).
inline void print_speedup(const char* name, double baseline_ns, double now_ns) {
  if (now_ns > 0) std::printf("figure %s_speedup_vs_baseline %.2f x\n", name, baseline_ns / now_ns);
}

}  // namespace ehlc::bench::baseline
