// The service in process (service.h): the simulated actuator, one for the life of the service
// (each segment goes on from where the last left the piston, its clock too), setpoints from a
// generator in service time, and an operator who follows a script. Deterministic: the stops
// and the trips of the script happen at ticks, from the fast thread itself, so two services of
// the same script, model and seed command the same, tick for tick (lockstep).
#pragma once

#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "ehlc/control/signals.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/nodes/axis_session.h"
#include "ehlc/io/service/service.h"
#include "ehlc/plant/actuator.h"
#include "ehlc/rt/boundary.h"

namespace ehlc::io::service {

/// Setpoints that move between targets: every `dwell_s` a new target, drawn from `seed` in
/// [min_m, max_m], reached by a raised-cosine move of `move_s` (its velocity and acceleration
/// with it), then held. The k-th target is a hash of (seed, k): any time's setpoint in O(1),
/// no state, no memory that grows.
struct MovesConfig {
  double min_m = 0.075;
  double max_m = 0.175;
  double dwell_s = 10.0;
  double move_s = 4.0;     ///< at most 0.1 m in 4 s: 39 mm/s at its fastest, within h*'s speed range
  double start_m = 0.125;  ///< the target before the first
  std::uint64_t seed = 1;
};

class SetpointMoves {
 public:
  explicit SetpointMoves(const MovesConfig& c) noexcept : c_(c) {}
  // [rt-begin] the fast thread, through LocalServiceAxis's setpoint source
  [[nodiscard]] control::Setpoint at(double t_s) const noexcept;
  // [rt-end]
  /// The k-th target (k >= 0).
  [[nodiscard]] double target(std::uint64_t k) const noexcept;

 private:
  MovesConfig c_;
};

/// What the scripted operator does, in order. kStop and kTrip end the segment under way at
/// `ticks` into it: a stop request, or the position sensor failed (NaN: the supervisor trips on
/// the invalid frames); a segment without either runs its ServiceOptions::segment_ticks. kLoad
/// puts a part of `kg` on the piston (the load from then on; 0 takes it off) while the axis
/// stands: the plant changes, the model has to follow.
struct OperatorStep {
  enum class Kind : std::uint8_t { kEnable, kStop, kTrip, kReset, kFreeze, kLearn, kRevert, kLoad };
  Kind kind = Kind::kEnable;
  std::uint64_t ticks = 0;  ///< kStop, kTrip: the tick; kRevert: the checkpoint's number
  double kg = 0.0;          ///< kLoad: the load's mass
};

class LocalServiceAxis final : public ServiceAxis {
 public:
  /// A test seam: the boundary the segment's runtime drives, given the scripted plant (default:
  /// that plant itself), as the controller node's LinkWrapper.
  using PlantWrapper = std::function<rt::PlantIo&(rt::PlantIo& plant)>;

  /// Throws std::invalid_argument naming load_mass_kg when a kLoad step of the script is one
  /// the plant refuses (plant::Actuator::set_load_mass_kg).
  LocalServiceAxis(const PlantConfig& plant, const MovesConfig& moves, std::int64_t period_ns,
                   std::vector<OperatorStep> script, PlantWrapper wrap = {});

  bool await_enable(const std::function<void()>& beat, std::ostream& out) override;
  CompensationResult run_segment(const Segment& segment, std::ostream& out) override;
  [[nodiscard]] std::string state_text() const override;
  [[nodiscard]] rt::AxisState state() const override { return session_.state(); }
  LearningHand take_learning_hand() override { return {session_.learning_frozen(), session_.take_revert()}; }

  /// Ticks run in every segment so far: the service's time, the generator's.
  [[nodiscard]] std::uint64_t service_ticks() const noexcept { return service_ticks_; }
  [[nodiscard]] const plant::Actuator& actuator() const noexcept { return actuator_; }

 private:
  plant::Actuator actuator_;
  SetpointMoves moves_;
  std::int64_t period_ns_;
  std::vector<OperatorStep> script_;
  std::size_t next_ = 0;  // the script's next step
  AxisSession session_{EnableMode::kRequest};
  std::uint64_t service_ticks_ = 0;
  PlantWrapper wrap_;
};

}  // namespace ehlc::io::service
