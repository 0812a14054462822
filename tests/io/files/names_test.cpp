// The name tables of io/files/names.h: each names every value of its enum once, parsing and printing
// are inverse, and where the engine names an enum too, the table says the same.
#include "ehlc/io/files/names.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

namespace ehlc::io {
namespace {

// Every entry round-trips, no name or value appears twice, and the table holds exactly the
// enum's values `all`.
template <typename E, std::size_t N>
void expect_round_trip(const Named<E> (&names)[N], const std::vector<E>& all) {
  std::set<std::string> seen_names;
  std::set<E> seen_values;
  for (const Named<E>& n : names) {
    EXPECT_TRUE(seen_names.insert(n.name).second) << "twice: " << n.name;
    EXPECT_TRUE(seen_values.insert(n.value).second) << "a value named twice, the second time " << n.name;
    ASSERT_TRUE(value_of(names, n.name).has_value()) << n.name;
    EXPECT_EQ(*value_of(names, n.name), n.value) << n.name;
    EXPECT_STREQ(name_of(names, n.value), n.name);
  }
  EXPECT_EQ(seen_values, std::set<E>(all.begin(), all.end()));
  EXPECT_FALSE(value_of(names, "no-such-name").has_value());
  EXPECT_FALSE(value_of(names, "").has_value());
}

TEST(Names, EveryTableRoundTrips) {
  using control::Topology;
  using rt::Mode;
  expect_round_trip(kScenarioKindNames, {ScenarioKind::kEngineDemo, ScenarioKind::kControl, ScenarioKind::kModel,
                                         ScenarioKind::kCharacteristic, ScenarioKind::kStability});
  expect_round_trip(kRuntimeNames, {Mode::kSingleThread, Mode::kLockstep, Mode::kRealtime, Mode::kSerialCycle});
  expect_round_trip(kControllerNames, {Topology::kPOnly, Topology::kIndirect, Topology::kDirect});
  expect_round_trip(kLearningNames, {Learning::kDefault, Learning::kRecencyMean, Learning::kTableLookup,
                                     Learning::kFeedbackError, Learning::kOff});
  expect_round_trip(kProfileNames, {Profile::kProject, Profile::kPaper});
  expect_round_trip(kConflictNames, {fuzzy::ConflictRule::kReplace, fuzzy::ConflictRule::kHigherDegree});
  expect_round_trip(kRegulatorRateNames, {RegulatorRate::kEveryTick, RegulatorRate::kPerCycle});
  expect_round_trip(kSampleRateNames, {SampleRate::kEveryTick, SampleRate::kOnePerCycle});
  expect_round_trip(kTargetNames,
                    {Target::kNone, Target::kIndirectWithLearning, Target::kIndirectWithoutLearning, Target::kEval});
  expect_round_trip(kAnticipationNames, {control::Anticipation::kNone, control::Anticipation::kReferenceVelocity});
  expect_round_trip(kModelSourceNames, {ModelSource::kTrained, ModelSource::kEmpty});
  expect_round_trip(kNullPolicyNames, {fuzzy::NullPolicy::kExclude, fuzzy::NullPolicy::kAsZero});
  using Shape = control::Reference::Shape;
  expect_round_trip(kShapeNames, {Shape::kSine, Shape::kTriangle, Shape::kStep, Shape::kTrapezoid, Shape::kSCurve,
                                  Shape::kMultiSine, Shape::kChirp, Shape::kProfile});
  expect_round_trip(kWaveShapeNames, {Shape::kSine, Shape::kTriangle});
  expect_round_trip(kSpeedSetsNames, {SpeedSets::kDenseNearZero, SpeedSets::kUniform});
  expect_round_trip(kModelExperimentNames, {ModelExperimentKind::kLoadUpdate, ModelExperimentKind::kInverse,
                                            ModelExperimentKind::kSimulatedDirect});
  expect_round_trip(kUpdatedModelNames, {training::ModelKind::kCompensator, training::ModelKind::kDirect});
  expect_round_trip(kAssignmentNames, {fuzzy::Assignment::kAllActive, fuzzy::Assignment::kWinner});
  expect_round_trip(kDatasetNames, {training::Dataset::kPumpInverse, training::Dataset::kSmooth3});
  expect_round_trip(kExtractionMethodNames,
                    {fuzzy::ExtractionMethod::kWangMendel, fuzzy::ExtractionMethod::kWeightedAverage});
}

TEST(Names, AgreeWithTheEnginesNames) {
  for (const Named<rt::Mode>& n : kRuntimeNames) EXPECT_STREQ(rt::mode_name(n.value), n.name);
  for (const Named<control::Topology>& n : kControllerNames) EXPECT_STREQ(control::topology_name(n.value), n.name);
  for (const Named<control::Reference::Shape>& n : kShapeNames) EXPECT_STREQ(control::shape_name(n.value), n.name);
  for (const Named<control::Reference::Shape>& n : kWaveShapeNames) EXPECT_STREQ(control::shape_name(n.value), n.name);
  for (const Named<training::Dataset>& n : kDatasetNames) {
    EXPECT_EQ(training::dataset_name(n.value), n.name);
  }
  // The scenario's learning names are the engine's rules.
  for (const control::LearningRule r : {control::LearningRule::kRecencyMean, control::LearningRule::kTableLookup,
                                        control::LearningRule::kFeedbackError}) {
    EXPECT_TRUE(value_of(kLearningNames, control::learning_rule_name(r))) << control::learning_rule_name(r);
  }
}

TEST(Names, ListInTheTablesOrder) {
  EXPECT_EQ(quoted_names(kRuntimeNames), "'lockstep', 'single-thread', 'realtime', 'serial-cycle'");
  EXPECT_EQ(quoted_names(kControllerNames), "'p-only', 'indirect', 'direct'");
  EXPECT_EQ(quoted_names(kLearningNames), "'default', 'recency-mean', 'table-lookup', 'feedback-error', 'off'");
}

// ---- ConfigTable's typed choices

std::string error_of(const std::string& text, void (*read)(const ConfigTable&)) {
  try {
    const toml::table doc = ConfigTable::parse(text, "n.toml");
    read(ConfigTable(doc, "n.toml", ""));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

void read_runtime(const ConfigTable& t) { EXPECT_EQ(t.choice("runtime", kRuntimeNames), rt::Mode::kSerialCycle); }
void read_shapes(const ConfigTable& t) {
  EXPECT_EQ(t.choices("shapes", kWaveShapeNames),
            (std::vector{control::Reference::Shape::kTriangle, control::Reference::Shape::kSine}));
}

TEST(Names, ConfigTableReadsChoicesAsEnums) {
  EXPECT_EQ(error_of("runtime = \"serial-cycle\"", read_runtime), "accepted");
  EXPECT_EQ(error_of("runtime = \"fastest\"", read_runtime),
            "n.toml: runtime = 'fastest' is not one of 'lockstep', 'single-thread', 'realtime', 'serial-cycle'");
  EXPECT_EQ(error_of("runtime = 3", read_runtime),
            "n.toml: runtime must be a string, one of 'lockstep', 'single-thread', 'realtime', 'serial-cycle'");
  EXPECT_EQ(error_of("", read_runtime), "n.toml: runtime is missing");
  EXPECT_EQ(error_of("shapes = [\"triangle\", \"sine\"]", read_shapes), "accepted");
  EXPECT_EQ(error_of("shapes = [\"sine\", \"square\"]", read_shapes),
            "n.toml: shapes[1] = 'square' is not one of 'sine', 'triangle'");
  EXPECT_EQ(error_of("shapes = []", read_shapes),
            "n.toml: shapes must be a non-empty array of strings, each one of 'sine', 'triangle'");
  const toml::table doc = ConfigTable::parse("", "n.toml");
  EXPECT_EQ(ConfigTable(doc, "n.toml", "").choice_or("null_policy", fuzzy::NullPolicy::kAsZero, kNullPolicyNames),
            fuzzy::NullPolicy::kAsZero);
}

}  // namespace
}  // namespace ehlc::io
