// ehlc: electro-hydraulic learning control, the command line.
//
//   ehlc run [SCENARIO.toml] [--out DIR]   run a scenario (default: the embedded one)
//   ehlc results [--table docs/results.md]  run every experiment, write the results table
//   ehlc model info FILE                   describe a saved rule base
//   ehlc model export-fll FILE [-o OUT]    convert a saved rule base to fuzzylite's FLL
//   ehlc plant [--params FILE] [--out DIR] characterise the simulated actuator, with figures
//   ehlc control [--mode M] [--seconds S]  run the control runtime against the simulated actuator
//   ehlc plant-node [SCENARIO] [--timing stepped|realtime]
//                                          the simulated actuator as a DDS participant
//   ehlc run --dds [--timing T] [--run NAME] the controller against a DDS plant
//   ehlc echo TOPIC [--json] [--actuator ID] [--count N] [--max-seconds S] [--every K] [--domain D]
//                                          print a DDS topic's samples as they arrive
//   ehlc record --out DIR [--runs N]       record the controller's runs over DDS into DIR/<run>/
//   ehlc results --from DIR                the results table of runs already on disk
//   ehlc plot DIR                          draw DIR/<run>/figure.png from each figure.json
//   ehlc axis enable|reset|stop [--actuator ID] [--domain D]
//                                          an operator's request to the controller of an axis
//   ehlc doctor [--fast-cpu N] [--json]    whether this machine can run the node in real time
//   ehlc bench latency [--minutes M] [--pairs N] [--rates 1000,10000] [--loads quiet,loaded]
//                      [--block-seconds S] [--out DIR]
//                                          the fast loop's latency beside cyclictest's (as root)
//
// Exit codes: 0 done; 1 an error ("ehlc: error: ..." on standard error); 2 a target of the
// results table does not hold; 3 `ehlc run` or `ehlc control` stopped on request (SIGINT,
// SIGTERM, --max-seconds), the axis brought to its safe stop; 4 a run tripped (the axis faulted:
// docs/runtime.md lists the trips); 5 `ehlc axis`: the controller refused the request (its answer
// says why); 6 `ehlc doctor`: an item failed (the machine cannot run the node in real time as it
// is); 7 `ehlc control` or `ehlc run` with --require-rt, or `ehlc bench latency`: a real-time
// setting was refused (the message names it), nothing commanded or measured; `ehlc bench latency`
// also 3 when SIGINT or SIGTERM stopped it (nothing written) and 1 when the tools are missing or
// the figure could not be drawn; CLI11's own (105 and up) for a command line it refuses. A lost
// write to standard output or standard error (a full disk, /dev/full) turns 0 into 1, with a
// message on standard error.
#include <CLI/CLI.hpp>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>
#include <system_error>

#include "commands.h"
#include "ehlc/rt/realtime_setup.h"
#include "realtime_options.h"

namespace ehlc::cli {
namespace {

// Parses the command line and runs the command it names.
int run(int argc, char** argv) {
  CLI::App app{"ehlc: fuzzy learning control of an electro-hydraulic actuator"};
  app.set_version_flag("--version", "ehlc 0.1.0");
  app.require_subcommand(1);
  const std::array commands = {
      add_run_command(app),     add_results_command(app), add_model_command(app), add_plant_command(app),
      add_control_command(app), add_topics_command(app),  add_echo_command(app),  add_plant_node_command(app),
      add_record_command(app),  add_plot_command(app),    add_axis_command(app),  add_doctor_command(app),
      add_bench_command(app),   add_sweep_command(app),   add_serve_command(app), add_setpoint_command(app)};
  CLI11_PARSE(app, argc, argv);
  for (const Command& c : commands) {
    if (c.app->parsed()) return c.run();
  }
  return 0;
}

}  // namespace

std::filesystem::path plot_dir() {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): read by the main thread before any other starts
  const char* env = std::getenv("EHLC_PLOT_DIR");
  return env != nullptr ? std::filesystem::path(env) : std::filesystem::path(EHLC_PLOT_DIR);
}

}  // namespace ehlc::cli

namespace {

// The command's exit code, unless standard output or standard error lost a write (a full
// disk, /dev/full, a file size limit): then 1, with a message on standard error when it can
// still take one. std::cout and std::cerr write through C's stdout and stderr (synchronised),
// so their errors are C's.
int checked_exit(int code) {
  std::cout.flush();
  errno = 0;
  const bool out_failed = std::fflush(stdout) != 0 || std::ferror(stdout) != 0 || !std::cout;
  const int out_errno = errno;
  if (out_failed) {
    std::cerr << "ehlc: error: cannot write standard output"
              << (out_errno != 0 ? ": " + std::generic_category().message(out_errno) : std::string(" (a write failed)"))
              << "\n";
  }
  std::cerr.flush();
  const bool err_failed = std::fflush(stderr) != 0 || std::ferror(stderr) != 0 || !std::cerr;
  return out_failed || err_failed ? (code == 0 ? 1 : code) : code;
}

}  // namespace

int main(int argc, char** argv) {
  // Line by line into a file, a pipe or the journal too, as on a terminal: a node's log says
  // what it is doing while it does it (std::cout writes through C's stdout, synchronised).
  (void)std::setvbuf(stdout, nullptr, _IOLBF, BUFSIZ);
  int code = 1;
  try {
    code = ehlc::cli::run(argc, argv);
  } catch (const ehlc::rt::RealtimeRefused& e) {
    std::cerr << "ehlc: error: " << e.what() << "\n";
    code = ehlc::cli::kExitRealtimeRefused;
  } catch (const std::exception& e) {
    std::cerr << "ehlc: error: " << e.what() << "\n";
  }
  return checked_exit(code);
}
