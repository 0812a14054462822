#include "ehlc/fuzzy/partition.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "ehlc/numeric/random.h"

namespace ehlc::fuzzy {
namespace {

TEST(Partition, MembershipsFormAStrongPartition) {
  const Partition uniform = Partition::uniform("x", -2.0, 3.0, 7);
  const Partition irregular = Partition::from_centres("x", {-1.0, -0.2, 0.0, 0.1, 2.5});
  numeric::Random rng(1);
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
  const Partition uniform = Partition::uniform("x", -1.0, 1.0, 15);
  const Partition irregular = Partition::from_centres("x", {-1.0, -0.2, 0.0, 0.1, 2.5});
  for (const Partition* p : {&uniform, &irregular}) {
    for (std::size_t k = 0; k < p->size(); ++k) {
      const double c = p->centres()[k];
      EXPECT_NEAR(p->membership(k, c), 1.0, 1e-15);
      // activate() names the same set, through either side of the pair.
      const Activation a = p->activate(c);
      const double mu_k = a.lower == k ? 1.0 - a.upper_membership : (a.lower + 1 == k ? a.upper_membership : 0.0);
      EXPECT_NEAR(mu_k, 1.0, 1e-12) << "centre " << k;
    }
  }
  EXPECT_EQ(uniform.centres().back(), 1.0);
}

TEST(Partition, InfiniteAndNaNInputsStayInRange) {
  const Partition p = Partition::uniform("x", -1.0, 1.0, 5);
  EXPECT_EQ(p.activate(std::numeric_limits<double>::infinity()).lower, 3U);
  EXPECT_EQ(p.activate(-std::numeric_limits<double>::infinity()).lower, 0U);
  EXPECT_LE(p.activate(std::numeric_limits<double>::quiet_NaN()).lower, 3U);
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
  EXPECT_NE(
      message([] { (void)Partition::uniform("x", 0.0, std::numeric_limits<double>::infinity(), 3); }).find("finite"),
      std::string::npos);
  EXPECT_NE(message([] { (void)Partition::uniform("x", -1e308, 1e308, 3); }).find("too wide"), std::string::npos);
  EXPECT_NE(message([] { (void)Partition::uniform("x", 0.0, 4e-324, 2); }).find("too wide or too narrow"),
            std::string::npos);
  EXPECT_NE(message([] { (void)Partition::uniform(std::string(65, 'x'), 0.0, 1.0, 2); }).find("longer than 64"),
            std::string::npos);
}

}  // namespace
}  // namespace ehlc::fuzzy
