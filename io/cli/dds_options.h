// The options every DDS node of the command line takes: the domain, the axis (both defaulting
// to the scenario's [dds]), the wall-clock limit.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>

#include "cli_checks.h"
#include "ehlc/io/experiments/experiment.h"

namespace ehlc::cli {

struct DdsNodeArgs {
  int domain = 0;
  int axis = 1;
  double max_seconds = 0.0;
  CLI::Option* domain_option = nullptr;
  CLI::Option* axis_option = nullptr;

  /// The scenario's [dds] where the command line did not say.
  void take_defaults(const io::DdsPlacement& p) {
    if (p.domain && domain_option->count() == 0) domain = *p.domain;
    if (p.actuator && axis_option->count() == 0) axis = *p.actuator;
  }
};

inline void add_dds_node_options(CLI::App& cmd, DdsNodeArgs& a) {
  a.domain_option = cmd.add_option("--domain", a.domain, "DDS domain id (default: the scenario's [dds], else 0)")
                        ->check(CLI::Range(0, 232))
                        ->capture_default_str();
  a.axis_option = cmd.add_option("--actuator", a.axis, "Actuator id, the axis (default: the scenario's [dds], else 1)")
                      ->check(CLI::Range(0, 65535))
                      ->capture_default_str();
  cmd.add_option("--max-seconds", a.max_seconds, "Stop after this many wall-clock seconds (0: no limit)")
      ->check(io::FiniteRange(0.0, 1e7));
}

}  // namespace ehlc::cli
