// `ehlc results`: every experiment scenario, and the results table; exit code 2 when a target
// does not hold. `ehlc results --from DIR`: the table of runs already on disk, printed, or of a
// service's recording (io/service/recording.h).
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/experiments/results.h"
#include "ehlc/io/service/recording.h"

namespace ehlc::cli {
namespace {

struct ResultsArgs {
  std::string scenarios = "scenarios";
  std::string out_dir = "out/results";
  std::string table = "docs/results.md";
  double time_scale = 1.0;
  bool no_plots = false;
  io::ExperimentOptions experiment;  ///< the memory budget
  std::string from;
  double settle_s = 60.0;
  unsigned jobs = 0;
  CLI::Option* table_option = nullptr;
  CLI::Option* settle_option = nullptr;
};

void add_options(CLI::App& cmd, ResultsArgs& a) {
  CLI::Option* scenarios = cmd.add_option("--scenarios", a.scenarios, "Directory of scenario files")
                               ->check(CLI::ExistingDirectory)
                               ->capture_default_str();
  CLI::Option* out = cmd.add_option("-o,--out", a.out_dir, "Output directory of the runs")->capture_default_str();
  a.table_option = cmd.add_option("--table", a.table, "The Markdown table to write (with --from: default printed)")
                       ->capture_default_str();
  CLI::Option* scale = cmd.add_option("--time-scale", a.time_scale, "Multiply every duration (0.1: a quick version)")
                           ->check(io::FiniteRange(1e-3, 1.0));
  CLI::Option* plots = cmd.add_flag("--no-plots", a.no_plots, "Write the data and metrics, no figures");
  add_memory_budget_option(cmd, a.experiment);
  CLI::Option* jobs = cmd.add_option("-j,--jobs", a.jobs,
                                     "Scenarios run at once (default: one per core; the same output at any number)")
                          ->check(CLI::Range(1U, 1024U));
  cmd.add_option("--from", a.from,
                 "Run nothing: the table of the runs under DIR (out/<scenario>, a recording, or a folder of them)")
      ->check(CLI::ExistingDirectory)
      ->excludes(scenarios)
      ->excludes(out)
      ->excludes(scale)
      ->excludes(plots)
      ->excludes(jobs);
  a.settle_option =
      cmd.add_option("--settle", a.settle_s,
                     "With --from a service's recording: seconds after each segment began to run its error is settled")
          ->check(io::FiniteRange(0.0, 1e9))
          ->capture_default_str();
}

// `--from DIR` where DIR is a service's recording (`ehlc serve --record DIR`): its segments.
int recording_results(const ResultsArgs& a) {
  const io::service::Recording rec = io::service::read_recording(a.from, a.settle_s);
  std::ostringstream md;
  io::service::write_recording_table(rec, md);
  if (a.table_option->count() == 0) {
    std::cout << md.str();
    return 0;
  }
  io::write_text_file_atomically(a.table, md.str());
  std::cout << "wrote " << a.table << " (" << rec.segments.size() << " segments of " << rec.rows << " rows)\n";
  return 0;
}

int run(const ResultsArgs& a) {
  if (!a.from.empty() && io::service::is_recording(a.from)) return recording_results(a);
  if (a.settle_option->count() > 0) {
    throw io::ConfigError("--settle: only with --from a service's recording (part-NNNNNN folders); " +
                          (a.from.empty() ? std::string("no --from") : a.from + " is none"));
  }
  io::ResultsOptions options;
  options.scenarios_dir = a.scenarios;
  options.out_dir = a.out_dir;
  options.table = a.table;
  options.experiment.memory_budget_bytes = a.experiment.memory_budget_bytes;
  options.experiment.time_scale = a.time_scale;
  options.experiment.plots = !a.no_plots;
  options.experiment.plot_dir = plot_dir();
  options.from = a.from;
  options.jobs = a.jobs;
  if (!a.from.empty() && a.table_option->count() == 0) options.table.clear();  // printed
  return io::run_results(options, std::cout) ? 0 : 2;
}

}  // namespace

Command add_results_command(CLI::App& app) {
  auto args = std::make_shared<ResultsArgs>();
  CLI::App* cmd =
      app.add_subcommand("results", "Run every experiment scenario and write the results table (docs/results.md)");
  add_options(*cmd, *args);
  return {cmd, [args] { return run(*args); }};
}

}  // namespace ehlc::cli
