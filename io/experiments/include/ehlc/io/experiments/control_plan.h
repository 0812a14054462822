// Internal to kind = "control" (experiments/src/control_plan.cpp reads, experiments/src/control_experiment.cpp runs): a
// control scenario read and checked as a whole, every run's runtime and control-law configuration settled before the
// first one starts.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ehlc/control/compensation.h"
#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/rt/config.h"

namespace ehlc::io::detail {

/// One run of a control scenario: [control] with a [[variant]]'s keys over it.
struct ControlSpec {
  std::string name = "run";
  std::string label;
  Target target = Target::kNone;
  std::string figure;  ///< the paper's figure this run stands for in the results' comparison
  control::Topology controller = control::Topology::kIndirect;
  Profile profile = Profile::kProject;
  Learning learning = Learning::kDefault;  ///< resolved by read_control_plan: never kDefault after it
  fuzzy::ConflictRule conflict = fuzzy::ConflictRule::kReplace;
  double forgetting = 0.99;
  double feedback_error_rate = 3.0e-3;
  bool load_pressure_input = false;
  /// The speed h* is asked at; unset: the profile's default, settled by read_control_plan
  /// (the project's indirect compensation: the reference's velocity; else none).
  std::optional<control::Anticipation> anticipation;
  /// With anticipation: h* asked at v_ref + lead a_ref (control::CompensationConfig); unset: 0.
  std::optional<double> anticipation_lead_s;
  double kp_rad_s_per_m = control::PRegulator{}.gain_rad_s_per_m;  ///< the run's K_p
  /// The K_p its model is trained at: [training]'s kp_rad_s_per_m if it gives one, else the
  /// run's own (settled by read_control_plan).
  double training_kp_rad_s_per_m = control::PRegulator{}.gain_rad_s_per_m;
  Reference reference;
  /// A profile reference's points (reference.profile points into them) and its file.
  std::shared_ptr<const control::ProfileTable> profile_table;
  std::string profile_file;
  double seconds = 60.0;  ///< these three are scaled by the time scale
  double compensate_from_s = 0.0;
  double learn_from_s = 0.0;
  rt::Mode runtime = rt::Mode::kLockstep;
  double period_us = 1000.0;
  std::uint32_t batch = 200;
  std::uint32_t lag = 200;
  SampleRate samples = SampleRate::kEveryTick;
  RegulatorRate regulator = RegulatorRate::kEveryTick;  ///< runtime = "serial-cycle" only
  double extrapolation_gain = 1.0;                      ///< runtime = "serial-cycle" only
  bool serial_keys_given = false;                       ///< the file set regulator or extrapolation_gain
  /// The trained model's speed partition and offline interpolation; unset: [training]'s.
  std::optional<SpeedSets> speed_sets;
  std::optional<bool> interpolate;
  ModelSource model = ModelSource::kTrained;
  double null_fraction = 0.0;
  fuzzy::NullPolicy null_policy = fuzzy::NullPolicy::kExclude;
  double load_mass_kg = kNoOverride;
  /// The run's plant where it leaves the training point (the training stage keeps the rig's):
  /// the accumulator's charge and the oil's temperature at the start, and the drift from them.
  double accumulator_pa = kNoOverride;
  double oil_temperature_c = kNoOverride;
  std::optional<bool> drift;
  std::uint32_t last_periods = 3;
  /// > 0: the settled error leaves out this long after each move's start (a step's settling).
  double settle_s = 0.0;
  std::uint32_t telemetry_every = 10;
};

/// A run with the configurations it runs with.
struct ControlRun {
  ControlSpec spec;
  rt::RuntimeConfig runtime;
  control::CompensationConfig law;

  [[nodiscard]] bool compensates() const noexcept { return law.topology != control::Topology::kPOnly; }
  [[nodiscard]] double period_s() const noexcept { return static_cast<double>(runtime.loop.period_ns) * 1e-9; }
};

/// A control scenario, read and checked.
struct ControlPlan {
  PlantSpec rig;
  TrainingSpec training;
  std::vector<ControlRun> runs;  ///< one per [[variant]], or [control] alone
};

/// Reads the whole scenario and checks every run (throws ConfigError naming the file, the
/// variant and the key); warns on `out` about a run expected to become unstable.
ControlPlan read_control_plan(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o,
                              std::ostream& out);

/// The model the run's compensator uses, trained by the scenario's training stage.
training::ModelKind model_kind(const ControlSpec& s) noexcept;
/// How that model is built (speed partition, interpolation), as the run settled it.
ModelBuild model_build(const ControlSpec& s) noexcept;
/// "indirect compensation h*(y_ref, v, y), measured-relation learning", for the report.
std::string describe_controller(const ControlSpec& s);

/// The simulated plant a run meets: the rig's, with the run's load, accumulator charge, oil
/// temperature and drift where the run gives them.
PlantConfig run_plant(const ControlPlan& plan, const ControlSpec& s);
/// Its parameters (run_plant(plan, s).params).
plant::ActuatorParams run_params(const ControlPlan& plan, const ControlSpec& s);

/// Which scenario file a run comes from, as the run description names it.
struct RunIdentity {
  std::string scenario_name;
  std::string scenario_text;  ///< the file's text (its FNV-1a is the scenario hash)
  double time_scale = 1.0;
  std::uint32_t index = 0;  ///< the run's place in the session (the runs being run)
  std::uint32_t count = 1;  ///< runs in the session
};

}  // namespace ehlc::io::detail
