// The service over DDS holds the position where it was enabled until a setpoint comes
// (dds_axis.h): a setpoint source that holds, and the plant link's tap that shows it the
// segment's first valid frame. Both on the fast thread, every tick (tests/rt/service_guard_test.cpp
// counts their heap calls and locks).
#pragma once

#include <cmath>
#include <cstdint>

#include "ehlc/control/signals.h"
#include "ehlc/rt/boundary.h"

namespace ehlc::io::service {

/// The position where the axis was enabled, taken from the segment's first valid frame by the
/// tap on the plant link (the frame is read before the setpoint, both on the fast thread).
/// Before that frame the axis is not enabled (the supervisor waits for one), and the hold is
/// `before_m` (the run's initial position): never NaN, which would count as a refused setpoint.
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

/// The plant link, its fresh frames shown to the hold.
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
  std::int64_t wait_from_rt(std::uint64_t tick, std::int64_t deadline_ns) noexcept override {
    return link_.wait_from_rt(tick, deadline_ns);
  }
  // [rt-end]

 private:
  rt::PlantIo& link_;
  HoldWhereEnabled& hold_;
};

}  // namespace ehlc::io::service
