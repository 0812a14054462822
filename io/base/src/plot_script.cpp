// run_plot_script: a figure script run with the system's Python, its failure named; and the
// figures of every run of a directory drawn again.
#include "ehlc/io/base/plot_script.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace ehlc::io {
namespace {

std::string quoted(const std::filesystem::path& p) {  // for the shell, single quotes
  std::string s = "'";
  for (const char c : p.string()) s += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return s + "'";
}

}  // namespace

void run_plot_script(const std::filesystem::path& script, const std::filesystem::path& argument) {
  const std::string cmd = "/usr/bin/python3 " + quoted(script) + " " + quoted(argument);
  // NOLINTNEXTLINE(concurrency-mt-unsafe): glibc's system() is MT-Safe (system(3)); one figure at a time, one thread
  if (std::system(cmd.c_str()) != 0) {
    throw std::runtime_error("plotting failed (" + cmd +
                             "); is python3-matplotlib installed? (./setup.sh installs it)");
  }
}

std::size_t plot_run_figures(const std::filesystem::path& dir, const std::filesystem::path& plot_dir,
                             std::ostream& out) {
  std::vector<std::filesystem::path> specs;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_directory() && std::filesystem::is_regular_file(entry.path() / "figure.json")) {
      specs.push_back(entry.path() / "figure.json");
    }
  }
  if (specs.empty())
    throw std::runtime_error("no run in " + dir.string() + " has a figure.json (DIR/<run>/figure.json)");
  std::sort(specs.begin(), specs.end());
  for (const std::filesystem::path& spec : specs) {
    run_plot_script(plot_dir / "experiment_figure.py", spec);
    out << "plot      " << (spec.parent_path() / "figure.png").string() << "\n";
  }
  return specs.size();
}

}  // namespace ehlc::io
