// run_plot_script: a figure script run with the system's Python, its failure named.
#include "ehlc/io/plot_script.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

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
  // NOLINTNEXTLINE(concurrency-mt-unsafe): figures are drawn between runs, when no other thread runs
  if (std::system(cmd.c_str()) != 0) {
    throw std::runtime_error("plotting failed (" + cmd +
                             "); is python3-matplotlib installed? (./setup.sh installs it)");
  }
}

}  // namespace ehlc::io
