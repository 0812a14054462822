// The latency benchmark's options on a CLI11 command (latency_bench.h): the one definition that
// `ehlc bench latency` (io/cli/bench_command.cpp) and ehlc_bench_latency (bench/) share, so
// that the two take the same command line. Header-only, for the programs that parse with CLI11
// (the io library does not link it).
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "cli_checks.h"
#include "ehlc/io/files/names.h"
#include "ehlc/io/tools/latency_bench.h"

namespace ehlc::io::latency_bench {

/// Registers --minutes, --pairs, --rates, --loads, --block-seconds, --out, --dds and --domain on
/// `cmd`, into `o`.
inline void add_options(CLI::App& cmd, Options& o) {
  cmd.add_option("--minutes", o.minutes,
                 "The whole run, split evenly into pairs of blocks (ours, cyclictest) over the rate x load "
                 "conditions, at least one pair each")
      ->check(io::FiniteRange(0.01, 100000.0))
      ->capture_default_str();
  cmd.add_option("--pairs", o.pairs, "Pairs of blocks per condition (overrides --minutes)")
      ->check(CLI::Range(1, 1000000));
  cmd.add_option("--rates", o.rates_hz, "Loop rates in Hz, each period a whole number of microseconds")
      ->delimiter(',')
      ->default_str("1000,10000");
  std::string listed;
  for (const auto& n : kLoadNames) listed += (listed.empty() ? "" : ",") + std::string(n.name);
  const CLI::Validator load_name(
      [](std::string& s) {
        return value_of(kLoadNames, s) ? std::string() : "'" + s + "' is not one of " + quoted_names(kLoadNames);
      },
      "{" + listed + "}");
  cmd.add_option_function<std::vector<std::string>>(
         "--loads",
         [&o](const std::vector<std::string>& names) {
           o.loads.clear();
           for (const std::string& n : names) o.loads.push_back(*value_of(kLoadNames, n));
         },
         "quiet: nothing else runs; loaded: stress-ng --cpu 2 on CPUs 0 and 1 at normal priority")
      ->delimiter(',')
      ->check(load_name)
      ->default_str(listed);
  cmd.add_option("--block-seconds", o.block_seconds,
                 "Each block's length: one for every rate, or one per rate in --rates order (10 s: 10^5 "
                 "wake-ups at 10 kHz, the least the comparison asks)")
      ->delimiter(',')
      ->check(io::FiniteRange(1.0, 86400.0))
      ->default_str("10");
  cmd.add_option("--out", o.out_dir, "Where latency.json and latency.png go")->capture_default_str();
  cmd.add_flag("--dds", o.dds,
               "Our blocks against a plant node over DDS (ehlc plant-node --timing realtime on CPU 0 at SCHED_FIFO "
               "50), with the controller node's DDS I/O thread and telemetry; figures suffixed _dds");
  cmd.add_option("--domain", o.domain, "With --dds: the DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
}

}  // namespace ehlc::io::latency_bench
