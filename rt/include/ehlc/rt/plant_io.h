// The boundary between the fast control thread and the plant: read one sensor sample for a
// tick, write one command. The simulated actuator is one implementation (here); the DDS plant
// of io/ is another. Both methods are called from the fast thread once per tick and must be
// real-time safe: no allocation, no lock, no blocking.
#pragma once

#include <cstdint>

#include "ehlc/engine/actuator.h"

namespace ehlc::rt {

struct SensorTick {
  std::uint64_t tick = 0;
  engine::SensorSample sensors;
};

class PlantIo {
 public:
  virtual ~PlantIo() = default;
  /// The sensors for `tick`. False when no sample is available (counted by the caller, which
  /// then holds the previous sample).
  virtual bool read_from_rt(std::uint64_t tick, SensorTick& out) noexcept = 0;
  /// The command computed at `tick`.
  virtual void write_from_rt(std::uint64_t tick, double omega_ref_rad_s) noexcept = 0;
};

/// The simulated actuator behind the plant boundary: write_from_rt() advances it by one period
/// with the command held, so plant time follows the ticks exactly (lockstep with the loop).
class SimulatedPlant final : public PlantIo {
 public:
  SimulatedPlant(engine::Actuator& actuator, double period_s) noexcept : actuator_(actuator), period_s_(period_s) {}
  bool read_from_rt(std::uint64_t tick, SensorTick& out) noexcept override {
    out.tick = tick;
    out.sensors = actuator_.measure();
    return true;
  }
  void write_from_rt(std::uint64_t, double omega_ref_rad_s) noexcept override { actuator_.step(omega_ref_rad_s, period_s_); }

 private:
  engine::Actuator& actuator_;
  double period_s_;
};

}  // namespace ehlc::rt
