// The options every DDS node of the command line takes: the domain, the axis, the wall-clock
// limit.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>

namespace ehlc::cli {

struct DdsNodeArgs {
  int domain = 0;
  int axis = 1;
  double max_seconds = 0.0;
};

inline void add_dds_node_options(CLI::App& cmd, DdsNodeArgs& a) {
  cmd.add_option("--domain", a.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  cmd.add_option("--actuator", a.axis, "Actuator id (the axis)")->check(CLI::Range(0, 65535))->capture_default_str();
  cmd.add_option("--max-seconds", a.max_seconds, "Stop after this many wall-clock seconds (0: no limit)")
      ->check(CLI::Range(0.0, 1e7));
}

}  // namespace ehlc::cli
