#include "ehlc/fuzzy/extraction.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "ehlc/fuzzy/completion.h"
#include "test_data.h"

namespace ehlc::fuzzy {
namespace {

using test::grid3;
using test::sample3;
using test::smooth3;

// Training: 60 uniform samples of smooth3 per cell of the grid (so even the corner cells,
// an eighth of a cell's volume inside [-1, 1]^3, expect 7); test: 5 000 held-out points.
constexpr std::size_t kSamplesPerCell = 60;
constexpr std::size_t kTest = 5000;

double held_out_rms(std::size_t sets, ExtractionMethod method) {
  RuleBase rb = grid3(sets);
  const std::size_t train_count = kSamplesPerCell * sets * sets * sets;
  const auto train = sample3(smooth3, train_count, 11);
  const auto test = sample3(smooth3, kTest, 12);
  ExtractionOptions opt;
  opt.method = method;
  const ExtractionReport rep = extract(rb, train.x, train.u, opt);
  EXPECT_EQ(rep.samples, train_count);
  EXPECT_EQ(rb.null_count(), 0U) << train_count << " samples should cover every cell of " << sets << "^3";
  std::size_t defined = 0;
  const double rms = rms_error(rb, test.x, test.u, &defined);
  EXPECT_EQ(defined, kTest);
  std::printf("  %s, %zu sets per input: held-out RMS error %.5f\n",
              method == ExtractionMethod::kWangMendel ? "Wang-Mendel" : "weighted average", sets, rms);
  return rms;
}

// smooth3 spans about [-1.5, 2.2]; these bounds are about twice the measured errors.
TEST(Extraction, WangMendelReachesAStatedErrorThatFallsWithMoreSets) {
  const double e5 = held_out_rms(5, ExtractionMethod::kWangMendel);
  const double e9 = held_out_rms(9, ExtractionMethod::kWangMendel);
  const double e15 = held_out_rms(15, ExtractionMethod::kWangMendel);
  const double e25 = held_out_rms(25, ExtractionMethod::kWangMendel);
  EXPECT_LT(e15, 0.02);
  EXPECT_LT(e9, e5);
  EXPECT_LT(e15, e9);
  EXPECT_LT(e25, e15);
}

TEST(Extraction, WeightedAverageReachesAStatedErrorThatFallsWithMoreSets) {
  const double e5 = held_out_rms(5, ExtractionMethod::kWeightedAverage);
  const double e9 = held_out_rms(9, ExtractionMethod::kWeightedAverage);
  const double e15 = held_out_rms(15, ExtractionMethod::kWeightedAverage);
  EXPECT_LT(e15, 0.02);
  EXPECT_LT(e9, e5);
  EXPECT_LT(e15, e9);
}

TEST(Extraction, WangMendelKeepsTheHighestDegreeSample) {
  RuleBase rb({Partition::uniform("a", 0.0, 1.0, 3)}, "u");
  SampleMatrix x(3, 1);
  x << 0.6, 0.52, 0.45;  // all in the cell of set 1 (centre 0.5), degrees 0.8, 0.96, 0.9
  Eigen::VectorXd u(3);
  u << 1.0, 2.0, 3.0;
  const ExtractionReport rep = extract(rb, x, u);
  EXPECT_EQ(rep.rules_created, 1U);
  EXPECT_EQ(rep.conflicts, 2U);
  EXPECT_EQ(rep.replaced, 1U);
  EXPECT_EQ(rb.rule(1).consequent, 2.0);
  EXPECT_FLOAT_EQ(rb.rule(1).weight, 0.96F);
}

TEST(Extraction, SkipsNonFiniteRowsAndChecksShapes) {
  RuleBase rb = grid3(5);
  SampleMatrix x(2, 3);
  x << 0.0, std::numeric_limits<double>::quiet_NaN(), 0.0, 0.1, 0.2, 0.3;
  Eigen::VectorXd u(2);
  u << 1.0, 2.0;
  const ExtractionReport rep = extract(rb, x, u);
  EXPECT_EQ(rep.samples, 1U);
  EXPECT_EQ(rep.skipped, 1U);
  Eigen::VectorXd wrong(3);
  EXPECT_THROW(extract(rb, x, wrong), std::invalid_argument);
  SampleMatrix two_cols(2, 2);
  EXPECT_THROW(extract(rb, two_cols, u), std::invalid_argument);
}

TEST(Completion, SparseDataLeavesNullCellsThatInterpolationFills) {
  RuleBase rb = grid3(15);
  // Sparse data: 300 samples cannot cover 3375 cells.
  const auto train = sample3(smooth3, 300, 21);
  extract(rb, train.x, train.u);
  const std::size_t nulls = rb.null_count();
  EXPECT_GT(nulls, 3000U);
  const auto test = sample3(smooth3, kTest, 22);
  std::size_t defined_before = 0;
  const double rms_before = rms_error(rb, test.x, test.u, &defined_before);
  // Baseline: every null rule set to the mean of the learnt ones.
  RuleBase naive = rb;
  double mean = 0.0;
  for (const Rule& r : rb.rules()) mean += r.is_null() ? 0.0 : r.consequent;
  mean /= static_cast<double>(rb.cell_count() - nulls);
  for (std::uint32_t c = 0; c < naive.cell_count(); ++c) {
    if (naive.rule(c).is_null()) naive.set_rule(c, mean, 0.0F);
  }
  const double rms_naive = rms_error(naive, test.x, test.u);
  const CompletionReport rep = complete_by_interpolation(rb);
  EXPECT_EQ(rep.filled, nulls);
  EXPECT_EQ(rep.remaining, 0U);
  EXPECT_EQ(rb.null_count(), 0U);
  std::size_t defined_after = 0;
  const double rms_after = rms_error(rb, test.x, test.u, &defined_after);
  EXPECT_EQ(defined_after, kTest);
  std::printf(
      "  sparse: %zu null cells; %zu of %zu test points defined (RMS %.4f); after %zu waves all "
      "defined, RMS %.4f (nulls set to the mean instead: %.4f)\n",
      nulls, defined_before, kTest, rms_before, rep.waves, rms_after, rms_naive);
  EXPECT_LT(defined_before, kTest);
  // Interpolated rules must carry knowledge: clearly better than a constant fill.
  EXPECT_LT(rms_after, 0.6 * rms_naive);
  for (const Rule& r : rb.rules()) {
    if ((r.flags & kRuleInterpolated) != 0) {
      EXPECT_EQ(r.weight, 0.0F);
    }
  }
}

TEST(Completion, InterpolatesALinearFunctionClosely) {
  // Half the cells of a linear function, chosen at random: bracketed estimates are exact,
  // one-sided ones (near the edges) are not, so the interior error is small but not zero.
  RuleBase rb = grid3(9);
  std::array<double, 3> p{};
  numeric::Random rng(5);
  for (std::uint32_t c = 0; c < rb.cell_count(); ++c) {
    rb.cell_centre(c, p);
    if (rng.uniform() < 0.5) rb.set_rule(c, 2.0 * p[0] - p[1] + 0.5 * p[2], 1.0F);
  }
  complete_by_interpolation(rb);
  EXPECT_EQ(rb.null_count(), 0U);
  const auto test = sample3([](double a, double b, double c) { return 2.0 * a - b + 0.5 * c; }, 2000, 6, -0.7, 0.7);
  EXPECT_LT(rms_error(rb, test.x, test.u), 0.05);
}

TEST(Completion, WeighsBracketedAndOneSidedEstimatesAsDocumented) {
  // 3 x 3 grid on [0, 1]^2. The centre cell (1, 1) has a valid neighbour only on its left
  // along input a (one-sided, distance 0.5: q = 1) and is bracketed along input b by (1, 0)
  // and (1, 2) (span 1: q = 1), so theta = (left + (below + above) / 2) / 2.
  RuleBase rb({Partition::uniform("a", 0.0, 1.0, 3), Partition::uniform("b", 0.0, 1.0, 3)}, "u");
  auto cell = [&](std::uint32_t a, std::uint32_t b) {
    const std::array<std::uint32_t, 2> s{a, b};
    return rb.cell_index(s);
  };
  rb.set_rule(cell(0, 1), 4.0, 1.0F);
  rb.set_rule(cell(1, 0), 1.0, 1.0F);
  rb.set_rule(cell(1, 2), 3.0, 1.0F);
  complete_by_interpolation(rb);
  EXPECT_DOUBLE_EQ(rb.rule(cell(1, 1)).consequent, (4.0 + 2.0) / 2.0);
  EXPECT_EQ(rb.rule(cell(1, 1)).flags, kRuleInterpolated);
}

TEST(Completion, PerturbationNullsTheRequestedShareReproducibly) {
  RuleBase a = grid3(9);
  const auto train = sample3(smooth3, 20000, 31);
  extract(a, train.x, train.u);
  RuleBase b = a;
  const std::size_t valid = a.cell_count() - a.null_count();
  EXPECT_EQ(perturb_to_null(a, 0.3, 77), static_cast<std::size_t>(std::llround(0.3 * static_cast<double>(valid))));
  perturb_to_null(b, 0.3, 77);
  EXPECT_EQ(a, b);
  RuleBase c = grid3(9);
  extract(c, train.x, train.u);
  perturb_to_null(c, 0.3, 78);
  EXPECT_NE(a, c);
  EXPECT_THROW(perturb_to_null(c, 1.5, 1), std::invalid_argument);
}

}  // namespace
}  // namespace ehlc::fuzzy
