// Private to io/tools/src (the latency benchmark's pieces): the load, two CPU workers of
// stress-ng on our two CPUs at normal priority.
#pragma once

#include <filesystem>
#include <string>

#include "ehlc/io/base/process.h"

namespace ehlc::io::latency_bench {

inline constexpr const char* kLoadProgram = "stress-ng";

/// `stress-ng --cpu 2 --taskset 0,1 (normal priority)`, for the settings and the JSON.
std::string load_text();

/// The load while it lives, stopped with its workers when it ends; its --timeout (the time the
/// blocks need and a minute) a net should this process be killed outright.
class LoadGenerator {
 public:
  /// Starts it for `seconds_needed` and a minute, and lets its workers settle; throws
  /// std::runtime_error, quoting its log, when it ends at once.
  LoadGenerator(const std::filesystem::path& work, double seconds_needed);
  LoadGenerator(const LoadGenerator&) = delete;
  LoadGenerator& operator=(const LoadGenerator&) = delete;
  LoadGenerator(LoadGenerator&&) = delete;
  LoadGenerator& operator=(LoadGenerator&&) = delete;
  ~LoadGenerator();
  /// Throws when stress-ng has ended: the blocks after it would not have been loaded.
  void check_running();

 private:
  std::filesystem::path log_;
  ChildProcess process_;
};

}  // namespace ehlc::io::latency_bench
