// Private to io/tools/src (the latency benchmark's pieces): where the tools it runs beside our
// loop (cyclictest, stress-ng, the plant node) write, how they are started, and their logs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "ehlc/io/base/process.h"

namespace ehlc::io::latency_bench {

/// A temporary directory for the tools' output, removed at the end.
class WorkDir {
 public:
  /// Throws std::runtime_error when it cannot be made.
  WorkDir();
  WorkDir(const WorkDir&) = delete;
  WorkDir& operator=(const WorkDir&) = delete;
  WorkDir(WorkDir&&) = delete;
  WorkDir& operator=(WorkDir&&) = delete;
  ~WorkDir();
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
};

/// A tool run beside the benchmark, its output in `log`. It gets a process group of its own, so
/// that a terminal's SIGINT reaches this process alone and the tool is stopped in order, and
/// SIGINT and SIGTERM unblocked (our threads block them for the signal thread, stop_on_signals).
ChildProcess start_tool(std::vector<std::string> argv, const std::filesystem::path& log);

/// The last lines of a tool's log, each on a line of its own, for an error that quotes it.
std::string log_tail(const std::filesystem::path& log);

}  // namespace ehlc::io::latency_bench
