// One control tick, the work of the fast thread per period: read the sensors, infer the
// compensation from a rule base, combine it with the P regulator as the controller says
// (indirect: omega_ref = K_p (y_ref - y) + h*(...), eq. 7; direct: omega_ref = K_p (g*(...) - y),
// eq. 5), write the command and return the tick's sample. Every mode of the runtime uses it,
// and the tests run it under an allocation and lock counter. Real-time safe: no allocation,
// no lock, no exception, bounded work.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "ehlc/engine/plant_experiments.h"
#include "ehlc/engine/rule_base.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/plant_io.h"
#include "ehlc/rt/runtime.h"

namespace ehlc::rt {

class ControlTick {
 public:
  ControlTick(const RuntimeConfig& c, PlantIo& plant, const engine::Reference& reference) noexcept
      : config_(c), plant_(plant), reference_(reference), period_s_(static_cast<double>(c.period_ns) * 1e-9) {}

  /// Reads the sensors of tick t (holding the last sample, counted, if none came).
  void read_from_rt(std::uint64_t t, LoopStats& stats) noexcept {
    SensorTick s;
    if (plant_.read_from_rt(t, s)) {
      last_ = s;
    } else {
      ++stats.sensor_misses;
    }
    t_ = t;
    y_ref_ = reference_.at(static_cast<double>(t) * period_s_);
  }

  /// True when the compensator acts at the tick read last.
  [[nodiscard]] bool compensating() const noexcept {
    return config_.compensate && t_ >= config_.compensate_from_tick;
  }

  /// The compensator's conclusion for the tick read last: omega_comp (indirect) or y*_ref
  /// (direct); not defined where the rule base knows nothing or before compensation starts.
  [[nodiscard]] engine::Inference compensation_from_rt(const engine::RuleBase& model) const noexcept {
    if (!compensating()) return {};
    std::array<double, 4> x{};
    const std::size_t n = compensator_inputs(config_, y_ref_, last_.sensors, x);
    return model.infer(std::span<const double>(x.data(), n));
  }

  /// Combines the compensation with the P regulator, limits, writes the command, returns the
  /// sample. An undefined compensation leaves the P regulator alone.
  TickSample write_from_rt(std::uint64_t t, const engine::Inference& comp, std::uint64_t version) noexcept {
    const bool direct = config_.controller == Controller::kDirect;
    const double y_cmd = direct && comp.defined ? comp.value : y_ref_;
    const double omega_comp = !direct && comp.defined ? comp.value : 0.0;
    const double omega_p = config_.regulator.command(y_cmd, last_.sensors.y_m);
    const double limit = config_.regulator.limit_rad_s;
    double command = omega_p + omega_comp;
    command = command > limit ? limit : (command < -limit ? -limit : command);
    plant_.write_from_rt(t, command);
    return {t,
            y_ref_,
            y_cmd,
            last_.sensors.y_m,
            last_.sensors.v_m_s,
            last_.sensors.omega_rad_s,
            last_.sensors.load_pressure_pa,
            omega_p,
            omega_comp,
            command,
            comp.null_weight,
            version};
  }

 private:
  const RuntimeConfig& config_;
  PlantIo& plant_;
  const engine::Reference& reference_;
  double period_s_;
  SensorTick last_{};
  std::uint64_t t_ = 0;
  double y_ref_ = 0.0;
};

}  // namespace ehlc::rt
