// The plant node's real-time run (plant_node_impl.h): its own clock, each command switching at
// its arrival, the command watchdog, the run's end, and the longest waits between commands.
#include "plant_node_impl.h"

#include <sys/prctl.h>

#include <algorithm>
#include <cstring>
#include <optional>
#include <string>
#include <utility>

#include "ehlc/rt/clock.h"

namespace ehlc::io::plant_node {

void Node::serve_realtime(plant::Actuator& a, const dds::RunInfo& d) {
  // Its waits end at the next period's instant: the default 50 us timer slack would publish
  // each state up to 50 us late, and the controller's tick, phased on the earliest arrival,
  // would miss it more often.
  (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  const std::int64_t period = d.period_ns;
  const std::int64_t watchdog = period * o_.watchdog_periods;
  steps_ = 0;
  u_ = 0.0;
  gaps_ = {};
  bool ignored = false;
  at_rest_ = false;
  resting_silent_ = false;
  std::int64_t last_command = now();
  std::int64_t integrated_to = now();
  std::int64_t next = integrated_to + period;
  const auto advance_to = [&](std::int64_t t) {
    if (t > integrated_to) a.step(u_, static_cast<double>(t - integrated_to) * 1e-9);
    integrated_to = std::max(integrated_to, t);
  };
  const StampingArrivals stamping(*this);
  watch_motion(a);
  publish(a, 0, held() ? control::kDriveHeld : 0U);
  // Ends when the controller says so, or two seconds after the run's last tick.
  const std::uint64_t limit = d.ticks + static_cast<std::uint64_t>(2'000'000'000 / period);
  std::uint64_t checks = 0;
  while (steps_ < limit) {
    wait_for_command(next);
    const std::int64_t t = now();
    if (const std::optional<Taken> cmd = take_commands()) {
      // The pump switches at the command's delivery (no earlier than the plant has integrated to).
      const std::int64_t at = std::min(cmd->arrived_ns, t);
      advance_to(at);
      if (commands_ > batch_) note_gap(at - last_command, a.time_s(), cmd->command);
      last_command = at;
      if (!held()) {
        at_command(a, *cmd);
        if (!held() && guard_.tripped()) command_hold(a);
      } else if (!ignored && watchdog_trips_ > 0) {
        ignored = true;
        ep_.events.write(ehlc_EVENT_WARNING, run_index_,
                         "commands again at step " + std::to_string(steps_) +
                             ": ignored, the valve stays closed (no automatic restart after a trip)");
      }
    }
    if (t < next) continue;
    advance_to(next);
    ++steps_;
    next += period;
    // Armed by the first command taken, or by the bound controller's commands refused out of
    // sequence: a controller whose every command is refused holds the drive, not nothing.
    const bool armed = commands_ > 0 || sequence_.backwards() + sequence_.ahead() > 0;
    if (!held() && armed && t - last_command > watchdog) watchdog_expired(a);
    watch_motion(a);
    publish(a, steps_, held() ? control::kDriveHeld : 0U);  // from the hold on, every state says so
    if (++checks % 64 == 0 && run_over(t - last_command)) break;
  }
}

bool Node::run_over(std::int64_t silent_ns) {
  if (time_up()) return true;
  // A service's plant outlives its controller: one gone without its stop (killed) leaves the
  // drive held by the watchdog; after the peer timeout the run is over, and the node waits for
  // the next controller (the service started again).
  if (o_.service && held() && silent_ns > std::llround(o_.peer_timeout_s * 1e9)) {
    ep_.events.write(ehlc_EVENT_WARNING, run_index_, "the controller is gone: the run ends, the drive held");
    out_ << "plant     no command for " << o_.peer_timeout_s
         << " s: the controller is gone; the run ends, the drive held\n";
    return true;
  }
  if (!controller_stopped()) return false;
  if (!held()) return true;
  if (stopped_at_ns_ == 0) stopped_at_ns_ = now();
  if (now() - stopped_at_ns_ > kHeldAfterStop) return true;
  if (std::optional<dds::ReceivedRun> r = dds::take_run(ep_.runs_in.get(), o_.axis, ehlc_ROLE_CONTROLLER, true)) {
    if (r->info.run_index != run_index_ ||
        (o_.service && std::memcmp(&r->writer_participant, &last_writer_, sizeof last_writer_) != 0)) {
      next_run_ = std::move(r);
      return true;
    }
  }
  return false;
}

void Node::note_gap(std::int64_t ns, double at_s, const ehlc_ActuatorCommand& newest) noexcept {
  if (ns <= gaps_.back().ns) return;
  const Gap g{ns,
              at_s,
              batch_oldest_ns_ - before_batch_ns_,
              newest.controller_time_ns - batch_oldest_ns_,
              batch_,
              newest.sequence_number};
  gaps_.back() = g;
  for (std::size_t i = gaps_.size() - 1; i > 0 && gaps_[i].ns > gaps_[i - 1].ns; --i) std::swap(gaps_[i], gaps_[i - 1]);
}

}  // namespace ehlc::io::plant_node
