#include "ehlc/control/compensation.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ehlc::control {

const char* topology_name(Topology t) noexcept {
  switch (t) {
    case Topology::kPOnly: return "p-only";
    case Topology::kIndirect: return "indirect";
    case Topology::kDirect: return "direct";
  }
  return "?";
}

const char* learning_rule_name(LearningRule r) noexcept {
  switch (r) {
    case LearningRule::kRecencyMean: return "recency-mean";
    case LearningRule::kTableLookup: return "table-lookup";
    case LearningRule::kFeedbackError: return "feedback-error";
  }
  return "?";
}

CompensationLaw::CompensationLaw(const CompensationConfig& config) : config_(config), learner_(config.learning) {
  if (!(config.feedback_error_rate > 0) || !std::isfinite(config.feedback_error_rate)) {
    throw std::invalid_argument("feedback_error_rate must be > 0 and finite");
  }
  if (!(config.consequent_bound > 0)) throw std::invalid_argument("consequent_bound must be > 0");
  if (!(config.anticipation_lead_s >= 0.0 && config.anticipation_lead_s <= 1.0)) {
    throw std::invalid_argument("anticipation_lead_s must be within [0, 1] s");
  }
  if (!(config.regulator.limit_rad_s > 0) || !std::isfinite(config.regulator.gain_rad_s_per_m)) {
    throw std::invalid_argument("the P regulator needs a finite gain and a limit > 0");
  }
}

const char* anticipation_name(Anticipation a) noexcept {
  switch (a) {
    case Anticipation::kNone: return "none";
    case Anticipation::kReferenceVelocity: return "reference-velocity";
  }
  return "?";
}

std::size_t CompensationLaw::input_count() const noexcept {
  return config_.topology == Topology::kIndirect && config_.load_pressure_input ? 4 : 3;
}

const char* CompensationLaw::compensator_name() const noexcept {
  if (config_.topology == Topology::kDirect) return "g*(y_ref, omega, v)";
  return config_.load_pressure_input ? "h*(y_ref, v, y, P_l)" : "h*(y_ref, v, y)";
}

void CompensationLaw::check(const Model& model) const {
  if (config_.topology == Topology::kPOnly) return;  // the model is never used
  if (model.input_count() != input_count()) {
    throw std::invalid_argument(std::string("the compensator ") + compensator_name() + " needs " +
                                std::to_string(input_count()) + " inputs; the model has " +
                                std::to_string(model.input_count()));
  }
}

// [rt-begin] the fast thread's part of the law
std::size_t CompensationLaw::inputs(double y_ref_m, double y_m, double v_m_s, double omega_rad_s,
                                    double load_pressure_pa, std::array<double, 4>& x) const noexcept {
  if (config_.topology == Topology::kDirect) {
    x = {y_ref_m, omega_rad_s, v_m_s, 0.0};  // g*(y_ref, omega, v), eq. 5
    return 3;
  }
  x = {y_ref_m, v_m_s, y_m, load_pressure_pa};  // h*(y_ref, v, y [, P_l]), eq. 6
  return config_.load_pressure_input ? 4 : 3;
}

double CompensationLaw::asked_speed_from_rt(const TickInput& in) const noexcept {
  const bool anticipating =
      config_.topology == Topology::kIndirect && config_.anticipation == Anticipation::kReferenceVelocity;
  if (!anticipating) return in.frame.v_m_s;
  const Setpoint& sp = in.setpoint;
  const double lead = sp.has_acceleration ? config_.anticipation_lead_s * sp.a_m_s2 : 0.0;
  return sp.has_velocity ? sp.v_m_s + lead : 0.0;
}

Feedforward CompensationLaw::feedforward_from_rt(const TickInput& in, const Model& model) const noexcept {
  if (!compensating(in.tick)) return {};
  std::array<double, 4> x{};
  const SensorFrame& f = in.frame;
  const std::size_t n = inputs(in.setpoint.y_m, f.y_m, asked_speed_from_rt(in), f.omega_rad_s, f.load_pressure_pa, x);
  const fuzzy::Inference inf = model.infer(std::span<const double>(x.data(), n));
  return {inf.value, inf.null_weight, inf.defined};
}

