// The paper's controllers as one control law (law.h) on a fuzzy model (fuzzy::RuleBase), and
// the rules by which the model learns while the actuator runs.
//
// Topologies, each limited to the regulator's range +-omega_max:
//   kPOnly     the P regulator alone (Figs. 6, 16):      omega_ref = K_p (y_ref - y)
//   kIndirect  indirect compensation (eqs. 6-7, Fig. 21): omega_ref = K_p (y_ref - y) + omega_comp,
//              omega_comp = h*(y_ref, v, y), or h*(y_ref, v, y, P_l) with load_pressure_input;
//              with Anticipation::kReferenceVelocity (ours) h* is asked at the reference's
//              velocity instead of the measured one, h*(y_ref, dy_ref/dt, y): the pump speed
//              for moving as the reference moves, which turns at a corner with the reference
//              rather than after the piston
//   kDirect    direct compensation (eq. 5, Fig. 15):      y*_ref = g*(y_ref, omega, v),
//                                                         omega_ref = K_p (y*_ref - y)
// The compensator acts from compensate_from_tick on (the P regulator alone before); where the
// model concludes nothing, the P regulator acts alone.
//
// Learning rules, applied by learn() to each sample of a batch. Two of them learn the relation
// the paper's models describe, from the sample's measurements: for h*, (y_ref, v, y [, P_l]) ->
// omega (Fig. 22); for g*, (y, omega, v) -> y*_ref, the position command that was given (Fig. 9).
//   kRecencyMean   every active cell moves towards the sample by fuzzy::OnlineLearner's
//                  recency-weighted mean (forgetting): the project's default, not the paper's
//   kTableLookup   the paper's update: the sample is extracted into one rule by Wang's table
//                  look-up and replaces the stored rule of its cell (fuzzy::table_lookup_update;
//                  under ConflictRule::kHigherDegree only when its degree is higher)
//   kFeedbackError feedback-error learning (the paper's ref. [4]): the regulator's output is
//                  the model's error; h* moves along omega_p, g* along y_ref - y
//                  (fuzzy::feedback_error_update), at the inputs the command was inferred
//                  from (with anticipation, h* at the reference's velocity)
// docs/paper-method.md compares them.
// A batch whose result holds a rule beyond +-consequent_bound is refused (learn() returns false).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "ehlc/control/law.h"
#include "ehlc/control/p_regulator.h"
#include "ehlc/fuzzy/online_learner.h"
#include "ehlc/fuzzy/rule_base.h"

namespace ehlc::control {

enum class Topology : std::uint8_t { kPOnly, kIndirect, kDirect };
/// "p-only", "indirect", "direct".
const char* topology_name(Topology t) noexcept;

/// kIndirect: the speed the compensator is asked at. kNone: the measured piston speed v (the
/// paper's h*(y_ref, v, y)); kReferenceVelocity: the setpoint's velocity dy_ref/dt (0 where it
/// gives none: a step's jump, a triangle's corner). The model and its learning are the same:
/// the measured relation (y_ref, v, y) -> omega; only the question asked of it changes.
enum class Anticipation : std::uint8_t { kNone, kReferenceVelocity };
/// "none", "reference-velocity".
const char* anticipation_name(Anticipation a) noexcept;

enum class LearningRule : std::uint8_t { kRecencyMean, kTableLookup, kFeedbackError };
/// "recency-mean", "table-lookup", "feedback-error".
const char* learning_rule_name(LearningRule r) noexcept;

struct CompensationConfig {
  Topology topology = Topology::kIndirect;
  bool load_pressure_input = false;                 ///< kIndirect: h* takes P_l as a fourth input
  Anticipation anticipation = Anticipation::kNone;  ///< kIndirect: the speed h* is asked at
  /// kReferenceVelocity: h* is asked at the velocity the reference will have this long ahead,
  /// v_ref + lead a_ref (where the setpoint gives its acceleration), for the lag from the speed
  /// command to the piston's speed (the motor's, 30 ms on the lab rig); 0: at v_ref.
  double anticipation_lead_s = 0.0;
  std::uint64_t compensate_from_tick = 0;  ///< the P regulator alone before this tick
  PRegulator regulator;
  LearningRule learning_rule = LearningRule::kRecencyMean;
  fuzzy::LearningConfig learning;                                ///< kRecencyMean
  fuzzy::ConflictRule conflict = fuzzy::ConflictRule::kReplace;  ///< kTableLookup
  double feedback_error_rate = 3.0e-3;                           ///< kFeedbackError: rate per sample
  double consequent_bound = 1000.0;  ///< a learnt rule beyond +-this is refused (model units)
};

/// One tick of a compensation law, as the learner and telemetry see it.
struct CompensationSample {
  double y_ref_m;
  double y_cmd_m;  ///< the P regulator's position input: y*_ref (direct), else y_ref
  double y_m;
  double v_m_s;
  double omega_rad_s;
  double load_pressure_pa;
  double omega_p_rad_s;     ///< the P regulator's part
  double omega_comp_rad_s;  ///< the compensator's part
  double omega_ref_rad_s;   ///< the command written
  double null_weight;       ///< share of the compensation resting on null rules
  /// kIndirect: the speed h* was asked at, v, or with anticipation the reference's (where
  /// feedback-error learning moves the model: at the inputs the command was inferred from)
  double v_asked_m_s;
};

class CompensationLaw {
 public:
  using Model = fuzzy::RuleBase;
  using Sample = CompensationSample;

