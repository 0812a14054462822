// Data sets shared by the engine tests: seeded samples of known smooth functions.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ehlc/fuzzy/extraction.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/numeric/random.h"

namespace ehlc::test {

using Function3 = std::function<double(double, double, double)>;

/// A smooth 3-input function on [-1, 1]^3 with curvature and coupling in every input.
inline double smooth3(double a, double b, double c) { return std::sin(1.5 * a) + 0.5 * b * b - 0.3 * a * c + 0.2 * c; }

struct Samples {
  fuzzy::SampleMatrix x;
  Eigen::VectorXd u;
};

/// `count` points uniform in [-1, 1]^3 (or a sub-box), labelled by f.
inline Samples sample3(const Function3& f, std::size_t count, std::uint64_t seed, double lo = -1.0, double hi = 1.0) {
  numeric::Random rng(seed);
  Samples s{fuzzy::SampleMatrix(static_cast<Eigen::Index>(count), 3),
            Eigen::VectorXd(static_cast<Eigen::Index>(count))};
  for (Eigen::Index m = 0; m < s.x.rows(); ++m) {
    for (Eigen::Index j = 0; j < 3; ++j) s.x(m, j) = rng.uniform(lo, hi);
    s.u[m] = f(s.x(m, 0), s.x(m, 1), s.x(m, 2));
  }
  return s;
}

inline fuzzy::RuleBase grid3(std::size_t sets, fuzzy::NullPolicy policy = fuzzy::NullPolicy::kExclude) {
  using fuzzy::Partition;
  return fuzzy::RuleBase({Partition::uniform("a", -1.0, 1.0, sets), Partition::uniform("b", -1.0, 1.0, sets),
                          Partition::uniform("c", -1.0, 1.0, sets)},
                         "u", policy);
}

}  // namespace ehlc::test
