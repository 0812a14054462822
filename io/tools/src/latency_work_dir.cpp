// The latency benchmark's work directory and its tools' processes (latency_work_dir.h).
#include "latency_work_dir.h"

#include <cstdlib>

#include <stdexcept>
#include <system_error>
#include <utility>

namespace ehlc::io::latency_bench {

WorkDir::WorkDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "ehlc-bench-latency-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("cannot create a directory like " + pattern);
  path_ = pattern;
}

WorkDir::~WorkDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

ChildProcess start_tool(std::vector<std::string> argv, const std::filesystem::path& log) {
  ChildOptions c;
  c.argv = std::move(argv);
  c.log = log;
  c.own_group = true;
  c.default_signals = true;
  return ChildProcess(std::move(c));
}

std::string log_tail(const std::filesystem::path& log) {
  std::string tail;
  for (const std::string& line : last_lines(log, 5)) tail += "\n  " + line;
  return tail.empty() ? " (no output)" : tail;
}

}  // namespace ehlc::io::latency_bench
