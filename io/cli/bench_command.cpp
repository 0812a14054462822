// `ehlc bench latency`: the latency and jitter benchmark of the real loop beside cyclictest, for
// a user on their own machine (io/tools/latency_bench.h); bench/bench_latency.cpp runs the same.
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "latency_bench_cli.h"

namespace ehlc::cli {

Command add_bench_command(CLI::App& app) {
  auto o = std::make_shared<io::latency_bench::Options>();
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks of the controller on this machine");
  bench->require_subcommand(1);
  CLI::App* latency = bench->add_subcommand(
      "latency",
      "The fast loop's wake-up latency and jitter beside cyclictest's, interleaved, quiet and under stress-ng "
      "(as root; exit 7 when the real-time setup is refused)");
  io::latency_bench::add_options(*latency, *o);
  return {bench, [o] {
            o->plot_dir = plot_dir();
            o->ehlc_program = std::filesystem::read_symlink("/proc/self/exe");  // --dds: ehlc plant-node
            return io::latency_bench::run_command(*o, std::cout);
          }};
}

}  // namespace ehlc::cli
