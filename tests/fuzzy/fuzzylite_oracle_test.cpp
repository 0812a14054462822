// fuzzylite as a test oracle: it loads the FLL that to_fll() exports and must compute what
// RuleBase::infer() computes.
#include <fl/Headers.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "ehlc/fuzzy/completion.h"
#include "ehlc/fuzzy/persistence.h"
#include "test_data.h"

namespace ehlc::fuzzy {
namespace {

// FLL carries numbers with 17 significant digits and fuzzylite sums in a different order,
// so the two agree to rounding, well inside this tolerance.
constexpr double kTolerance = 1e-9;

void expect_same_outputs(const RuleBase& rb, int points, std::uint64_t seed) {
  // fuzzylite compares floating-point values with a tolerance (1e-6 by default), which snaps
  // memberships near a set's peak to 1; make it compare exactly-ish, as the engine does.
  fl::fuzzylite::setMachEps(1e-15);
  std::unique_ptr<fl::Engine> engine(fl::FllImporter().fromString(to_fll(rb)));
  std::string status;
  ASSERT_TRUE(engine->isReady(&status)) << status;
  ASSERT_EQ(engine->numberOfInputVariables(), rb.input_count());
  numeric::Random rng(seed);
  std::vector<double> x(rb.input_count());
  int compared = 0;
  for (int i = 0; i < points; ++i) {
    for (std::size_t j = 0; j < x.size(); ++j) {
      x[j] = rng.uniform(rb.input(j).min() - 0.2, rb.input(j).max() + 0.2);
      engine->getInputVariable(j)->setValue(x[j]);
    }
    engine->process();
    const double theirs = engine->getOutputVariable(0)->getValue();
    const Inference ours = rb.infer(x);
    if (!ours.defined && rb.null_policy() == NullPolicy::kExclude) {
      EXPECT_TRUE(std::isnan(theirs)) << "point " << i;
      continue;
    }
    // Under kAsZero an all-null neighbourhood concludes 0 in both (ours is flagged undefined).
    EXPECT_NEAR(ours.value, theirs, kTolerance) << "point " << i;
    ++compared;
  }
  EXPECT_GT(compared, points / 2);
}

TEST(FuzzyliteOracle, ExportedCompleteModelGivesTheEngineOutputs) {
  RuleBase rb = test::grid3(9);
  const auto data = test::sample3(test::smooth3, 20000, 4);
  extract(rb, data.x, data.u);
  ASSERT_EQ(rb.null_count(), 0U);
  expect_same_outputs(rb, 2000, 41);
}

TEST(FuzzyliteOracle, NullRulesAreOmittedOrConcludeZeroAsTheEngineDoes) {
  RuleBase rb({Partition::uniform("y_ref", -0.1, 0.1, 6), Partition::from_centres("v", {-0.2, -0.05, 0.0, 0.3}),
               Partition::uniform("y", -0.1, 0.1, 5)},
              "omega");
  const auto data = test::sample3(test::smooth3, 5000, 5);
  // Scale the generated points into this rule base's ranges.
  SampleMatrix x = data.x;
  x.col(0) *= 0.1;
  x.col(1) = (x.col(1).array() * 0.25 + 0.05).matrix();
  x.col(2) *= 0.1;
  extract(rb, x, data.u);
  perturb_to_null(rb, 0.4, 9);
  ASSERT_GT(rb.null_count(), 0U);
  expect_same_outputs(rb, 2000, 42);
  rb.set_null_policy(NullPolicy::kAsZero);
  expect_same_outputs(rb, 2000, 43);
}

}  // namespace
}  // namespace ehlc::fuzzy
