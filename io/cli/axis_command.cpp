// `ehlc axis enable|reset|stop`: an operator's request to the controller of an axis over DDS
// (io/nodes/axis_client.h); the controller's answer on standard output.
#include <iostream>
#include <memory>

#include "commands.h"
#include "ehlc/io/files/names.h"
#include "ehlc/io/nodes/axis_client.h"

namespace ehlc::cli {
namespace {

struct AxisArgs {
  io::AxisRequest request = io::AxisRequest::kEnable;
  int domain = 0;
  int axis = 1;
  double timeout_s = 10.0;
  std::uint64_t at_tick = 0;
  std::uint64_t checkpoint = 0;
};

struct SetpointArgs {
  double position_m = 0.0;
  int domain = 0;
  int axis = 1;
  double timeout_s = 10.0;
  std::uint64_t apply_tick = 0;
};

// Exit code 5 when the controller refused (main.cpp).
constexpr int kExitRefused = 5;

}  // namespace

Command add_axis_command(CLI::App& app) {
  auto a = std::make_shared<AxisArgs>();
  CLI::App* cmd = app.add_subcommand(
      "axis", "Ask the controller of an axis (`ehlc run --dds --enable request`) to enable, reset or stop it");
  add_choice(*cmd, "request", a->request, io::kAxisRequestNames,
             "enable (start the next run), reset (a faulted axis back to disabled), stop (the run's orderly stop); "
             "a service's learning between segments: freeze, learn, revert --checkpoint N")
      ->required();
  cmd->add_option("--domain", a->domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  cmd->add_option("--actuator", a->axis, "Actuator id, the axis")->check(CLI::Range(0, 65535))->capture_default_str();
  cmd->add_option("--timeout", a->timeout_s, "Seconds to wait for the controller, then for its answer")
      ->check(io::FiniteRange(0.1, 3600.0))
      ->capture_default_str();
  cmd->add_option("--at-tick", a->at_tick,
                  "stop: at this tick of the run under way (a stepped run stops there every time); default: at once");
  cmd->add_option("--checkpoint", a->checkpoint, "revert: the checkpoint's number (checkpoint-NNNNNN.ehlc)");
  return {cmd, [a] {
            if ((a->checkpoint > 0) != (a->request == io::AxisRequest::kRevert)) {
              throw io::ConfigError("--checkpoint: a revert, and only a revert, names its checkpoint");
            }
            if (a->at_tick > 0 && a->request != io::AxisRequest::kStop) {
              throw io::ConfigError("--at-tick: only a stop takes a tick");
            }
            io::dds::AxisRequestOptions o;
            o.domain = static_cast<dds_domainid_t>(a->domain);
            o.axis = static_cast<std::uint16_t>(a->axis);
            o.request = a->request;
            o.timeout = std::chrono::milliseconds(static_cast<std::int64_t>(a->timeout_s * 1e3));
            o.at_tick = a->at_tick;
            o.checkpoint = a->checkpoint;
            return io::dds::send_axis_request(o, std::cout) ? 0 : kExitRefused;
          }};
}

Command add_setpoint_command(CLI::App& app) {
  auto a = std::make_shared<SetpointArgs>();
  CLI::App* cmd = app.add_subcommand(
      "setpoint",
      "Send the axis a position setpoint on ehlc_setpoint (`ehlc serve`, `ehlc run --dds --setpoint-topic`)");
  cmd->add_option("position", a->position_m, "Position [m]")->required()->check(io::FiniteRange(-1e3, 1e3));
  cmd->add_option("--at-tick", a->apply_tick,
                  "The run's tick it applies at (held until then; a stepped run follows it deterministically); "
                  "default: at once");
  cmd->add_option("--domain", a->domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  cmd->add_option("--actuator", a->axis, "Actuator id, the axis")->check(CLI::Range(0, 65535))->capture_default_str();
  cmd->add_option("--timeout", a->timeout_s, "Seconds to wait for a controller, then for its acknowledgement")
      ->check(io::FiniteRange(0.1, 3600.0))
      ->capture_default_str();
  return {cmd, [a] {
            io::dds::SetpointOptions o;
            o.domain = static_cast<dds_domainid_t>(a->domain);
            o.axis = static_cast<std::uint16_t>(a->axis);
            o.position_m = a->position_m;
            o.apply_tick = a->apply_tick;
            o.timeout = std::chrono::milliseconds(static_cast<std::int64_t>(a->timeout_s * 1e3));
            io::dds::send_setpoint(o, std::cout);
            return 0;
          }};
}

}  // namespace ehlc::cli
