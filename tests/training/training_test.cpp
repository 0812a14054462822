#include "ehlc/training/training.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ehlc/fuzzy/online_learner.h"

namespace ehlc::training {
namespace {

using control::Reference;
using fuzzy::ExtractionReport;
using fuzzy::Partition;
using fuzzy::RuleBase;
using plant::ActuatorParams;
using plant::SensorNoise;

TEST(Training, RecordsEveryReferenceAndExtractsTheThreeModels) {
  TrainingSpec spec;
  spec.references = {{Reference::Shape::kSine, 0.125, 0.04, 0.1}, {Reference::Shape::kTriangle, 0.125, 0.06, 0.1}};
  spec.seconds_per_reference = 10.0;
  const std::vector<TraceRow> rows = record_training(ActuatorParams{}, SensorNoise{}, spec);
  ASSERT_EQ(rows.size(), 20000U);
  EXPECT_DOUBLE_EQ(rows[10000].t_s, 0.0);  // the second run starts from rest at its own start
  ModelOptions options;
  options.sets = 9;
  for (const ModelKind kind :
       {ModelKind::kDirect, ModelKind::kInverse, ModelKind::kCompensator, ModelKind::kCompensatorWithPressure}) {
    ExtractionReport report;
    const RuleBase rb = extract_model(kind, rows, options, &report);
    const std::size_t inputs = kind == ModelKind::kCompensatorWithPressure ? 4 : 3;
    ASSERT_EQ(rb.input_count(), inputs) << model_name(kind);
    EXPECT_GT(report.rules_created, 20U) << model_name(kind);
    std::size_t defined = 0;
    const double rms = model_rms_error(kind, rb, rows, &defined);
    std::printf("  %-30s %3zu rules, RMS fit %.4g on %zu of %zu rows\n", model_name(kind), report.rules_created, rms,
                defined, rows.size());
    EXPECT_EQ(defined, rows.size()) << model_name(kind);
    // Speeds: symmetric about zero, zero a set's centre, sets crowding towards it.
    for (const Partition& p : rb.inputs()) {
      if (p.name() != "v" && p.name() != "omega") continue;
      const auto& c = p.centres();
      EXPECT_DOUBLE_EQ(c.front(), -c.back());
      EXPECT_DOUBLE_EQ(c[4], 0.0);
      EXPECT_LT(c[5] - c[4], c[8] - c[7]);
    }
  }
  // The compensator fits the pump speed that was measured to within a few rad/s.
  const RuleBase h = extract_model(ModelKind::kCompensator, rows, options);
  EXPECT_LT(model_rms_error(ModelKind::kCompensator, h, rows), 6.0);
  EXPECT_THROW((void)record_training(ActuatorParams{}, SensorNoise{}, TrainingSpec{}), std::invalid_argument);
}

}  // namespace
}  // namespace ehlc::training