void CompensationLaw::command_from_rt(const TickInput& in, const Feedforward& ff,
                                      LawStep<CompensationSample>& out) const noexcept {
  const bool direct = config_.topology == Topology::kDirect;
  const double y_ref = in.setpoint.y_m;
  const double y_cmd = direct && ff.defined ? ff.value : y_ref;
  const double omega_comp = !direct && ff.defined ? ff.value : 0.0;
  const double omega_p = config_.regulator.command(y_cmd, in.frame.y_m);
  const double limit = config_.regulator.limit_rad_s;
  double command = omega_p + omega_comp;
  command = command > limit ? limit : (command < -limit ? -limit : command);
  const SensorFrame& f = in.frame;
  const double null_weight = ff.null_weight;
  const double v_asked = asked_speed_from_rt(in);
  out.command = {command, CommandMode::kRun};
  out.sample = {y_ref,   y_cmd,      f.y_m,   f.v_m_s,     f.omega_rad_s, f.load_pressure_pa,
                omega_p, omega_comp, command, null_weight, v_asked};
}

Command CompensationLaw::hold_from_rt(const TickInput& in, const Model& model) const noexcept {
  const double y_hold = in.setpoint.y_m;
  double command = config_.regulator.command(y_hold, in.frame.y_m);
  if (config_.topology == Topology::kIndirect && compensating(in.tick)) {
    std::array<double, 4> x{};
    const SensorFrame& f = in.frame;
    const double v_set = in.setpoint.has_velocity ? in.setpoint.v_m_s : 0.0;
    const std::size_t n = inputs(y_hold, f.y_m, v_set, f.omega_rad_s, f.load_pressure_pa, x);
    const fuzzy::Inference inf = model.infer(std::span<const double>(x.data(), n));
    if (inf.defined) command += inf.value;
  }
  const double limit = config_.regulator.limit_rad_s;
  command = command > limit ? limit : (command < -limit ? -limit : command);
  return {command, CommandMode::kHold};
}

bool CompensationLaw::frame_valid_from_rt(const SensorFrame& frame) const noexcept {
  std::uint32_t needed = kSignalPosition;
  if (config_.topology != Topology::kPOnly) needed |= kSignalVelocity | kSignalMotorSpeed;
  if (config_.topology == Topology::kIndirect && config_.load_pressure_input) needed |= kSignalLoadPressure;
  return frame.has(needed);
}

void CompensationLaw::restamp_from_rt(const TickInput& in, const LawStep<CompensationSample>& computed,
                                      LawStep<CompensationSample>& out) const noexcept {
  out = computed;  // nothing to copy when they are the same step
  const SensorFrame& f = in.frame;
  out.sample.y_ref_m = in.setpoint.y_m;
  out.sample.y_m = f.y_m;
  out.sample.v_m_s = f.v_m_s;
  out.sample.omega_rad_s = f.omega_rad_s;
  out.sample.load_pressure_pa = f.load_pressure_pa;
  out.sample.v_asked_m_s = asked_speed_from_rt(in);
}
// [rt-end]

void CompensationLaw::learn_one(const Sample& s, Model& model) const noexcept {
  std::array<double, 4> x{};
  const bool direct = config_.topology == Topology::kDirect;
  if (config_.learning_rule == LearningRule::kFeedbackError) {
    // The regulator's output is the model's error at the inputs it was inferred from: for h*,
    // the speed it was asked at (the reference's, anticipating; it was the measured v, which
    // moved cells the command was not inferred from).
    const double v = direct ? s.v_m_s : s.v_asked_m_s;
    const std::size_t n = inputs(s.y_ref_m, s.y_m, v, s.omega_rad_s, s.load_pressure_pa, x);
    const double delta = direct ? s.y_ref_m - s.y_m : s.omega_p_rad_s;
    (void)fuzzy::feedback_error_update(model, std::span<const double>(x.data(), n), delta, config_.feedback_error_rate);
    return;
  }
  // The measured relation: g*, the position command that took the actuator to (y, omega, v)
  // (Fig. 9); h*, the pump speed measured with (y_ref, v, y [, P_l]) (Fig. 22).
  std::size_t n = 3;
  double u = s.y_cmd_m;
  if (direct) {
    x = {s.y_m, s.omega_rad_s, s.v_m_s, 0.0};
  } else {
    n = inputs(s.y_ref_m, s.y_m, s.v_m_s, s.omega_rad_s, s.load_pressure_pa, x);
    u = s.omega_rad_s;
  }
  const std::span<const double> in(x.data(), n);
  if (config_.learning_rule == LearningRule::kTableLookup) {
    (void)fuzzy::table_lookup_update(model, in, u, config_.conflict);
  } else {
    (void)learner_.update(model, in, u);
  }
}

bool CompensationLaw::learn(std::span<const Sample> batch, Model& model) const {
  for (const Sample& s : batch) learn_one(s, model);
  for (const fuzzy::Rule& r : model.rules()) {
    if (!r.is_null() && !(std::abs(r.consequent) <= config_.consequent_bound)) return false;
  }
  return true;
}

}  // namespace ehlc::control
