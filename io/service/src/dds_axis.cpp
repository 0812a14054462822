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

// Until a setpoint comes: the position where the axis was enabled, taken from the first valid
// frame of the segment (the frame is read before the setpoint, on the fast thread).
class HoldWhereEnabled final : public rt::SetpointSource, public rt::PlantIo {
 public:
  explicit HoldWhereEnabled(rt::PlantIo& link) noexcept : link_(link) {}
  // [rt-begin] the fast thread, every tick
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    const bool fresh = link_.read_from_rt(tick, out);
    if (fresh && !have_ && std::isfinite(out.y_m) && (out.valid & control::kSignalPosition) != 0U) {
      hold_m_ = out.y_m;
      have_ = true;
    }
    return fresh;
  }
  void write_from_rt(std::uint64_t tick, const control::Command& c) noexcept override { link_.write_from_rt(tick, c); }
  [[nodiscard]] bool ended_from_rt() const noexcept override { return link_.ended_from_rt(); }
  control::Setpoint setpoint_from_rt(std::uint64_t) noexcept override {
    // Before any frame: NaN, which the supervisor refuses (it holds the axis's own position).
    return {have_ ? hold_m_ : std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, true, true};
  }
  // [rt-end]

 private:
  rt::PlantIo& link_;
  double hold_m_ = 0.0;
  bool have_ = false;
};

// The two faces of the hold, made once the controller hands over its link (LinkWrapper).
class HoldSetpoints final : public rt::SetpointSource {
 public:
  // [rt-begin]
  control::Setpoint setpoint_from_rt(std::uint64_t tick) noexcept override {
    return hold_ != nullptr ? hold_->setpoint_from_rt(tick)
                            : control::Setpoint{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, true, true};
  }
  // [rt-end]
  HoldWhereEnabled* hold_ = nullptr;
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
  HoldSetpoints setpoints;
  std::optional<HoldWhereEnabled> hold;
  const dds::LinkWrapper wrap = [&](rt::PlantIo& link) -> rt::PlantIo& {
    hold.emplace(link);
    setpoints.hold_ = &*hold;
    return *hold;
  };
  return controller_.run(d, *s.law, *s.model, s.config, setpoints, s.observers.records, out, wrap,
                         s.observers.snapshots, s.axis);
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
