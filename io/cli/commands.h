// The subcommands of `ehlc` (io/cli/, one file each): each registers its options on the
// app and returns how to run it once the command line is parsed. They only turn options into
// the io library's calls; the work is the library's.
#pragma once

#include <CLI/CLI.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "cli_checks.h"
#include "ehlc/io/base/config.h"
#include "ehlc/io/experiments/experiment.h"

namespace ehlc::cli {

/// A registered subcommand: `run` returns the exit code once `app` has been parsed.
struct Command {
  CLI::App* app;
  std::function<int()> run;
};

Command add_run_command(CLI::App& app);         ///< ehlc run [SCENARIO]
Command add_results_command(CLI::App& app);     ///< ehlc results
Command add_model_command(CLI::App& app);       ///< ehlc model info | export-fll
Command add_plant_command(CLI::App& app);       ///< ehlc plant
Command add_control_command(CLI::App& app);     ///< ehlc control
Command add_topics_command(CLI::App& app);      ///< ehlc topics
Command add_plant_node_command(CLI::App& app);  ///< ehlc plant-node [SCENARIO]
Command add_echo_command(CLI::App& app);        ///< ehlc echo TOPIC
Command add_record_command(CLI::App& app);      ///< ehlc record --out DIR
Command add_plot_command(CLI::App& app);        ///< ehlc plot DIR
Command add_axis_command(CLI::App& app);        ///< ehlc axis enable|reset|stop
Command add_doctor_command(CLI::App& app);      ///< ehlc doctor
Command add_bench_command(CLI::App& app);       ///< ehlc bench latency
Command add_sweep_command(CLI::App& app);       ///< ehlc sweep [SCENARIO]
Command add_serve_command(CLI::App& app);       ///< ehlc serve [SCENARIO]
Command add_setpoint_command(CLI::App& app);    ///< ehlc setpoint POSITION

/// --memory-budget-mb: the most memory a run may need, computed before it runs (default: half
/// the physical memory; io/files/memory_budget.h).
inline CLI::Option* add_memory_budget_option(CLI::App& cmd, io::ExperimentOptions& o) {
  return cmd
      .add_option_function<std::uint64_t>(
          "--memory-budget-mb", [&o](const std::uint64_t& mb) { o.memory_budget_bytes = mb << 20U; },
          "The most memory a run may need, computed from the scenario before it runs (default: half the "
          "physical memory)")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1} << 30U));
}

/// The figure scripts: $EHLC_PLOT_DIR, or io/plots of the source tree.
std::filesystem::path plot_dir();

/// An option that takes one of the names of `names` (io/files/names.h) into `value`, whose name is
/// shown as the default; any other is refused with the valid names.
template <typename E, std::size_t N>
CLI::Option* add_choice(CLI::App& app, const std::string& flags, E& value, const io::Named<E> (&names)[N],
                        const std::string& description) {
  std::string listed;
  for (const io::Named<E>& n : names) listed += (listed.empty() ? "{" : ",") + std::string(n.name);
  const CLI::Validator one_of(
      [&names](std::string& s) {
        return io::value_of(names, s) ? std::string() : "'" + s + "' is not one of " + io::quoted_names(names);
      },
      listed + "}");
  return app
      .add_option_function<std::string>(
          flags, [&value, &names](const std::string& s) { value = *io::value_of(names, s); }, description)
      ->check(one_of)
      ->default_str(io::name_of(names, value));
}

}  // namespace ehlc::cli
