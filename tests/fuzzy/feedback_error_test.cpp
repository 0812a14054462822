// Feedback-error learning (online_learner.h): the regulator's output moves the active rules.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "ehlc/fuzzy/online_learner.h"

namespace ehlc::fuzzy {
namespace {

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

}  // namespace
}  // namespace ehlc::fuzzy
