// `ehlc record --out DIR`: the controller's runs of one axis, recorded over DDS into the files
// an offline run writes (io/nodes/recorder.h).
#include <iostream>
#include <memory>

#include "commands.h"
#include "dds_options.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/nodes/recorder.h"

namespace ehlc::cli {
namespace {

struct RecordArgs {
  std::string out_dir;
  DdsNodeArgs dds;
  std::uint32_t runs = 0;
  bool no_plots = false;
};

int run(const RecordArgs& a) {
  io::StopFlag stop;
  io::stop_on_signals(stop);  // before any thread starts
  io::dds::RecordOptions o;
  o.domain = static_cast<dds_domainid_t>(a.dds.domain);
  o.axis = static_cast<std::uint16_t>(a.dds.axis);
  o.max_seconds = a.dds.max_seconds;
  o.out_dir = a.out_dir;
  o.runs = a.runs;
  o.plots = !a.no_plots;
  o.plot_dir = plot_dir();
  return io::dds::record(o, stop, std::cout);
}

}  // namespace

Command add_record_command(CLI::App& app) {
  auto a = std::make_shared<RecordArgs>();
  CLI::App* cmd = app.add_subcommand(
      "record", "Record the controller's runs over DDS into an offline run's files: DIR/<run>/ (docs/dds.md)");
  cmd->add_option("-o,--out", a->out_dir, "Output directory")->required();
  cmd->add_option("--runs", a->runs, "Stop after this many runs (default: after the controller's last run)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-plots", a->no_plots, "Write the data and metrics, no figures");
  add_dds_node_options(*cmd, a->dds);
  return {cmd, [a] { return run(*a); }};
}

}  // namespace ehlc::cli
