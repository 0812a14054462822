// The latency benchmark's peer, cyclictest (latency_cyclictest.h).
#include "latency_cyclictest.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <stdexcept>
#include <string>
#include <vector>

#include "ehlc/io/base/process.h"
#include "ehlc/io/base/text_file.h"
#include "latency_setup.h"
#include "latency_work_dir.h"

namespace ehlc::io::latency_bench {
namespace {

// cyclictest with our fast thread's settings: one thread, SCHED_FIFO 80, on CPU 1, its main
// thread on CPU 0, mlockall, the same period, `loops` wake-ups, a 1 us histogram to 5 ms as
// ours, the results as JSON.
std::vector<std::string> peer_command(std::int64_t rate_hz, std::uint64_t loops, const std::filesystem::path& json) {
  return {kPeerProgram,
          "-q",
          "-m",
          "-t",
          "1",
          "-p",
          std::to_string(kFast.priority),
          "-a",
          std::to_string(kFast.cpu),
          "--mainaffinity=" + std::to_string(kSlowCpu),
          "-i",
          std::to_string(period_ns_of(rate_hz) / 1000),
          "-h",
          std::to_string(Hist::kBins),
          "-l",
          std::to_string(loops),
          "--json=" + json.string()};
}

// cyclictest's --json: thread 0's histogram {"us": count} (up to -h), cycles, min and max in us,
// and the CPU it measured on, which must be our fast thread's.
Block read_peer_results(const std::filesystem::path& json) {
  Block b;
  b.program = Program::kCyclictest;
  try {
    const nlohmann::json doc = nlohmann::json::parse(read_text_file(json, "cyclictest's results", kDataFileMaxBytes));
    const nlohmann::json& thread = doc.at("thread").at("0");
    std::uint64_t binned = 0;
    for (const auto& [bin_us, count] : thread.at("histogram").items()) {
      const auto n = count.get<std::uint64_t>();
      b.wake.add_bin(std::stoul(bin_us), n);
      binned += n;
    }
    b.wakeups = thread.at("cycles").get<std::uint64_t>();
    if (b.wakeups < binned) {
      throw std::runtime_error("cannot read cyclictest's results " + json.string() + ": " + std::to_string(binned) +
                               " in the histogram, more than its " + std::to_string(b.wakeups) + " cycles");
    }
    b.wake.add_bin(Hist::kBins, b.wakeups - binned);  // the overflows: 5 ms and beyond
    b.wake.add_extremes(thread.at("min").get<std::uint64_t>() * 1000, thread.at("max").get<std::uint64_t>() * 1000);
    if (const int cpu = thread.at("cpu").get<int>(); cpu != kFast.cpu) {
      throw std::runtime_error("cyclictest measured on CPU " + std::to_string(cpu) + ", not on our fast thread's " +
                               std::to_string(kFast.cpu) + " (" + json.string() + ")");
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("cannot read cyclictest's results " + json.string() + ": " + e.what());
  } catch (const std::logic_error& e) {  // std::stoul
    throw std::runtime_error("cannot read cyclictest's results " + json.string() + ": " + e.what());
  }
  return b;
}

}  // namespace

std::optional<Block> run_peer_block(std::int64_t rate_hz, std::uint64_t loops, double seconds,
                                    const std::filesystem::path& work, StopFlag* stop) {
  const std::filesystem::path json = work / "cyclictest.json";
  const std::filesystem::path log = work / "cyclictest.log";
  std::filesystem::remove(json);
  ChildProcess peer = start_tool(peer_command(rate_hz, loops, json), log);
  const auto limit = std::chrono::milliseconds(static_cast<long>(seconds * 2000.0) + 30'000);
  const std::optional<ExitStatus> status = peer.wait_for(limit, stop);
  if (!status && stop != nullptr && stop->requested()) {
    (void)peer.stop(SIGINT, std::chrono::seconds(2));
    return std::nullopt;
  }
  if (!status) throw std::runtime_error("cyclictest did not finish within " + std::to_string(limit.count()) + " ms");
  if (!status->ok())
    throw std::runtime_error("cyclictest exited with status " + std::to_string(status->code) + ":" + log_tail(log));
  Block b = read_peer_results(json);
  b.ticks = loops;
  // A wake-up at least one period late missed its deadline: one period and more, in whole us.
  b.misses = b.wake.at_least(static_cast<std::uint64_t>(period_ns_of(rate_hz)));
  return b;
}

}  // namespace ehlc::io::latency_bench
