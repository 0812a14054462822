// The service over DDS (dds_axis.h).
#include "ehlc/io/service/dds_axis.h"

#include <chrono>
#include <limits>
#include <optional>
#include <thread>

#include "ehlc/io/nodes/axis_session.h"
#include "ehlc/io/service/hold.h"

namespace ehlc::io::service {

bool DdsServiceAxis::await_enable(const std::function<void()>& beat, std::ostream& out) {
  controller_.await_enable(description_.run_name, out, beat);
  return controller_.session().enabled();
}

bool DdsServiceAxis::await_plant(const std::function<void()>& beat, std::ostream& out) {
  out << "service   waiting for the plant (a plant node's state writer on the domain)\n" << std::flush;
  while (!controller_.plant_matched()) {
    if (stop_.requested()) return false;
    beat();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  out << "service   the plant is there (its state writer matched)\n" << std::flush;
  return true;
}

CompensationResult DdsServiceAxis::run_segment(const Segment& s, std::ostream& out) {
  dds::RunInfo d = description_;
  d.run_index = s.index;
  d.run_count = std::numeric_limits<std::uint32_t>::max();  // a service's: no last segment
  d.ticks = s.config.loop.ticks;
  HoldWhereEnabled hold(d.initial_position_m);
  std::optional<FrameTap> tap;
  const dds::LinkWrapper wrap = [&](rt::PlantIo& link) -> rt::PlantIo& { return tap.emplace(link, hold); };
  return controller_.run(d, *s.law, *s.model, s.config, hold, s.observers.records, out, wrap, s.observers.snapshots,
                         s.axis);
}

ServiceAxis::LearningHand DdsServiceAxis::take_learning_hand() {
  AxisSession& session = controller_.session();
  return {session.learning_frozen(), session.take_revert()};
}

std::string DdsServiceAxis::state_text() const {
  const AxisSession& session = controller_.session();
  return session.state() == rt::AxisState::kFaulted ? session.why_not_enabled() : "disabled";
}

}  // namespace ehlc::io::service
