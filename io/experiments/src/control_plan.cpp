// kind = "control", reading: [control] and its [[variant]]s into runs, each checked against the
// training stage and its own runtime configuration before anything runs.
#include "ehlc/io/experiments/control_plan.h"

#include "ehlc/io/files/axis_safety.h"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <set>
#include <sstream>

#include "ehlc/io/files/memory_budget.h"
#include "ehlc/io/rig/compensation_runtime.h"

namespace ehlc::io::detail {
namespace {

// The paper's method as written (docs/paper-method.md): Wang's table look-up online, one
// sample per 200 ms serial cycle in which the compensation and the learning are computed
// (§II-C), the compensation acting one cycle late and held, added to the P regulator's signal,
// which runs at the sampling rate on the fresh measurement (§I-B, §III-A); no extrapolation
// (§II-C's balancing is Fig. 19's alone: its scenario sets the gain 1); uniform sets and no
// offline interpolation.
void apply_paper_profile(ControlSpec& s) {
  s.learning = Learning::kTableLookup;
  s.conflict = fuzzy::ConflictRule::kReplace;
  s.runtime = rt::Mode::kSerialCycle;
  s.period_us = 1000.0;  // the simulated plant's step; the cycle is `batch` of them
  s.batch = 200;
  s.lag = 1;
  s.samples = SampleRate::kOnePerCycle;
  s.regulator = RegulatorRate::kEveryTick;
  s.extrapolation_gain = 0.0;
  s.anticipation = control::Anticipation::kNone;  // h*(y_ref, v, y), eq. 6
  s.anticipation_lead_s.reset();
  s.speed_sets = SpeedSets::kUniform;
  s.interpolate = false;
}

// The project's method: recency-weighted mean from every tick on the two-thread runtime.
void apply_project_profile(ControlSpec& s) {
  const ControlSpec defaults;
  s.learning = Learning::kDefault;
  s.runtime = defaults.runtime;
  s.period_us = defaults.period_us;
  s.batch = defaults.batch;
  s.lag = defaults.lag;
  s.samples = defaults.samples;
  s.regulator = defaults.regulator;
  s.extrapolation_gain = defaults.extrapolation_gain;
  s.anticipation.reset();
  s.anticipation_lead_s.reset();
  s.speed_sets.reset();
  s.interpolate.reset();
}

// The method's keys; the profile, read first, sets their defaults.
void read_method(const ConfigTable& t, ControlSpec& s) {
  if (t.has("profile")) {
    s.profile = t.choice("profile", kProfileNames);
    if (s.profile == Profile::kPaper) {
      apply_paper_profile(s);
    } else {
      apply_project_profile(s);
    }
  }
  s.learning = t.choice_or("learning", s.learning, kLearningNames);
  s.conflict = t.choice_or("conflict", s.conflict, kConflictNames);
  s.forgetting = t.number_or("forgetting", s.forgetting, 1e-6, 1.0);
  s.feedback_error_rate = t.number_or("feedback_error_rate", s.feedback_error_rate, 1e-9, 10.0);
  s.runtime = t.choice_or("runtime", s.runtime, kRuntimeNames);
  s.period_us = t.number_or("period_us", s.period_us, 10.0, 1e6);
  s.batch = static_cast<std::uint32_t>(t.integer_or("batch", s.batch, 1, 4000));
  s.lag = static_cast<std::uint32_t>(t.integer_or("lag", s.lag, 1, 4000));
  s.samples = t.choice_or("samples", s.samples, kSampleRateNames);
  s.serial_keys_given = s.serial_keys_given || t.has("regulator") || t.has("extrapolation_gain");
  s.regulator = t.choice_or("regulator", s.regulator, kRegulatorRateNames);
  s.extrapolation_gain = t.number_or("extrapolation_gain", s.extrapolation_gain, -10.0, 10.0);
  if (t.has("speed_sets")) s.speed_sets = t.choice("speed_sets", kSpeedSetsNames);
  if (t.has("interpolate")) s.interpolate = t.boolean_or("interpolate", true);
}

ControlSpec read_control(const ConfigTable& t, ControlSpec s, const std::filesystem::path& base_dir) {
  s.label = t.text_or("label", s.label);
  s.target = t.choice_or("target", s.target, kTargetNames);
  s.figure = t.text_or("figure", s.figure);
  s.controller = t.choice_or("controller", s.controller, kControllerNames);
  read_method(t, s);
  s.load_pressure_input = t.boolean_or("load_pressure_input", s.load_pressure_input);
  if (t.has("anticipation")) s.anticipation = t.choice("anticipation", kAnticipationNames);
  if (t.has("anticipation_lead_s")) s.anticipation_lead_s = t.number("anticipation_lead_s", 0.0, 0.5);
  s.kp_rad_s_per_m = t.number_or("kp_rad_s_per_m", s.kp_rad_s_per_m, 1.0, 1e7);
  if (t.has("reference")) {
    ProfileSource source{base_dir, s.profile_table, s.profile_file};
    s.reference = read_reference(t.table("reference"), s.reference, ReferenceKinds::kAll, &source);
    s.profile_table = source.table;
    s.profile_file = source.file;
  }
  s.seconds = t.number_or("seconds", s.seconds, 0.01, 1e6);
  s.compensate_from_s = t.number_or("compensate_from_s", s.compensate_from_s, 0.0, 1e6);
  s.learn_from_s = t.number_or("learn_from_s", s.learn_from_s, 0.0, 1e6);
  s.model = t.choice_or("model", s.model, kModelSourceNames);
  s.null_fraction = t.number_or("null_fraction", s.null_fraction, 0.0, 1.0);
  s.null_policy = t.choice_or("null_policy", s.null_policy, kNullPolicyNames);
  if (t.has("load_mass_kg")) s.load_mass_kg = t.number("load_mass_kg", 0.0, 10000.0);
  if (t.has("accumulator_pa")) s.accumulator_pa = t.number("accumulator_pa", 1.0e5, 1.0e8);
  if (t.has("oil_temperature_c")) s.oil_temperature_c = t.number("oil_temperature_c", -20.0, 100.0);
  if (t.has("drift")) s.drift = t.boolean_or("drift", false);
  s.last_periods = static_cast<std::uint32_t>(t.integer_or("last_periods", s.last_periods, 1, 1000));
  s.settle_s = t.number_or("settle_s", s.settle_s, 0.0, 1e6);
  s.telemetry_every = static_cast<std::uint32_t>(t.integer_or("telemetry_every", s.telemetry_every, 1, 100000));
  return s;
}

// [control], then each [[variant]] over it; the whole file's keys are known after this.
std::vector<ControlSpec> read_variants(const ConfigTable& root, const std::filesystem::path& base_dir) {
  const ConfigTable control_table = root.table("control");
  const ControlSpec base = read_control(control_table, ControlSpec{}, base_dir);
  control_table.reject_unknown_keys();
  std::vector<ControlSpec> specs;
  ControlSpec inherited = base;  // a variant inherits the run, not its description
  inherited.label.clear();
  inherited.target = Target::kNone;
  inherited.figure.clear();
  for (const ConfigTable& v : root.tables("variant")) {
    ControlSpec s = read_control(v, inherited, base_dir);
    s.name = v.name("name");
    v.reject_unknown_keys();
    specs.push_back(s);
  }
  if (specs.empty()) specs.push_back(base);
  root.reject_unknown_keys();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (specs[i].name == specs[j].name) {
        throw ConfigError(root.source() + ": two variants are named '" + specs[i].name + "'");
      }
    }
  }
  return specs;
}

