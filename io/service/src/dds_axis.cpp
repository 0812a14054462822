// The service over DDS (dds_axis.h).
#include "ehlc/io/service/dds_axis.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <thread>

#include "ehlc/io/nodes/axis_session.h"

namespace ehlc::io::service {
namespace {

// Until a setpoint comes: the position where the axis was enabled, taken from the segment's
// first valid frame by the tap on the plant link (the frame is read before the setpoint, both
// on the fast thread). Before that frame the axis is not enabled (the supervisor waits for
// one), and the hold is the run's initial position: never NaN, which would count as a refused
// setpoint.
class HoldWhereEnabled final : public rt::SetpointSource {
 public:
  explicit HoldWhereEnabled(double before_m) noexcept : hold_m_(before_m) {}
  // [rt-begin] the fast thread, every tick
  control::Setpoint setpoint_from_rt(std::uint64_t) noexcept override { return {hold_m_, 0.0, 0.0, true, true}; }
  void frame_from_rt(const control::SensorFrame& f) noexcept {
    if (have_ || !std::isfinite(f.y_m) || (f.valid & control::kSignalPosition) == 0U) return;
    hold_m_ = f.y_m;
    have_ = true;
  }
  // [rt-end]

 private:
  double hold_m_;
  bool have_ = false;
};

// The plant link, its fresh frames shown to the hold.
class FrameTap final : public rt::PlantIo {
 public:
  FrameTap(rt::PlantIo& link, HoldWhereEnabled& hold) noexcept : link_(link), hold_(hold) {}
  // [rt-begin] the fast thread, every tick
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    const bool fresh = link_.read_from_rt(tick, out);
    if (fresh) hold_.frame_from_rt(out);
    return fresh;
  }
  void write_from_rt(std::uint64_t tick, const control::Command& c) noexcept override { link_.write_from_rt(tick, c); }
  [[nodiscard]] bool ended_from_rt() const noexcept override { return link_.ended_from_rt(); }
  // [rt-end]

 private:
  rt::PlantIo& link_;
  HoldWhereEnabled& hold_;
};

}  // namespace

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