  /// Throws std::invalid_argument for a learning rate or bound that is not positive and
  /// finite, or an invalid learning configuration.
  explicit CompensationLaw(const CompensationConfig& config);

  // [rt-begin] the fast thread's part of the law
  [[nodiscard]] Feedforward feedforward_from_rt(const TickInput& in, const Model& model) const noexcept;
  void command_from_rt(const TickInput& in, const Feedforward& ff, LawStep<Sample>& out) const noexcept;
  /// The P regulator towards in.setpoint.y_m plus, for indirect compensation, the model's pump
  /// speed for moving at the setpoint's velocity there, h*(y_set, v_set, y [, P_l]), v_set 0
  /// without one: standing still, the speed that makes up for the leakage under the load; on
  /// the controlled stop's ramp, the speed of its deceleration (the running law's h* takes the
  /// measured v, and lags a ramp). Mode kHold.
  [[nodiscard]] Command hold_from_rt(const TickInput& in, const Model& model) const noexcept;
  /// The frame holds, finite, every signal the law or its learning uses: y (all); v and omega
  /// (compensation); P_l (h* with the load pressure).
  [[nodiscard]] bool frame_valid_from_rt(const SensorFrame& frame) const noexcept;
  /// `computed` (an earlier tick's step, held by the serial cycle) with this tick's
  /// measurements and setpoint in its sample; the command and its parts stay as computed.
  void restamp_from_rt(const TickInput& in, const LawStep<Sample>& computed, LawStep<Sample>& out) const noexcept;
  // [rt-end]

  /// Learns every sample of the batch into `model` (the learner's copy); false when a rule
  /// ends up beyond +-consequent_bound.
  bool learn(std::span<const Sample> batch, Model& model) const;
  /// Throws std::invalid_argument when the model has not the compensator's number of inputs.
  void check(const Model& model) const;

  /// How many inputs the compensator takes (3, or 4 with the load pressure).
  [[nodiscard]] std::size_t input_count() const noexcept;
  /// "h*(y_ref, v, y)", "h*(y_ref, v, y, P_l)" or "g*(y_ref, omega, v)" (the model's inputs).
  [[nodiscard]] const char* compensator_name() const noexcept;
  [[nodiscard]] const CompensationConfig& config() const noexcept { return config_; }

 private:
  [[nodiscard]] bool compensating(std::uint64_t tick) const noexcept {
    return config_.topology != Topology::kPOnly && tick >= config_.compensate_from_tick;
  }
  // The compensator's inputs in the model's order; returns their count.
  std::size_t inputs(double y_ref_m, double y_m, double v_m_s, double omega_rad_s, double load_pressure_pa,
                     std::array<double, 4>& x) const noexcept;
  void learn_one(const Sample& s, Model& model) const noexcept;
  // kIndirect: the speed h* is asked at this tick, the measured v or, anticipating, the
  // reference's v_ref + lead a_ref (0 where the setpoint gives no velocity).
  [[nodiscard]] double asked_speed_from_rt(const TickInput& in) const noexcept;

  CompensationConfig config_;
  fuzzy::OnlineLearner learner_;
};

}  // namespace ehlc::control
