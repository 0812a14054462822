// `ehlc model info FILE` and `ehlc model export-fll FILE [-o OUT]`: saved rule bases.
#include <iostream>
#include <memory>

#include "commands.h"
#include "ehlc/io/files/model_file.h"

namespace ehlc::cli {
namespace {

struct ModelArgs {
  std::string path;
  std::string fll_out;  ///< empty or "-": standard output
  CLI::App* info = nullptr;
  CLI::App* export_fll = nullptr;
};

void add_subcommands(CLI::App& cmd, ModelArgs& a) {
  cmd.require_subcommand(1);
  a.info = cmd.add_subcommand("info", "Describe a saved rule base");
  a.info->add_option("file", a.path, "Rule base file (.ehlc)")->required()->check(CLI::ExistingFile);
  a.export_fll = cmd.add_subcommand("export-fll", "Write a rule base as fuzzylite FLL");
  a.export_fll->add_option("file", a.path, "Rule base file (.ehlc)")->required()->check(CLI::ExistingFile);
  a.export_fll->add_option("-o,--out", a.fll_out, "Output file (default: standard output)");
}

int run(const ModelArgs& a) {
  if (a.info->parsed()) io::describe_model_file(a.path, std::cout);
  if (a.export_fll->parsed()) io::export_model_fll(a.path, a.fll_out, std::cout, std::cerr);
  return 0;
}

}  // namespace

Command add_model_command(CLI::App& app) {
  auto args = std::make_shared<ModelArgs>();
  CLI::App* cmd = app.add_subcommand("model", "Inspect and convert saved rule bases");
  add_subcommands(*cmd, *args);
  return {cmd, [args] { return run(*args); }};
}

}  // namespace ehlc::cli