// The default learning rule, the model's build, the time scale, and what the controller
// needs of the scenario.
void settle(ControlSpec& s, const TrainingSpec& training, double time_scale, const std::string& where,
            std::ostream& out) {
  const bool direct = s.controller == control::Topology::kDirect;
  const ModelBuild from_training = training.build();
  if (!s.speed_sets) s.speed_sets = from_training.dense_speeds ? SpeedSets::kDenseNearZero : SpeedSets::kUniform;
  if (!s.interpolate) s.interpolate = from_training.interpolate;
  // One K_p for the training stage and the run, unless [training] gives its own.
  s.training_kp_rad_s_per_m = training.kp_given ? from_training.training_kp_rad_s_per_m : s.kp_rad_s_per_m;
  s.seconds *= time_scale;
  s.compensate_from_s *= time_scale;
  s.learn_from_s *= time_scale;
  if (s.controller != control::Topology::kPOnly && !training.present) {
    throw ConfigError(where + "it compensates, but there is no [training] (the model and its partitions come from it)");
  }
  if (s.settle_s > 0.0 && s.settle_s >= 0.5 * s.reference.period_s()) {
    throw ConfigError(where + "settle_s = " + fmt(s.settle_s) +
                      " s leaves nothing to score of each half reference period (" + fmt(0.5 * s.reference.period_s()) +
                      " s)");
  }
  // Anticipation by default (ours), measured over the evaluation set's every reference kind
  // (docs/results.md, Evaluation set); the paper profile pins the paper's h*(y_ref, v, y).
  if (s.controller != control::Topology::kIndirect &&
      s.anticipation.value_or(control::Anticipation::kNone) != control::Anticipation::kNone) {
    throw ConfigError(where + "anticipation is for indirect compensation: h* is asked at the reference's velocity");
  }
  if (!s.anticipation) {
    s.anticipation = s.controller == control::Topology::kIndirect ? control::Anticipation::kReferenceVelocity
                                                                  : control::Anticipation::kNone;
  }
  // The project's default learning, per compensator (names.h says which comparison chose it).
  if (s.learning == Learning::kDefault) s.learning = default_learning(s.controller, *s.anticipation);
  if (direct && s.profile == Profile::kProject &&
      (s.learning == Learning::kRecencyMean || s.learning == Learning::kTableLookup)) {
    out << "warning   variant '" << s.name << "': direct compensation learning the measured relation online "
        << "ended in a limit cycle whenever it was measured (docs/paper-method.md)\n";
  }
  if (s.anticipation_lead_s && *s.anticipation != control::Anticipation::kReferenceVelocity) {
    throw ConfigError(where + "anticipation_lead_s = " + fmt(*s.anticipation_lead_s) +
                      " s needs anticipation = \"reference-velocity\" (it leads the reference's velocity)");
  }
  if (direct && s.load_pressure_input) {
    throw ConfigError(where + "load_pressure_input is for indirect compensation; g*(y_ref, omega, v) has no P_l");
  }
  if (s.runtime != rt::Mode::kSerialCycle) {
    if (s.serial_keys_given) {
      throw ConfigError(where + "regulator and extrapolation_gain are the serial cycle's (runtime = \"serial-cycle\")");
    }
    s.regulator = RegulatorRate::kEveryTick;  // a profile's serial settings do not apply
    s.extrapolation_gain = ControlSpec{}.extrapolation_gain;
  }
}

