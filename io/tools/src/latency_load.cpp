// The latency benchmark's load, stress-ng (latency_load.h).
#include "latency_load.h"

#include <chrono>
#include <cmath>
#include <csignal>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "latency_setup.h"
#include "latency_work_dir.h"

namespace ehlc::io::latency_bench {
namespace {

constexpr double kLoadSettleSeconds = 1.0;  // stress-ng's workers running before the first block

// Two CPU workers on our two CPUs.
std::vector<std::string> load_command() {
  return {kLoadProgram, "--cpu", "2", "--taskset", std::to_string(kSlowCpu) + "," + std::to_string(kFast.cpu)};
}
std::vector<std::string> with_timeout(std::vector<std::string> argv, double seconds) {
  argv.emplace_back("--timeout");
  argv.push_back(std::to_string(static_cast<long>(std::ceil(seconds))) + "s");
  return argv;
}

}  // namespace

std::string load_text() {
  std::string s;
  for (const std::string& a : load_command()) s += (s.empty() ? "" : " ") + a;
  return s + " (normal priority)";
}

LoadGenerator::LoadGenerator(const std::filesystem::path& work, double seconds_needed)
    : log_(work / "stress-ng.log"), process_(start_tool(with_timeout(load_command(), seconds_needed + 60.0), log_)) {
  std::this_thread::sleep_for(std::chrono::duration<double>(kLoadSettleSeconds));
  if (const std::optional<ExitStatus> status = process_.wait_for(std::chrono::milliseconds(0))) {
    throw std::runtime_error("stress-ng ended at once (exit status " + std::to_string(status->code) +
                             "):" + log_tail(log_));
  }
}

LoadGenerator::~LoadGenerator() { (void)process_.stop(SIGTERM, std::chrono::seconds(5)); }

void LoadGenerator::check_running() {
  if (const std::optional<ExitStatus> status = process_.wait_for(std::chrono::milliseconds(0))) {
    throw std::runtime_error("stress-ng ended during the loaded blocks (exit status " + std::to_string(status->code) +
                             "):" + log_tail(log_));
  }
}

}  // namespace ehlc::io::latency_bench
