// The plant node's stepped run (plant_node_impl.h): the in-process lockstep run over DDS, state
// by state, bit for bit.
#include "plant_node_impl.h"

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include "ehlc/rt/clock.h"

namespace ehlc::io::plant_node {

void Node::serve_stepped(plant::Actuator& a, const dds::RunInfo& d) {
  const double period_s = static_cast<double>(d.period_ns) * 1e-9;
  const std::int64_t patience = std::llround(o_.peer_timeout_s * 1e9);
  steps_ = 0;
  published_again_ = 0;
  watch_motion(a);
  publish(a, 0, held() ? control::kDriveHeld : 0U);
  for (;;) {
    std::optional<Taken> cmd;
    std::int64_t since = now();
    std::int64_t written = since;
    while (!cmd) {
      cmd = take_commands();
      if (cmd && cmd->command.state_sequence != steps_) cmd.reset();  // an older answer repeated
      if (cmd) break;
      if (time_up()) return;
      if (controller_stopped()) return;
      if (now() - since > patience) {
        if (o_.service) {  // a service's plant outlives its controller (killed): held, it waits for the next
          hold(a, "controller gone", "no command for state " + std::to_string(steps_) + " within the peer timeout");
          return;
        }
        ep_.events.write(ehlc_EVENT_TRIP, run_index_,
                         "no command for state " + std::to_string(steps_) + " within the peer timeout");
        throw std::runtime_error("the controller stopped answering at state " + std::to_string(steps_) + " (" +
                                 std::to_string(sequence_.backwards() + sequence_.ahead()) +
                                 " of its commands refused out of sequence)");
      }
      if (now() - written > kPublishAgainNs) {
        publish_again();
        written = now();
      }
      wait_for_command(now() + 1'000'000);
    }
    if (!held()) apply(a, *cmd);
    if (!held() && guard_.tripped()) command_hold(a);
    a.step(u_, period_s);
    ++steps_;
    watch_motion(a);
    publish(a, steps_, held() ? control::kDriveHeld : 0U);
  }
}

}  // namespace ehlc::io::plant_node
