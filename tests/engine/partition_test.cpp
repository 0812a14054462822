#include "ehlc/engine/partition.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "ehlc/engine/random.h"

namespace ehlc::engine {
namespace {

TEST(Partition, MembershipsFormAStrongPartition) {
  const Partition uniform = Partition::uniform("x", -2.0, 3.0, 7);
  const Partition irregular = Partition::from_centres("x", {-1.0, -0.2, 0.0, 0.1, 2.5});
  Random rng(1);
  for (const Partition* p : {&uniform, &irregular}) {
    for (int i = 0; i < 5000; ++i) {
      const double x = rng.uniform(p->min() - 1.0, p->max() + 1.0);
      double sum = 0.0;
      int active = 0;
      for (std::size_t k = 0; k < p->size(); ++k) {
        const double mu = p->membership(k, x);
        EXPECT_GE(mu, 0.0);
        EXPECT_LE(mu, 1.0);
        sum += mu;
        active += mu > 0.0 ? 1 : 0;
      }
      EXPECT_NEAR(sum, 1.0, 1e-12) << "x = " << x;
      EXPECT_LE(active, 2);
      const Activation a = p->activate(x);
      EXPECT_NEAR(p->membership(a.lower + 1, x), a.upper_membership, 1e-12) << "x = " << x;
      EXPECT_NEAR(p->membership(a.lower, x), 1.0 - a.upper_membership, 1e-12) << "x = " << x;
    }
  }
}

TEST(Partition, SaturatesOutsideTheRange) {
  const Partition p = Partition::uniform("x", 0.0, 1.0, 5);
  EXPECT_EQ(p.activate(-10.0).lower, 0U);
  EXPECT_EQ(p.activate(-10.0).upper_membership, 0.0);
  EXPECT_EQ(p.activate(10.0).lower, 3U);
  EXPECT_EQ(p.activate(10.0).upper_membership, 1.0);
  EXPECT_EQ(p.membership(0, -10.0), 1.0);
  EXPECT_EQ(p.membership(4, 10.0), 1.0);
  EXPECT_EQ(p.activate(1.0).lower, 3U);
  EXPECT_EQ(p.activate(1.0).upper_membership, 1.0);
}

TEST(Partition, CentresAreExactAtTheSetPeaks) {
  const Partition p = Partition::uniform("x", -1.0, 1.0, 15);
  for (std::size_t k = 0; k < p.size(); ++k) EXPECT_NEAR(p.membership(k, p.centres()[k]), 1.0, 1e-15);
  EXPECT_EQ(p.centres().back(), 1.0);
}

TEST(Partition, RejectsBadSpecificationsWithAClearMessage) {
  auto message = [](auto&& make) {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message([] { (void)Partition::uniform("x", 1.0, 1.0, 5); }).find("empty"), std::string::npos);
  EXPECT_NE(message([] { (void)Partition::uniform("x", 0.0, 1.0, 1); }).find("between 2 and 255"), std::string::npos);
  EXPECT_NE(message([] { (void)Partition::uniform("x y", 0.0, 1.0, 3); }).find("'x y'"), std::string::npos);
  EXPECT_NE(message([] { (void)Partition::from_centres("x", {0.0, 1.0, 1.0}); }).find("centre 2"), std::string::npos);
  EXPECT_NE(message([] { (void)Partition::uniform("x", 0.0, std::numeric_limits<double>::infinity(), 3); }).find("finite"), std::string::npos);
}

}  // namespace
}  // namespace ehlc::engine
