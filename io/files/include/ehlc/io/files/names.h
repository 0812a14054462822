// The names that scenario files, the command line and metrics.json give to the values of each
// enum: one table per enum, defined here only. ConfigTable::choice and the CLI's checks parse
// with these tables, the outputs print with them, and an error lists a table's names in its
// order. The io enums of other rooms keep their tables beside them (LinkTiming in
// dds/io_pump.h, EnableMode and AxisRequest in nodes/axis_session.h, the benchmark's Load in
// tools/latency_bench.h). Where the engine names an enum too (rt::mode_name, control::topology_name,
// control::shape_name, training::dataset_name), the table agrees with it
// (tests/io/files/names_test.cpp).
#pragma once

#include <cstdint>

#include "ehlc/control/compensation.h"
#include "ehlc/control/reference.h"
#include "ehlc/fuzzy/extraction.h"
#include "ehlc/fuzzy/online_learner.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/io/base/config.h"
#include "ehlc/rt/config.h"
#include "ehlc/training/datasets.h"
#include "ehlc/training/training.h"

namespace ehlc::io {

// ---------------------------------------------------------------- [scenario]

/// What a scenario file runs (experiment.h describes each kind).
enum class ScenarioKind : std::uint8_t { kEngineDemo, kControl, kModel, kCharacteristic, kStability };
inline constexpr Named<ScenarioKind> kScenarioKindNames[] = {{"engine-demo", ScenarioKind::kEngineDemo},
                                                             {"control", ScenarioKind::kControl},
                                                             {"model", ScenarioKind::kModel},
                                                             {"characteristic", ScenarioKind::kCharacteristic},
                                                             {"stability", ScenarioKind::kStability}};

// ---------------------------------------------------------------- kind = "control"

/// runtime (and `ehlc control --mode`).
inline constexpr Named<rt::Mode> kRuntimeNames[] = {{"lockstep", rt::Mode::kLockstep},
                                                    {"single-thread", rt::Mode::kSingleThread},
                                                    {"realtime", rt::Mode::kRealtime},
                                                    {"serial-cycle", rt::Mode::kSerialCycle}};

/// controller.
inline constexpr Named<control::Topology> kControllerNames[] = {{"p-only", control::Topology::kPOnly},
                                                                {"indirect", control::Topology::kIndirect},
                                                                {"direct", control::Topology::kDirect}};

/// learning: what a run learns by. kDefault is resolved from the profile and the controller
/// before anything runs (experiments/src/control_plan.cpp); metrics.json says "off" for a run that does not learn.
enum class Learning : std::uint8_t { kDefault, kRecencyMean, kTableLookup, kFeedbackError, kOff };
inline constexpr Named<Learning> kLearningNames[] = {{"default", Learning::kDefault},
                                                     {"recency-mean", Learning::kRecencyMean},
                                                     {"table-lookup", Learning::kTableLookup},
                                                     {"feedback-error", Learning::kFeedbackError},
                                                     {"off", Learning::kOff}};

/// What a run learns by when it does not say (kDefault), for the project profile, each from a
/// comparison in the docs: feedback error for direct compensation (its measured relation
/// learnt online ended in a limit cycle, docs/paper-method.md) and for indirect compensation
/// with anticipation (the evaluation set, docs/scenarios.md); the recency mean of the measured
/// relation for indirect compensation with the paper's inputs h*(y_ref, v, y) (Fig. 28).
constexpr Learning default_learning(control::Topology topology, control::Anticipation anticipation) noexcept {
  const bool anticipating = anticipation == control::Anticipation::kReferenceVelocity;
  return topology == control::Topology::kDirect || anticipating ? Learning::kFeedbackError : Learning::kRecencyMean;
}

/// The compensator's rule for a resolved Learning (kOff learns nothing; its rule is unused).
constexpr control::LearningRule learning_rule(Learning learning) noexcept {
  switch (learning) {
    case Learning::kFeedbackError: return control::LearningRule::kFeedbackError;
    case Learning::kTableLookup: return control::LearningRule::kTableLookup;
    case Learning::kDefault:
    case Learning::kRecencyMean:
    case Learning::kOff: break;
  }
  return control::LearningRule::kRecencyMean;
}

/// profile: whose method a run follows by default (docs/paper-method.md): the project's, or
/// the paper's as written. A run's own keys override its profile's.
enum class Profile : std::uint8_t { kProject, kPaper };
inline constexpr Named<Profile> kProfileNames[] = {{"project", Profile::kProject}, {"paper", Profile::kPaper}};

/// conflict: how table-lookup learning settles a sample on a cell that holds a learnt rule.
inline constexpr Named<fuzzy::ConflictRule> kConflictNames[] = {{"replace", fuzzy::ConflictRule::kReplace},
                                                                {"higher-degree", fuzzy::ConflictRule::kHigherDegree}};

/// anticipation: the speed indirect compensation asks h* at (control::Anticipation).
inline constexpr Named<control::Anticipation> kAnticipationNames[] = {
    {"none", control::Anticipation::kNone}, {"reference-velocity", control::Anticipation::kReferenceVelocity}};

/// regulator: how often the serial cycle (runtime = "serial-cycle") computes the P regulator.
enum class RegulatorRate : std::uint8_t { kEveryTick, kPerCycle };
inline constexpr Named<RegulatorRate> kRegulatorRateNames[] = {{"every-tick", RegulatorRate::kEveryTick},
                                                               {"per-cycle", RegulatorRate::kPerCycle}};

/// samples: which ticks learning takes its samples from.
enum class SampleRate : std::uint8_t { kEveryTick, kOnePerCycle };
inline constexpr Named<SampleRate> kSampleRateNames[] = {{"every-tick", SampleRate::kEveryTick},
                                                         {"one-per-cycle", SampleRate::kOnePerCycle}};

/// target: the results table's claim that a run stands for.
/// `eval`: a run of the evaluation set (scenarios/eval/), held to 2 % steady (settled) error.
enum class Target : std::uint8_t { kNone, kIndirectWithLearning, kIndirectWithoutLearning, kEval };
inline constexpr Named<Target> kTargetNames[] = {{"none", Target::kNone},
                                                 {"indirect-with-learning", Target::kIndirectWithLearning},
                                                 {"indirect-without-learning", Target::kIndirectWithoutLearning},
                                                 {"eval", Target::kEval}};

/// model: the compensator a run starts from.
enum class ModelSource : std::uint8_t { kTrained, kEmpty };
inline constexpr Named<ModelSource> kModelSourceNames[] = {{"trained", ModelSource::kTrained},
                                                           {"empty", ModelSource::kEmpty}};

/// null_policy (and the engine demo's [model] null_policy).
inline constexpr Named<fuzzy::NullPolicy> kNullPolicyNames[] = {{"exclude", fuzzy::NullPolicy::kExclude},
                                                                {"as-zero", fuzzy::NullPolicy::kAsZero}};

/// A reference's shape.
inline constexpr Named<control::Reference::Shape> kShapeNames[] = {
    {"sine", control::Reference::Shape::kSine},      {"triangle", control::Reference::Shape::kTriangle},
    {"step", control::Reference::Shape::kStep},      {"trapezoid", control::Reference::Shape::kTrapezoid},
    {"s-curve", control::Reference::Shape::kSCurve}, {"multi-sine", control::Reference::Shape::kMultiSine},
    {"chirp", control::Reference::Shape::kChirp},    {"profile", control::Reference::Shape::kProfile}};

/// The periodic waves of the paper: [training] shapes, and a model experiment's reference.
inline constexpr Named<control::Reference::Shape> kWaveShapeNames[] = {
    {"sine", control::Reference::Shape::kSine}, {"triangle", control::Reference::Shape::kTriangle}};

/// [training] speed_sets: the partition of the piston speed.
enum class SpeedSets : std::uint8_t { kDenseNearZero, kUniform };
inline constexpr Named<SpeedSets> kSpeedSetsNames[] = {{"dense-near-zero", SpeedSets::kDenseNearZero},
                                                       {"uniform", SpeedSets::kUniform}};

// ---------------------------------------------------------------- kind = "model"

/// [experiment] name.
enum class ModelExperimentKind : std::uint8_t { kLoadUpdate, kInverse, kSimulatedDirect };
inline constexpr Named<ModelExperimentKind> kModelExperimentNames[] = {
    {"load-update", ModelExperimentKind::kLoadUpdate},
    {"inverse", ModelExperimentKind::kInverse},
    {"simulated-direct", ModelExperimentKind::kSimulatedDirect}};

/// [experiment] model: the model a load-update experiment updates.
inline constexpr Named<training::ModelKind> kUpdatedModelNames[] = {{"compensator", training::ModelKind::kCompensator},
                                                                    {"direct", training::ModelKind::kDirect}};

/// [experiment] assignment (and the engine demo's [online] assignment).
inline constexpr Named<fuzzy::Assignment> kAssignmentNames[] = {{"all-active", fuzzy::Assignment::kAllActive},
                                                                {"winner", fuzzy::Assignment::kWinner}};

// ---------------------------------------------------------------- kind = "engine-demo"

/// [data] function.
inline constexpr Named<training::Dataset> kDatasetNames[] = {{"pump-inverse", training::Dataset::kPumpInverse},
                                                             {"smooth3", training::Dataset::kSmooth3}};

/// [model] method.
inline constexpr Named<fuzzy::ExtractionMethod> kExtractionMethodNames[] = {
    {"wang-mendel", fuzzy::ExtractionMethod::kWangMendel},
    {"weighted-average", fuzzy::ExtractionMethod::kWeightedAverage}};

}  // namespace ehlc::io
