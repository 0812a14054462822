// `ehlc plot DIR`: each run's figure drawn again from its figure.json (an offline run's
// directory, or a recording made with --no-plots).
#include <iostream>
#include <memory>

#include "commands.h"
#include "ehlc/io/base/plot_script.h"

namespace ehlc::cli {
namespace {

struct PlotArgs {
  std::string dir;
};

int run(const PlotArgs& a) {
  (void)io::plot_run_figures(a.dir, plot_dir(), std::cout);
  return 0;
}

}  // namespace

Command add_plot_command(CLI::App& app) {
  auto a = std::make_shared<PlotArgs>();
  CLI::App* cmd = app.add_subcommand("plot", "Draw DIR/<run>/figure.png from DIR/<run>/figure.json for every run");
  cmd->add_option("dir", a->dir, "A scenario's output directory (out/<scenario>) or a recording")
      ->required()
      ->check(CLI::ExistingDirectory);
  return {cmd, [a] { return run(*a); }};
}

}  // namespace ehlc::cli
