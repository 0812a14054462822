// The real-time contract of the engine's hot path, proven rather than claimed: inference and
// the per-sample update make no heap call and are noexcept.
#include <gtest/gtest.h>

#include <type_traits>
#include <vector>

#include "../support/alloc_guard.h"
#include "ehlc/fuzzy/extraction.h"
#include "ehlc/fuzzy/online_learner.h"
#include "ehlc/numeric/random.h"
#include "test_data.h"

namespace ehlc::fuzzy {
namespace {

using test::AllocationGuard;

static_assert(noexcept(std::declval<const RuleBase&>().infer(std::span<const double>{})));
static_assert(noexcept(std::declval<const OnlineLearner&>().update(std::declval<RuleBase&>(), std::span<const double>{},
                                                                   0.0)));
static_assert(noexcept(std::declval<const Partition&>().activate(0.0)));
static_assert(noexcept(table_lookup_update(std::declval<RuleBase&>(), std::span<const double>{}, 0.0,
                                           ConflictRule::kReplace)));

TEST(AllocationGuard, CountsHeapCalls) {
  if (!AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  AllocationGuard guard;
  auto* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(guard.calls(), 4U);
}

TEST(RealTime, InferenceAndOnlineUpdatesMakeNoHeapCalls) {
  if (!AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  RuleBase rb = test::grid3(15);
  const auto data = test::sample3(test::smooth3, 20000, 1);
  extract(rb, data.x, data.u);
  LearningConfig winner_cfg;
  winner_cfg.assignment = Assignment::kWinner;
  const OnlineLearner all(LearningConfig{});
  const OnlineLearner winner(winner_cfg);
  const auto probe = test::sample3(test::smooth3, 2000, 2, -1.3, 1.3);
  double sink = 0.0;
  AllocationGuard guard;
  for (Eigen::Index m = 0; m < probe.x.rows(); ++m) {
    const std::span<const double> x(probe.x.data() + m * 3, 3);
    sink += rb.infer(x).value;
    (void)all.update(rb, x, probe.u[m]);
    (void)winner.update(rb, x, probe.u[m]);
    (void)table_lookup_update(rb, x, probe.u[m], m % 2 == 0 ? ConflictRule::kReplace : ConflictRule::kHigherDegree);
  }
  EXPECT_EQ(guard.calls(), 0U);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(RealTime, FiveIrregularInputsWithNullRulesMakeNoHeapCalls) {
  if (!AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  std::vector<Partition> inputs;
  inputs.reserve(5);
  for (int j = 0; j < 5; ++j)
    inputs.push_back(Partition::from_centres("x" + std::to_string(j), {-1.0, -0.3, 0.2, 1.0}));
  RuleBase rb(std::move(inputs), "u");
  numeric::Random rng(4);
  for (std::uint32_t c = 0; c < rb.cell_count(); c += 2) rb.set_rule(c, rng.uniform(), 1.0F);
  const OnlineLearner learner(LearningConfig{});
  std::array<double, 5> x{};
  double sink = 0.0;
  AllocationGuard guard;
  for (int i = 0; i < 2000; ++i) {
    for (double& v : x) v = rng.uniform(-1.2, 1.2);
    rb.set_null_policy(i % 2 == 0 ? NullPolicy::kExclude : NullPolicy::kAsZero);
    sink += rb.infer(x).value;
    (void)learner.update(rb, x, rng.uniform());
  }
  EXPECT_EQ(guard.calls(), 0U);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace ehlc::fuzzy
