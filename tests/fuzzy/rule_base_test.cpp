#include "ehlc/fuzzy/rule_base.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "ehlc/numeric/random.h"

namespace ehlc::fuzzy {
namespace {

// A rule base of n inputs with irregular and uniform partitions, random consequents and a
// share of null rules.
RuleBase random_rule_base(std::size_t n, std::uint64_t seed, double null_share, NullPolicy policy) {
  numeric::Random rng(seed);
  std::vector<Partition> inputs;
  for (std::size_t j = 0; j < n; ++j) {
    const std::string name = "x" + std::to_string(j);
    if (j % 2 == 0) {
      inputs.push_back(Partition::uniform(name, -1.0 - static_cast<double>(j), 2.0, 3 + 2 * j));
    } else {
      std::vector<double> c{-1.0};
      for (std::size_t k = 0; k < 4 + j; ++k) c.push_back(c.back() + rng.uniform(0.05, 1.0));
      inputs.push_back(Partition::from_centres(name, c));
    }
  }
  RuleBase rb(std::move(inputs), "u", policy);
  for (std::uint32_t c = 0; c < rb.cell_count(); ++c) {
    if (rng.uniform() >= null_share) rb.set_rule(c, rng.uniform(-5.0, 5.0), 1.0F);
  }
  return rb;
}

class SparseVersusFullGrid : public ::testing::TestWithParam<std::tuple<std::size_t, NullPolicy>> {};

TEST_P(SparseVersusFullGrid, AgreeTo1e12) {
  const auto [n, policy] = GetParam();
  const RuleBase rb = random_rule_base(n, 7 + n, 0.2, policy);
  numeric::Random rng(99);
  std::array<double, kMaxInputs> x{};
  int defined = 0;
  for (int i = 0; i < 2000; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      // Inside and outside the ranges, so saturation is covered too.
      x[j] = rng.uniform(rb.input(j).min() - 0.5, rb.input(j).max() + 0.5);
    }
    const std::span<const double> xs(x.data(), n);
    const Inference sparse = rb.infer(xs);
    const Inference full = rb.infer_full_grid(xs);
    ASSERT_EQ(sparse.defined, full.defined);
    EXPECT_NEAR(sparse.null_weight, full.null_weight, 1e-12);
    if (sparse.defined) {
      ++defined;
      EXPECT_NEAR(sparse.value, full.value, 1e-12);
    }
  }
  EXPECT_GT(defined, 1000);
}

INSTANTIATE_TEST_SUITE_P(OneToFiveInputs, SparseVersusFullGrid,
                         ::testing::Combine(::testing::Values(1, 2, 3, 4, 5),
                                            ::testing::Values(NullPolicy::kExclude, NullPolicy::kAsZero)),
                         [](const auto& param_info) {
                           return std::to_string(std::get<0>(param_info.param)) + "Inputs" +
                                  (std::get<1>(param_info.param) == NullPolicy::kExclude ? "NullsExcluded"
                                                                                         : "NullsAsZero");
                         });

TEST(RuleBase, StaysWithinTheValidConsequentsNextToANullCell) {
  // Close to a null cell's centre the valid firing is tiny; the answer must still be a centre
  // average of the valid rules, not rounding error magnified by the division.
  RuleBase rb({Partition::uniform("a", 0.0, 1.0, 2)}, "u");
  rb.set_rule(0, 1000.0, 1.0F);
  for (const double x : {1.0 - 1e-13, std::nextafter(1.0, 0.0), 1.0 - 1e-300}) {
    const std::array<double, 1> in{x};
    const Inference inf = rb.infer(in);
    if (inf.defined) {
      EXPECT_EQ(inf.value, 1000.0) << "x = " << x;
    }
  }
  RuleBase irregular({Partition::from_centres("a", {0.0, 0.3, 1.0})}, "u");
  irregular.set_rule(0, -40.0, 1.0F);
  irregular.set_rule(2, 500.0, 1.0F);
  const std::array<double, 1> near_null{0.3 - 1e-16};
  EXPECT_EQ(irregular.infer(near_null).value, -40.0);
  // Random points close to null centres of a 3-input model: within the valid consequents' range.
  RuleBase big = random_rule_base(3, 11, 0.5, NullPolicy::kExclude);
  numeric::Random rng(3);
  std::array<double, 3> x{};
  for (int i = 0; i < 20000; ++i) {
    const auto cell = static_cast<std::uint32_t>(rng.below(big.cell_count()));
    if (!big.rule(cell).is_null()) continue;
    big.cell_centre(cell, x);
    for (double& v : x) v += (rng.uniform() - 0.5) * 1e-9;
    ActiveCells active;
    ASSERT_TRUE(big.active_cells(x, active));
    double lo = 1e300;
    double hi = -1e300;
    for (std::uint32_t k = 0; k < active.count; ++k) {
      const Rule& r = big.rule(active.cell[k]);
      if (r.is_null()) continue;
      lo = std::min(lo, r.consequent);
      hi = std::max(hi, r.consequent);
    }
    const Inference inf = big.infer(x);
    if (!inf.defined) continue;
    EXPECT_GE(inf.value, lo - 1e-9 * std::abs(lo));
    EXPECT_LE(inf.value, hi + 1e-9 * std::abs(hi));
  }
}

TEST(RuleBase, ReproducesConsequentsAtCellCentres) {
  RuleBase rb = random_rule_base(3, 3, 0.0, NullPolicy::kExclude);
  std::array<double, 3> centre{};
  for (std::uint32_t c = 0; c < rb.cell_count(); ++c) {
    rb.cell_centre(c, centre);
    const Inference inf = rb.infer(centre);
    ASSERT_TRUE(inf.defined);
    EXPECT_NEAR(inf.value, rb.rule(c).consequent, 1e-12);
    EXPECT_EQ(inf.null_weight, 0.0);
  }
}

TEST(RuleBase, ReportsTheShareOfFiringOnNullRules) {
  RuleBase rb({Partition::uniform("a", 0.0, 1.0, 2)}, "u");
  rb.set_rule(0, 4.0, 1.0F);  // cell 1 stays null
  const std::array<double, 1> x{0.25};
  Inference inf = rb.infer(x);
  EXPECT_TRUE(inf.defined);
  EXPECT_DOUBLE_EQ(inf.value, 4.0);  // the null rule is left out of the normalisation
  EXPECT_DOUBLE_EQ(inf.null_weight, 0.25);
  rb.set_null_policy(NullPolicy::kAsZero);
  inf = rb.infer(x);
  EXPECT_DOUBLE_EQ(inf.value, 3.0);  // 0.75 * 4 + 0.25 * 0
  const std::array<double, 1> at_null{1.0};
  inf = rb.infer(at_null);
  EXPECT_FALSE(inf.defined);
  EXPECT_EQ(inf.null_weight, 1.0);
}

TEST(RuleBase, NaNOrMissingInputsGiveAnUndefinedResult) {
  const RuleBase rb = random_rule_base(3, 5, 0.0, NullPolicy::kExclude);
  const std::array<double, 3> nan{0.0, std::numeric_limits<double>::quiet_NaN(), 0.0};
  EXPECT_FALSE(rb.infer(nan).defined);
  const std::array<double, 2> short_input{0.0, 0.0};
  EXPECT_FALSE(rb.infer(short_input).defined);
}

TEST(RuleBase, RejectsInvalidGrids) {
  EXPECT_THROW(RuleBase({}, "u"), std::invalid_argument);
  EXPECT_THROW(RuleBase({Partition::uniform("a", 0, 1, 3), Partition::uniform("a", 0, 1, 3)}, "u"),
               std::invalid_argument);
  EXPECT_THROW(RuleBase({Partition::uniform("a", 0, 1, 3)}, "a"), std::invalid_argument);
  std::vector<Partition> huge;
  huge.reserve(4);
  for (int j = 0; j < 4; ++j) huge.push_back(Partition::uniform("x" + std::to_string(j), 0, 1, 255));
  EXPECT_THROW(RuleBase(huge, "u"), std::invalid_argument);
}

TEST(RuleBase, WinnerCellIsTheMaximumMembershipCell) {
  RuleBase rb({Partition::uniform("a", 0.0, 4.0, 5), Partition::uniform("b", 0.0, 2.0, 3)}, "u");
  std::uint32_t cell = 0;
  double degree = 0.0;
  const std::array<double, 2> x{2.8, 0.1};  // nearest centres a = 3, b = 0
  ASSERT_TRUE(rb.winner_cell(x, cell, degree));
  const std::array<std::uint32_t, 2> expected{3, 0};
  EXPECT_EQ(cell, rb.cell_index(expected));
  EXPECT_NEAR(degree, 0.8 * 0.9, 1e-12);
}

}  // namespace
}  // namespace ehlc::fuzzy