void check_training_length(const TrainingSpec& training, double time_scale, const std::string& source) {
  if (training.present && training.runs.seconds_per_reference * time_scale < 0.01) {
    throw ConfigError(source + ": stage.seconds scaled by " + fmt(time_scale) +
                      " is under 10 ms per reference: too short to train on");
  }
}

rt::RuntimeConfig runtime_config(const ControlSpec& s, const ExperimentOptions& o) {
  rt::RuntimeConfig c;
  c.loop.mode = s.runtime;
  if ((o.realtime_pacing || o.realtime_setup) && c.loop.mode == rt::Mode::kLockstep) c.loop.mode = rt::Mode::kRealtime;
  if (o.realtime_setup) {
    c.threads = rt::ThreadPlacement::two_core();
    c.threads.require = o.require_realtime;
  }
  c.loop.period_ns = static_cast<std::int64_t>(std::llround(s.period_us * 1e3));
  const double ticks_per_s = 1e6 / s.period_us;
  c.loop.ticks = static_cast<std::uint64_t>(std::llround(s.seconds * ticks_per_s));
  c.schedule.batch_ticks = s.batch;
  c.schedule.activation_lag_ticks = s.lag;
  c.schedule.sample_every_ticks = s.samples == SampleRate::kOnePerCycle ? s.batch : 1;
  c.serial.regulator_every_tick = s.regulator == RegulatorRate::kEveryTick;
  c.serial.extrapolation_gain = s.extrapolation_gain;
  c.schedule.learn = s.controller != control::Topology::kPOnly && s.learning != Learning::kOff;
  c.schedule.learn_from_tick = static_cast<std::uint64_t>(std::llround(s.learn_from_s * ticks_per_s));
  return c;
}

