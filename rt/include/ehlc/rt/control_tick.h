// One control tick, the work of the fast thread per period: read the sensors, infer the
// compensation omega_comp = h*(y_ref, v, y) from a rule base, add the P regulator (eq. 7),
// write the command and return the tick's sample. Every mode of the runtime uses it, and the
// tests run it under an allocation and lock counter. Real-time safe: no allocation, no lock,
// no exception, bounded work.
#pragma once

#include <array>
#include <cstdint>

#include "ehlc/engine/plant_experiments.h"
#include "ehlc/engine/rule_base.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/plant_io.h"
#include "ehlc/rt/runtime.h"

namespace ehlc::rt {

class ControlTick {
 public:
  ControlTick(const RuntimeConfig& c, PlantIo& plant, const engine::SineReference& reference) noexcept
      : config_(c), plant_(plant), reference_(reference), period_s_(static_cast<double>(c.period_ns) * 1e-9) {}

  /// Reads the sensors of tick t (holding the last sample, counted, if none came).
  void read_from_rt(std::uint64_t t, LoopStats& stats) noexcept {
    SensorTick s;
    if (plant_.read_from_rt(t, s)) {
      last_ = s;
    } else {
      ++stats.sensor_misses;
    }
    y_ref_ = reference_.at(static_cast<double>(t) * period_s_);
  }

  /// omega_comp = h*(y_ref, v, y); undefined where the rule base knows nothing.
  [[nodiscard]] engine::Inference compensation_from_rt(const engine::RuleBase& h) const noexcept {
    const std::array<double, 3> x{y_ref_, last_.sensors.v_m_s, last_.sensors.y_m};
    return h.infer(x);
  }

  /// Adds the P regulator to omega_comp, limits, writes the command, returns the sample.
  TickSample write_from_rt(std::uint64_t t, double omega_comp, double null_weight, std::uint64_t version) noexcept {
    const double omega_p = config_.regulator.command(y_ref_, last_.sensors.y_m);
    const double limit = config_.regulator.limit_rad_s;
    double command = omega_p + omega_comp;
    command = command > limit ? limit : (command < -limit ? -limit : command);
    plant_.write_from_rt(t, command);
    return {t,       y_ref_,     last_.sensors.y_m, last_.sensors.v_m_s, last_.sensors.omega_rad_s,
            last_.sensors.load_pressure_pa, omega_p, omega_comp, command, null_weight, version};
  }

 private:
  const RuntimeConfig& config_;
  PlantIo& plant_;
  const engine::SineReference& reference_;
  double period_s_;
  SensorTick last_{};
  double y_ref_ = 0.0;
};

}  // namespace ehlc::rt
