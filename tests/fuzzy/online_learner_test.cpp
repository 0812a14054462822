#include "ehlc/fuzzy/online_learner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "ehlc/fuzzy/extraction.h"
#include "test_data.h"

namespace ehlc::fuzzy {
namespace {

using test::grid3;
using test::sample3;
using test::smooth3;

// The "changed dynamics": a gain change and an offset, as a heavier load changes the inverse model.
double changed3(double a, double b, double c) { return 1.4 * smooth3(a, b, c) + 0.3; }

void feed(const OnlineLearner& learner, RuleBase& rb, const test::Samples& s) {
  for (Eigen::Index m = 0; m < s.x.rows(); ++m) {
    const std::span<const double> x(s.x.data() + m * 3, 3);
    (void)learner.update(rb, x, s.u[m]);
  }
}

class Relearning : public ::testing::TestWithParam<Assignment> {};

// A model trained on smooth3 is run on changed3: within 30 000 online samples (about 9 per
// cell of the 15^3 grid) its error must fall by at least 8x when every active cell learns
// (measured: 12x) and 4x when only the winner cell does (measured: 5.6x).
TEST_P(Relearning, OnlineLearningCutsTheErrorAfterTheTargetChanges) {
  RuleBase rb = grid3(15);
  const auto train = sample3(smooth3, 40000, 1);
  extract(rb, train.x, train.u);
  const auto test = sample3(changed3, 5000, 2);
  const double before = rms_error(rb, test.x, test.u);
  LearningConfig cfg;
  cfg.forgetting = 0.9;
  cfg.assignment = GetParam();
  const OnlineLearner learner(cfg);
  const auto online = sample3(changed3, 30000, 3);
  feed(learner, rb, online);
  const double after = rms_error(rb, test.x, test.u);
  std::printf("  %s: RMS error on the changed function %.4f before, %.4f after 30000 samples (%.1fx)\n",
              GetParam() == Assignment::kAllActive ? "all active cells" : "winner cell", before, after, before / after);
  EXPECT_GT(before / after, GetParam() == Assignment::kAllActive ? 8.0 : 4.0);
}

INSTANTIATE_TEST_SUITE_P(BothAssignments, Relearning, ::testing::Values(Assignment::kAllActive, Assignment::kWinner),
                         [](const auto& param_info) {
                           return std::string(param_info.param == Assignment::kAllActive ? "AllActiveCells"
                                                                                         : "WinnerCell");
                         });

TEST(OnlineLearner, KeepingTheHighestDegreeCouldNotHaveRelearnt) {
  // The control experiment for the test above: batch Wang-Mendel extraction of the new data
  // into the trained rule base keeps the old high-degree rules, so the error stays.
  RuleBase rb = grid3(15);
  const auto train = sample3(smooth3, 40000, 1);
  extract(rb, train.x, train.u);
  const auto test = sample3(changed3, 5000, 2);
  const double before = rms_error(rb, test.x, test.u);
  const auto online = sample3(changed3, 30000, 3);
  extract(rb, online.x, online.u);
  const double after = rms_error(rb, test.x, test.u);
  EXPECT_GT(after, 0.4 * before);
}

TEST(OnlineLearner, ANullCellGetsItsRuleFromTheFirstSample) {
  RuleBase rb = grid3(5);
  const OnlineLearner learner(LearningConfig{});
  const std::array<double, 3> x{0.0, 0.5, -0.5};  // exactly on a centre: one cell fires with 1
  const UpdateStats st = learner.update(rb, x, 2.5);
  EXPECT_TRUE(st.accepted);
  EXPECT_EQ(st.created, 1U);
  const Inference inf = rb.infer(x);
  ASSERT_TRUE(inf.defined);
  EXPECT_EQ(inf.value, 2.5);
}

TEST(OnlineLearner, WithoutForgettingItIsTheBatchWeightedMean) {
  RuleBase online = grid3(7);
  RuleBase batch = grid3(7);
  const auto data = sample3(smooth3, 5000, 8);
  LearningConfig cfg;
  cfg.forgetting = 1.0;
  feed(OnlineLearner(cfg), online, data);
  ExtractionOptions opt;
  opt.method = ExtractionMethod::kWeightedAverage;
  extract(batch, data.x, data.u, opt);
  for (std::uint32_t c = 0; c < batch.cell_count(); ++c) {
    ASSERT_EQ(online.rule(c).is_null(), batch.rule(c).is_null());
    // The same mean, up to rounding of the recursion and the float weights (measured: 2e-8).
    EXPECT_NEAR(online.rule(c).consequent, batch.rule(c).consequent, 1e-6) << "cell " << c;
  }
}

// A one-input rule base whose cell 1 fires with exactly w at x = w (sets at 0 and 1).
RuleBase one_cell() {
  RuleBase rb({Partition::uniform("a", 0.0, 1.0, 2)}, "u");
  return rb;
}

TEST(OnlineLearner, FollowsItsUpdateEquations) {
  LearningConfig cfg;
  cfg.forgetting = 0.9;
  cfg.assignment = Assignment::kWinner;
  const OnlineLearner learner(cfg);
  RuleBase rb = one_cell();
  rb.set_rule(1, 2.0, 3.0F);
  // x = 0.8: the winner is cell 1 with w = 0.8.
  const std::array<double, 1> x{0.8};
  (void)learner.update(rb, x, 7.0);
  const double s = (1.0 - 0.1 * 0.8) * 3.0 + 0.8;
  EXPECT_NEAR(rb.rule(1).weight, s, 1e-6);
  EXPECT_NEAR(rb.rule(1).consequent, 2.0 + (0.8 / s) * (7.0 - 2.0), 1e-6);
  // Repeated full visits take S to S_max = 1 / (1 - lambda) = 10, where the gain is (1 - lambda) w.
  const std::array<double, 1> at_centre{1.0};
  for (int i = 0; i < 400; ++i) (void)learner.update(rb, at_centre, 7.0);
  EXPECT_NEAR(rb.rule(1).weight, 10.0, 1e-4);
  const double before = rb.rule(1).consequent;
  (void)learner.update(rb, x, 17.0);
  EXPECT_NEAR(rb.rule(1).consequent - before, 0.1 * 0.8 * (17.0 - before), 1e-4);
  EXPECT_NEAR(rb.rule(1).weight, 10.0, 1e-4);  // S_max is a fixed point for every w
}

TEST(OnlineLearner, CapsEvidenceSoABatchTrainedRuleRelearnsAtTheSteadyGain) {
  LearningConfig cfg;
  cfg.forgetting = 0.95;
  cfg.assignment = Assignment::kWinner;
  const OnlineLearner learner(cfg);
  RuleBase rb = one_cell();
  rb.set_rule(1, 0.0, 1.0e5F);  // evidence of 100 000 samples
  const std::array<double, 1> at_centre{1.0};
  (void)learner.update(rb, at_centre, 1.0);
  EXPECT_NEAR(rb.rule(1).consequent, 0.05, 1e-9);  // gain (1 - lambda), not 1e-5
  EXPECT_NEAR(rb.rule(1).weight, 20.0, 1e-4);
}

TEST(OnlineLearner, WeakVisitsForgetLittle) {
  LearningConfig cfg;
  cfg.forgetting = 0.5;
  cfg.assignment = Assignment::kWinner;
  const OnlineLearner learner(cfg);
  RuleBase rb = one_cell();
  rb.set_rule(1, 0.0, 1.0F);
  const std::array<double, 1> weak{0.51};  // w = 0.51, just the winner
  (void)learner.update(rb, weak, 0.0);
  // Forgetting scales with w: (1 - 0.5 * 0.51) * 1 + 0.51, not 0.5 * 1 + 0.51.
  EXPECT_NEAR(rb.rule(1).weight, (1.0 - 0.5 * 0.51) + 0.51, 1e-6);
}

TEST(OnlineLearner, RefusesNonFiniteSamplesAndBadConfigs) {
  RuleBase rb = grid3(5);
  const OnlineLearner learner(LearningConfig{});
  const std::array<double, 3> x{0.0, std::numeric_limits<double>::infinity(), 0.0};
  EXPECT_FALSE(learner.update(rb, x, 1.0).accepted);
  const std::array<double, 3> ok{0.0, 0.0, 0.0};
  EXPECT_FALSE(learner.update(rb, ok, std::numeric_limits<double>::quiet_NaN()).accepted);
  EXPECT_EQ(rb.null_count(), rb.cell_count());
  LearningConfig bad;
  bad.forgetting = 0.0;
  EXPECT_THROW(OnlineLearner{bad}, std::invalid_argument);
  bad.forgetting = 1.01;
  EXPECT_THROW(OnlineLearner{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace ehlc::fuzzy

namespace ehlc::fuzzy {
namespace {

// Two inputs on [0, 1] with three sets each (centres 0, 0.5, 1): cell (i, j) is i + 3 j.
RuleBase grid2x3() {
  return RuleBase({Partition::uniform("a", 0.0, 1.0, 3), Partition::uniform("b", 0.0, 1.0, 3)}, "u");
}

const double xs[][2] = {{0.1, 0.8}, {0.2, 0.7}, {0.05, 0.9}, {0.6, 0.4}};

// The online table look-up on a hand-computed example. Memberships (triangles on 0, 0.5, 1):
//   (0.1, 0.8):  a: set 0 at 0.8,  b: set 2 at 0.6   -> cell 0 + 3*2 = 6, degree 0.48
//   (0.2, 0.7):  a: set 0 at 0.6,  b: set 1 at 0.6   -> cell 0 + 3*1 = 3, degree 0.36
//   (0.05, 0.9): a: set 0 at 0.9,  b: set 2 at 0.8   -> cell 6,           degree 0.72
//   (0.6, 0.4):  a: set 1 at 0.8,  b: set 1 at 0.8   -> cell 1 + 3*1 = 4, degree 0.64
TEST(TableLookup, ExtractsEachSampleIntoTheRuleOfItsWinnerCell) {
  RuleBase rb = grid2x3();
  const double u[] = {10.0, 20.0, 30.0, 40.0};
  UpdateStats s[4];
  for (int m = 0; m < 4; ++m) s[m] = table_lookup_update(rb, xs[m], u[m], ConflictRule::kReplace);
  EXPECT_EQ(s[0].created, 1U);
  EXPECT_EQ(s[1].created, 1U);
  EXPECT_EQ(s[2].created, 0U);  // cell 6 again: the newer rule replaces the stored one
  EXPECT_EQ(s[2].updated, 1U);
  EXPECT_EQ(s[3].created, 1U);
  EXPECT_EQ(rb.null_count(), 9U - 3U);
  EXPECT_DOUBLE_EQ(rb.rule(6).consequent, 30.0);
  EXPECT_FLOAT_EQ(rb.rule(6).weight, 0.72F);
  EXPECT_DOUBLE_EQ(rb.rule(3).consequent, 20.0);
  EXPECT_FLOAT_EQ(rb.rule(3).weight, 0.36F);
  EXPECT_DOUBLE_EQ(rb.rule(4).consequent, 40.0);
  EXPECT_FLOAT_EQ(rb.rule(4).weight, 0.64F);
  // Only the winner cell changes: no neighbour takes anything, no step size, no mean.
  for (const std::uint32_t c : {0U, 1U, 2U, 5U, 7U, 8U}) EXPECT_TRUE(rb.rule(c).is_null()) << c;
}

TEST(TableLookup, UnderTheHigherDegreeRuleAWeakerSampleLeavesTheRule) {
  RuleBase rb = grid2x3();
  (void)table_lookup_update(rb, xs[2], 30.0, ConflictRule::kHigherDegree);                       // cell 6 at 0.72
  const UpdateStats weaker = table_lookup_update(rb, xs[0], 10.0, ConflictRule::kHigherDegree);  // 0.48
  EXPECT_TRUE(weaker.accepted);
  EXPECT_EQ(weaker.kept, 1U);
  EXPECT_DOUBLE_EQ(rb.rule(6).consequent, 30.0);
  EXPECT_FLOAT_EQ(rb.rule(6).weight, 0.72F);
  const double stronger_x[] = {0.0, 1.0};  // cell 6 at degree 1
  const UpdateStats stronger = table_lookup_update(rb, stronger_x, 50.0, ConflictRule::kHigherDegree);
  EXPECT_EQ(stronger.updated, 1U);
  EXPECT_DOUBLE_EQ(rb.rule(6).consequent, 50.0);
  EXPECT_FLOAT_EQ(rb.rule(6).weight, 1.0F);
}

TEST(TableLookup, AnInterpolatedRuleIsReplacedAndABadSampleRefused) {
  RuleBase rb = grid2x3();
  rb.set_rule(6, 99.0, 5.0F, kRuleInterpolated);
  EXPECT_EQ(table_lookup_update(rb, xs[0], 10.0, ConflictRule::kHigherDegree).created, 1U);
  EXPECT_DOUBLE_EQ(rb.rule(6).consequent, 10.0);
  EXPECT_EQ(rb.rule(6).flags, 0U);
  const double nan_x[] = {std::nan(""), 0.5};
  EXPECT_FALSE(table_lookup_update(rb, nan_x, 1.0, ConflictRule::kReplace).accepted);
  EXPECT_FALSE(table_lookup_update(rb, xs[1], std::nan(""), ConflictRule::kReplace).accepted);
  EXPECT_EQ(rb.null_count(), 8U);
}

// Batch Wang-Mendel is the online table look-up under the higher-degree rule, row by row.
TEST(TableLookup, BatchWangMendelIsTheOnlineUpdateInOrder) {
  RuleBase batch = grid3(7);
  RuleBase online = grid3(7);
  const auto data = sample3(smooth3, 3000, 5);
  extract(batch, data.x, data.u);
  for (Eigen::Index m = 0; m < data.x.rows(); ++m) {
    (void)table_lookup_update(online, std::span<const double>(data.x.data() + m * 3, 3), data.u[m],
                              ConflictRule::kHigherDegree);
  }
  EXPECT_EQ(batch, online);
}

}  // namespace
}  // namespace ehlc::fuzzy