control::CompensationConfig law_config(const ControlSpec& s, double stroke_m) {
  control::CompensationConfig c;
  c.topology = s.controller;
  c.load_pressure_input = s.load_pressure_input;
  c.anticipation = s.anticipation.value_or(control::Anticipation::kNone);
  c.anticipation_lead_s = s.anticipation_lead_s.value_or(0.0);
  c.regulator.gain_rad_s_per_m = s.kp_rad_s_per_m;
  const double ticks_per_s = 1e6 / s.period_us;
  c.compensate_from_tick = static_cast<std::uint64_t>(std::llround(s.compensate_from_s * ticks_per_s));
  c.learning_rule = learning_rule(s.learning);
  c.learning.forgetting = s.forgetting;
  c.conflict = s.conflict;
  c.feedback_error_rate = s.feedback_error_rate;
  // A learnt rule beyond these is nonsense and is refused: twice the motor's speed limit for
  // h*, twice the stroke for g*.
  c.consequent_bound = c.topology == control::Topology::kDirect ? 2.0 * stroke_m : 2.0 * c.regulator.limit_rad_s;
  return c;
}

// The run's configurations, checked against its length.
ControlRun plan_run(const ControlSpec& s, const ExperimentOptions& o, const plant::ActuatorParams& rig,
                    const std::string& where) {
  ControlRun run{s, runtime_config(s, o), law_config(s, rig.stroke_m)};
  run.runtime.safety = safety_for(rig);
  const rt::RuntimeConfig& c = run.runtime;
  const std::uint64_t needed = std::uint64_t{c.schedule.batch_ticks} + c.schedule.activation_lag_ticks;
  if (c.loop.ticks < needed) {
    throw ConfigError(where + "seconds = " + fmt(s.seconds) + " gives " + std::to_string(c.loop.ticks) +
                      " ticks, fewer than one learning batch plus its activation lag (" + std::to_string(needed) + ")");
  }
  if (run.compensates() && run.law.compensate_from_tick >= c.loop.ticks) {
    throw ConfigError(where + "compensate_from_s = " + fmt(s.compensate_from_s) +
                      " is not before the end of the run (seconds = " + fmt(s.seconds) + ")");
  }
  if (c.schedule.learn && c.schedule.learn_from_tick + needed > c.loop.ticks) {
    throw ConfigError(where + "learn_from_s = " + fmt(s.learn_from_s) +
                      " leaves less than one learning batch plus its lag before the end of the run (seconds = " +
                      fmt(s.seconds) + "): nothing would be learnt");
  }
  return run;
}

// A run keeps every tick's record (TelemetryRecorder) and the filled copy the metrics and the
// telemetry file are made from, beside the training record and the models.
void check_run_memory(const ControlRun& run, double training_bytes, const ExperimentOptions& o,
                      const std::string& where) {
  constexpr double kPerTick = 2.0 * sizeof(CompensationRecord) + 1.0;  // the records, and which arrived
  const double ticks = static_cast<double>(run.runtime.loop.ticks);
  std::ostringstream what;
  what << ticks << " ticks of records at " << kPerTick << " bytes";
  if (training_bytes > 0) what << ", and the training record's " << describe_bytes(training_bytes);
  check_memory_budget(ticks * kPerTick + training_bytes, o.memory_budget_bytes, where, what.str());
}

std::string variant_where(const ConfigTable& root, const ControlSpec& s) {
  return root.source() + ": variant '" + s.name + "': ";
}

}  // namespace

// A scenario's [safety] over the plant's (axis_safety.h): the safe stop and the watchdogs.
rt::SafetyConfig read_safety(const ConfigTable& root, rt::SafetyConfig s) {
  if (!root.has("safety")) return s;
  const ConfigTable t = root.table("safety");
  s.soft_limits = t.boolean_or("soft_limits", s.soft_limits);
  s.stop_deceleration_m_s2 = t.number_or("stop_deceleration_m_s2", s.stop_deceleration_m_s2, 0.01, 100.0);
  s.hold_s = t.number_or("hold_s", s.hold_s, 0.0, 60.0);
  s.sensor_timeout_s = t.number_or("sensor_timeout_s", s.sensor_timeout_s, 1e-4, 10.0);
  s.invalid_frames_trip =
      static_cast<std::uint32_t>(t.integer_or("invalid_frames_trip", s.invalid_frames_trip, 1, 100000));
  s.overruns_trip = static_cast<std::uint32_t>(t.integer_or("overruns_trip", s.overruns_trip, 1, 1000000));
  s.learner_stall_s = t.number_or("learner_stall_s", s.learner_stall_s, 0.01, 3600.0);
  s.limit_setpoints = t.boolean_or("limit_setpoints", s.limit_setpoints);
  s.setpoint_speed_max_m_s = t.number_or("setpoint_speed_max_m_s", s.setpoint_speed_max_m_s, 1e-4, 10.0);
  s.setpoint_accel_max_m_s2 = t.number_or("setpoint_accel_max_m_s2", s.setpoint_accel_max_m_s2, 1e-3, 1000.0);
  t.reject_unknown_keys();
  return s;
}

