// `ehlc axis enable|reset|stop`: an operator's request to the controller of one axis over DDS
// (the topic ehlc_axis_request, axis_session.h), and the controller's answer (ehlc_event).
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <iosfwd>

#include "ehlc/io/nodes/axis_session.h"

namespace ehlc::io::dds {

struct AxisRequestOptions {
  dds_domainid_t domain = 0;
  std::uint16_t axis = 1;
  AxisRequest request = AxisRequest::kEnable;
  std::chrono::milliseconds timeout{10'000};  ///< for a controller to match, then for its answer
  std::uint64_t at_tick = 0;                  ///< a stop: at this tick of the run (0: at once)
  std::uint64_t checkpoint = 0;               ///< a revert: the checkpoint's number
};

/// Waits for a controller's request reader, writes the request and waits for the answer that
/// names it, printing it to `out` ("axis 1: request enable #...: accepted: disabled -> enabling
/// ..."). Returns whether it was accepted; throws DdsError when no controller matched or
/// answered within the timeout.
bool send_axis_request(const AxisRequestOptions& o, std::ostream& out);

/// `ehlc setpoint`: one position setpoint for the axis, on ehlc_setpoint.
struct SetpointOptions {
  dds_domainid_t domain = 0;
  std::uint16_t axis = 1;
  double position_m = 0.0;
  std::uint64_t apply_tick = 0;  ///< the run's tick it applies at (0: at once)
  std::chrono::milliseconds timeout{10'000};
};

/// Waits for a controller's setpoint reader, writes the setpoint and waits until the readers
/// have acknowledged it (it is reliable), saying so on `out`. Throws DdsError when no
/// controller matched or acknowledged it within the timeout.
void send_setpoint(const SetpointOptions& o, std::ostream& out);

}  // namespace ehlc::io::dds
