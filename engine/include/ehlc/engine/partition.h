// Partition of one input variable into N triangular fuzzy sets.
//
// The sets form a strong partition: centres c_0 < c_1 < ... < c_{N-1}; set k is the
// triangle (c_{k-1}, c_k, c_{k+1}), and the edge sets are shoulders, so that for any x
//
//     sum_k mu_k(x) = 1,   and at most two neighbouring sets are active.
//
// The range of the variable is [c_0, c_{N-1}]; a value outside it saturates to the edge
// set (mu_0 = 1 below c_0, mu_{N-1} = 1 above c_{N-1}). Because only two sets are ever
// active, a value is described by Activation {lower, upper_membership}: set `lower` has
// membership 1 - upper_membership and set `lower + 1` has upper_membership.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace ehlc::engine {

inline constexpr std::size_t kMinSetsPerInput = 2;
inline constexpr std::size_t kMaxSetsPerInput = 255;

/// The two active sets of one input value.
struct Activation {
  std::uint32_t lower = 0;        ///< index of the lower active set; the upper is lower + 1
  double upper_membership = 0.0;  ///< membership of set lower + 1, in [0, 1]
};

/// Checks that a variable name is usable in files and FLL: non-empty, letters, digits, '_',
/// not starting with a digit. Throws std::invalid_argument naming `role` and the name.
void check_variable_name(const std::string& name, const char* role);

class Partition {
 public:
  /// N evenly spaced sets over [min, max]. Throws std::invalid_argument naming the problem
  /// (empty or inverted range, non-finite bounds, N outside [2, 255]).
  static Partition uniform(std::string name, double min, double max, std::size_t sets);

  /// Sets with the given centres, strictly increasing and finite (at least 2, at most 255).
  /// Throws std::invalid_argument naming the first offending centre.
  static Partition from_centres(std::string name, std::vector<double> centres);

  /// The active pair for x. O(1) for uniform partitions, O(log N) otherwise. A NaN input
  /// maps to the lower edge; callers that must detect NaN check it themselves (RuleBase::infer does).
  [[nodiscard]] Activation activate(double x) const noexcept {
    const double lo = centres_.front();
    if (!(x > lo)) return {0, 0.0};
    if (!(x < max_)) return {last_pair_, 1.0};
    if (uniform_) {
      const double t = (x - lo) * inv_step_;
      auto k = static_cast<std::uint32_t>(t);  // t >= 0 here
      if (k > last_pair_) k = last_pair_;
      const double frac = t - static_cast<double>(k);
      return {k, frac < 1.0 ? frac : 1.0};
    }
    return activate_nonuniform(x);
  }

  /// Membership of set `set` at x, evaluated directly from the triangle (reference path).
  [[nodiscard]] double membership(std::size_t set, double x) const noexcept;

  [[nodiscard]] std::size_t size() const noexcept { return centres_.size(); }
  [[nodiscard]] double min() const noexcept { return centres_.front(); }
  [[nodiscard]] double max() const noexcept { return max_; }
  [[nodiscard]] bool is_uniform() const noexcept { return uniform_; }
  [[nodiscard]] const std::vector<double>& centres() const noexcept { return centres_; }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

  friend bool operator==(const Partition& a, const Partition& b) noexcept {
    return a.name_ == b.name_ && a.centres_ == b.centres_ && a.uniform_ == b.uniform_;
  }

 private:
  Partition(std::string name, std::vector<double> centres, bool uniform);
  [[nodiscard]] Activation activate_nonuniform(double x) const noexcept;

  std::string name_;
  std::vector<double> centres_;
  bool uniform_ = false;
  double max_ = 0.0;
  double inv_step_ = 0.0;          // 1 / (c_{k+1} - c_k) for uniform partitions
  std::uint32_t last_pair_ = 0;    // N - 2: the highest valid `lower`
};

}  // namespace ehlc::engine
