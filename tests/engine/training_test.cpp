#include "ehlc/engine/training.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ehlc/engine/online_learner.h"

namespace ehlc::engine {
namespace {

TEST(Reference, TheTriangleRampsBetweenItsPeaks) {
  const Reference tri{Reference::Shape::kTriangle, 0.1, 0.05, 0.25};  // period 4 s
  EXPECT_NEAR(tri.at(0.0), 0.1, 1e-15);
  EXPECT_NEAR(tri.at(0.5), 0.125, 1e-15);  // rising at 0.1 m/s
  EXPECT_NEAR(tri.at(1.0), 0.15, 1e-15);   // the peak at a quarter period
  EXPECT_NEAR(tri.at(2.0), 0.1, 1e-15);
  EXPECT_NEAR(tri.at(3.0), 0.05, 1e-15);   // the trough
  EXPECT_NEAR(tri.at(4.5), 0.125, 1e-12);  // periodic
  const Reference sine{Reference::Shape::kSine, 0.1, 0.05, 0.25};
  EXPECT_NEAR(sine.at(1.0), 0.15, 1e-15);
  EXPECT_DOUBLE_EQ(sine.period_s(), 4.0);
}

TEST(FeedbackErrorLearning, ActiveRulesMoveByRateTimesFiringTimesError) {
  RuleBase rb({Partition::uniform("a", 0, 1, 3), Partition::uniform("b", 0, 1, 3)}, "u");
  for (std::uint32_t c = 0; c < rb.cell_count(); ++c) rb.set_rule(c, 1.0, 1.0F);
  const std::array<double, 2> x{0.25, 0.5};  // a between sets 0 and 1 (0.5 each), b on set 1
  const UpdateStats s = feedback_error_update(rb, x, 4.0, 0.1);
  EXPECT_TRUE(s.accepted);
  EXPECT_EQ(s.updated, 2U);
  EXPECT_DOUBLE_EQ(rb.rules()[0 + 3 * 1].consequent, 1.0 + 0.1 * 0.5 * 4.0);
  EXPECT_DOUBLE_EQ(rb.rules()[1 + 3 * 1].consequent, 1.0 + 0.1 * 0.5 * 4.0);
  EXPECT_DOUBLE_EQ(rb.rules()[2 + 3 * 1].consequent, 1.0);  // not active
  EXPECT_DOUBLE_EQ(rb.rules()[0].consequent, 1.0);
  EXPECT_FALSE(feedback_error_update(rb, std::array<double, 2>{NAN, 0.5}, 1.0, 0.1).accepted);
}

TEST(FeedbackErrorLearning, ANullRuleStartsFromWhatTheModelConcludes) {
  RuleBase rb({Partition::uniform("a", 0, 1, 2)}, "u");
  rb.set_rule(0, 3.0, 1.0F);  // rule 1 is null
  const std::array<double, 1> x{0.5};
  const UpdateStats s = feedback_error_update(rb, x, 2.0, 0.5);
  EXPECT_EQ(s.created, 1U);
  EXPECT_DOUBLE_EQ(rb.rules()[1].consequent, 3.0 + 0.5 * 0.5 * 2.0);  // the model said 3 there
  EXPECT_DOUBLE_EQ(rb.rules()[0].consequent, 3.0 + 0.5 * 0.5 * 2.0);
  EXPECT_FALSE(rb.rules()[1].is_null());
}

TEST(Training, RecordsEveryReferenceAndExtractsTheThreeModels) {
  TrainingSpec spec;
  spec.references = {{Reference::Shape::kSine, 0.125, 0.04, 0.1}, {Reference::Shape::kTriangle, 0.125, 0.06, 0.1}};
  spec.seconds_per_reference = 10.0;
  const std::vector<TraceRow> rows = record_training(ActuatorParams{}, SensorNoise{}, spec);
  ASSERT_EQ(rows.size(), 20000U);
  EXPECT_DOUBLE_EQ(rows[10000].t_s, 0.0);  // the second run starts from rest at its own start
  ModelOptions options;
  options.sets = 9;
  for (const ModelKind kind : {ModelKind::kDirect, ModelKind::kInverse, ModelKind::kCompensator,
                               ModelKind::kCompensatorWithPressure}) {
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
}  // namespace ehlc::engine
