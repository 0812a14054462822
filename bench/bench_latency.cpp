// The latency and jitter benchmark of the real loop beside cyclictest (io/tools/latency_bench.h): the
// same command as `ehlc bench latency`, with the same options, as a bench program. It ends with
// its figure lines, `figure loop_p99_over_cyclictest_1khz_quiet 1.07 x`, ... (three per rate x
// load condition). As root: without the real-time setup it refuses (exit 7) before measuring.
//
// Usage: ehlc_bench_latency [--minutes M] [--pairs N] [--rates 1000,10000] [--loads quiet,loaded]
//                           [--block-seconds S] [--out DIR] [--dds [--domain D]]
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>

#include "ehlc/rt/realtime_setup.h"
#include "latency_bench_cli.h"

namespace {

constexpr int kExitRealtimeRefused = 7;  // as ehlc's (io/cli/main.cpp)

// The figure scripts: $EHLC_PLOT_DIR, or io/plots of the source tree (as ehlc's cli::plot_dir()).
std::filesystem::path plot_dir() {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): read by the main thread before any other starts
  const char* env = std::getenv("EHLC_PLOT_DIR");
  return env != nullptr ? std::filesystem::path(env) : std::filesystem::path(EHLC_PLOT_DIR);
}

// Parses the command line and runs the benchmark.
int run(int argc, char** argv) {
  CLI::App app{"The fast loop's wake-up latency and jitter beside cyclictest's, in interleaved blocks"};
  ehlc::io::latency_bench::Options options;
  ehlc::io::latency_bench::add_options(app, options);
  CLI11_PARSE(app, argc, argv);
  options.plot_dir = plot_dir();
  options.ehlc_program = EHLC_PROGRAM;  // --dds: the plant node is `ehlc plant-node`
  return ehlc::io::latency_bench::run_command(options, std::cout);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const ehlc::rt::RealtimeRefused& e) {
    std::cerr << "ehlc_bench_latency: error: " << e.what() << "\n";
    return kExitRealtimeRefused;
  } catch (const std::exception& e) {
    std::cerr << "ehlc_bench_latency: error: " << e.what() << "\n";
  }
  return 1;
}
