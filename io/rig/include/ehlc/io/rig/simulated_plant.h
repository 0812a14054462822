// The simulated actuator behind the runtime's plant boundary, and a reference behind its
// setpoint boundary. write_from_rt() advances the simulator by one period with the command
// held, so plant time follows the ticks exactly (lockstep with the loop, whatever the pacing).
#pragma once

#include <cmath>
#include <cstdint>

#include "ehlc/control/reference.h"
#include "ehlc/plant/actuator.h"
#include "ehlc/rt/boundary.h"

namespace ehlc::io {

class SimulatedPlant final : public rt::PlantIo {
 public:
  SimulatedPlant(plant::Actuator& actuator, double period_s) noexcept : actuator_(actuator), period_s_(period_s) {}

  // [rt-begin] called by the fast thread every tick
  /// The simulated sensors (y, v, omega, P_l, with the plant file's noise and A/D) and the
  /// simulator's accumulator pressure and oil temperature; every signal valid.
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    const plant::SensorSample s = actuator_.measure();
    out.sequence = tick;
    out.plant_time_ns = actuator_.time_ns();
    out.y_m = s.y_m;
    out.v_m_s = s.v_m_s;
    out.omega_rad_s = s.omega_rad_s;
    out.load_pressure_pa = s.load_pressure_pa;
    out.accumulator_pa = actuator_.accumulator_pa();
    out.temperature_c = actuator_.temperature_c();
    out.valid = control::kSignalPosition | control::kSignalVelocity | control::kSignalMotorSpeed |
                control::kSignalLoadPressure | control::kSignalAccumulator | control::kSignalTemperature;
    return true;
  }
  /// Runs the simulator one period on the command. The brake is the rig's load-holding valve:
  /// kBrake commands it closed (it seats holding_valve_engage_s later), kRun and kHold open
  /// (it lifts holding_valve_release_s later); in every mode the motor follows omega_ref, so
  /// the controller sends the hold speed while the valve closes, then 0.
  void write_from_rt(std::uint64_t, const control::Command& command) noexcept override {
    actuator_.command_holding_valve(command.mode == control::CommandMode::kBrake);
    actuator_.step(command.omega_ref_rad_s, period_s_);
  }
  // [rt-end]

  /// The simulator behind the boundary (its state, the holding valve's among it).
  [[nodiscard]] const plant::Actuator& actuator() const noexcept { return actuator_; }

 private:
  plant::Actuator& actuator_;
  double period_s_;
};

/// A reference evaluated at each tick's time, tick x period.
class ReferenceSetpoints final : public rt::SetpointSource {
 public:
  ReferenceSetpoints(const control::Reference& reference, std::int64_t period_ns) noexcept
      : reference_(reference), period_s_(static_cast<double>(period_ns) * 1e-9) {}
  // [rt-begin] called by the fast thread every tick
  control::Setpoint setpoint_from_rt(std::uint64_t tick) noexcept override {
    return reference_.setpoint(static_cast<double>(tick) * period_s_);
  }
  // [rt-end]

 private:
  control::Reference reference_;
  double period_s_;
};

}  // namespace ehlc::io