ControlPlan read_control_plan(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o,
                              std::ostream& out) {
  ControlPlan plan{read_plant_spec(root, meta, true, true), read_training(root), {}};
  (void)read_dds_placement(root);  // checked here with the rest; the DDS nodes read it themselves
  const rt::SafetyConfig safety = read_safety(root, safety_for(plan.rig.config.params));
  std::vector<ControlSpec> specs = read_variants(root, meta.base_dir);
  for (ControlSpec& s : specs) settle(s, plan.training, o.time_scale, variant_where(root, s), out);
  check_training_length(plan.training, o.time_scale, root.source());
  // One training record per K_p the runs' models are trained at.
  std::set<double> training_gains;
  for (const ControlSpec& s : specs) {
    if (s.controller != control::Topology::kPOnly) training_gains.insert(s.training_kp_rad_s_per_m);
  }
  const double training_bytes = static_cast<double>(std::max<std::size_t>(training_gains.size(), 1)) *
                                check_training_as_run(plan.training, plan.rig.config, o.time_scale, root.source());
  for (const ControlSpec& s : specs) {
    const std::string where = variant_where(root, s);
    const PlantConfig rig = run_plant(plan, s);
    const plant::ActuatorParams& params = rig.params;
    check_plant_as_run(params, rig, where);
    check_reference_feasible(s.reference, params, where);
    plan.runs.push_back(plan_run(s, o, plan.rig.config.params, where));
    plan.runs.back().runtime.safety = safety;
    check_run_memory(plan.runs.back(), training_bytes, o, where);
  }
  return plan;
}

training::ModelKind model_kind(const ControlSpec& s) noexcept {
  if (s.controller == control::Topology::kDirect) return training::ModelKind::kInverse;
  return s.load_pressure_input ? training::ModelKind::kCompensatorWithPressure : training::ModelKind::kCompensator;
}

ModelBuild model_build(const ControlSpec& s) noexcept {
  return {s.speed_sets.value_or(SpeedSets::kDenseNearZero) == SpeedSets::kDenseNearZero, s.interpolate.value_or(true),
          s.training_kp_rad_s_per_m};
}

std::string describe_controller(const ControlSpec& s) {
  if (s.controller == control::Topology::kPOnly) return "P regulator alone";
  const bool ahead = s.anticipation == control::Anticipation::kReferenceVelocity;  // settled
  const std::string v = ahead ? "v_ref" : "v";
  const std::string d = s.controller == control::Topology::kDirect ? "direct compensation g*(y_ref, omega, v)"
                        : s.load_pressure_input ? "indirect compensation h*(y_ref, " + v + ", y, P_l)"
                                                : "indirect compensation h*(y_ref, " + v + ", y)";
  if (s.learning == Learning::kOff) return d + ", no learning";
  return d + ", " + control::learning_rule_name(learning_rule(s.learning)) + " learning";
}

PlantConfig run_plant(const ControlPlan& plan, const ControlSpec& s) {
  PlantConfig p = plan.rig.config;
  if (!std::isnan(s.load_mass_kg)) p.params.load_mass_kg = s.load_mass_kg;
  if (!std::isnan(s.accumulator_pa)) p.params.accumulator_pa = s.accumulator_pa;
  if (!std::isnan(s.oil_temperature_c)) p.params.temperature_c = s.oil_temperature_c;
  if (s.drift) p.drift.enabled = *s.drift;
  return p;
}

plant::ActuatorParams run_params(const ControlPlan& plan, const ControlSpec& s) { return run_plant(plan, s).params; }

}  // namespace ehlc::io::detail
