// The options every DDS node of the command line takes: the domain, the axis (both defaulting
// to the scenario's [dds]), the wall-clock limit.
#pragma once

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdint>

#include "cli_checks.h"
#include "commands.h"
#include "ehlc/io/experiments/experiment.h"
#include "ehlc/io/nodes/controller_node.h"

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

/// What a controller node takes from the command line (`ehlc run --dds`, `ehlc serve`): where
/// it meets its plant, how it is paced, how long it waits for it.
struct ControllerArgs {
  io::LinkTiming timing = io::LinkTiming::kStepped;
  std::uint32_t telemetry_every = 0;
  double phase_offset_us = 200.0;
  double peer_timeout_s = 20.0;
  io::TickStart tick = io::TickStart::kArrival;
  io::StateHandoff handoff = io::StateHandoff::kReceiveThread;
};

/// `--tick` and `--phase-offset-us` of a controller node (`where`: "With --dds", "Over DDS").
/// `--handoff` of a controller node (`where`: "With --dds", "Over DDS").
inline void add_handoff_option(CLI::App& cmd, io::StateHandoff& handoff, const std::string& where) {
  add_choice(cmd, "--handoff", handoff, io::kStateHandoffNames,
             where +
                 " realtime: who hands each state to the fast thread: Cyclone's receive thread as it delivers it "
                 "(receive-thread), or the I/O state thread woken by it (state-thread, a wake-up more)");
}

inline void add_tick_options(CLI::App& cmd, io::TickStart& tick, double& phase_offset_us, const std::string& where) {
  add_choice(cmd, "--tick", tick, io::kTickStartNames,
             where +
                 " realtime: each tick starts on its state's arrival, the phase offset its latest start "
                 "(arrival), or at the phase offset (phase)");
  cmd.add_option("--phase-offset-us", phase_offset_us,
                 where +
                     " realtime: the tick's start after its state's expected arrival (with --tick arrival, "
                     "its latest start)")
      ->check(io::FiniteRange(0.0, 1e6))
      ->capture_default_str();
}

inline io::dds::NodeOptions controller_node_options(const DdsNodeArgs& node, const ControllerArgs& c) {
  io::dds::NodeOptions n;
  n.domain = static_cast<dds_domainid_t>(node.domain);
  n.axis = static_cast<std::uint16_t>(node.axis);
  n.max_seconds = node.max_seconds;
  n.timing = c.timing;
  n.telemetry_every = c.telemetry_every;
  n.phase_offset_ns = static_cast<std::int64_t>(c.phase_offset_us * 1e3);
  n.tick = c.tick;
  n.state_handoff = c.handoff;
  n.peer_timeout = std::chrono::milliseconds(static_cast<std::int64_t>(c.peer_timeout_s * 1e3));
  return n;
}

}  // namespace ehlc::cli
