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
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <string>
#include <vector>

namespace ehlc::fuzzy {

inline constexpr std::size_t kMinSetsPerInput = 2;
inline constexpr std::size_t kMaxSetsPerInput = 255;

/// The two active sets of one input value.
struct Activation {
  std::uint32_t lower = 0;        ///< index of the lower active set; the upper is lower + 1
  double upper_membership = 0.0;  ///< membership of set lower + 1, in [0, 1]
};

/// Checks that a variable name is usable in files and FLL: 1 to 64 letters, digits or '_',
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

  // [rt-begin] inference, every tick
  /// The active pair for x. O(1) and branch-free for uniform partitions, O(log N) otherwise.
  /// A NaN input gives a valid pair and an unspecified membership (the upper edge for uniform
  /// partitions, the lower for others); callers reject NaN first (RuleBase::infer,
  /// active_cells and winner_cell do).
  [[nodiscard]] Activation activate(double x) const noexcept {
    if (uniform_) {
      // Branch-free: clamp the grid coordinate to [0, N-1].
      double t = (x - min_) * inv_step_;
      t = clamp_coordinate(t);
      const auto k_raw = static_cast<std::uint32_t>(t);
      const std::uint32_t k = k_raw < last_pair_ ? k_raw : last_pair_;
      return {k, t - static_cast<double>(k)};
    }
    return activate_nonuniform(x);
  }
  // [rt-end]

  /// Membership of set `set` at x, evaluated directly from the triangle (reference path).
  [[nodiscard]] double membership(std::size_t set, double x) const noexcept;

  [[nodiscard]] std::size_t size() const noexcept { return centres_.size(); }
  [[nodiscard]] double min() const noexcept { return min_; }
  [[nodiscard]] double max() const noexcept { return max_; }
  [[nodiscard]] bool is_uniform() const noexcept { return uniform_; }
  [[nodiscard]] const std::vector<double>& centres() const noexcept { return centres_; }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

  friend bool operator==(const Partition& a, const Partition& b) noexcept {
    return a.name_ == b.name_ && a.centres_ == b.centres_ && a.uniform_ == b.uniform_;
  }

 private:
  Partition(std::string name, std::vector<double> centres, bool uniform);

  // [rt-begin] called by activate
  // Clamps a grid coordinate to [0, N-1] without a branch (the compiler does not always turn
  // the ternaries into minsd/maxsd). A NaN becomes N-1, so converting the result to an
  // integer is always defined.
  [[nodiscard]] double clamp_coordinate(double t) const noexcept {
#if defined(__SSE2__)
    __m128d v = _mm_min_sd(_mm_set_sd(t), _mm_set_sd(last_coordinate_));  // NaN -> second operand
    v = _mm_max_sd(v, _mm_setzero_pd());
    return _mm_cvtsd_f64(v);
#else
    if (!(t < last_coordinate_)) return last_coordinate_;
    return t > 0.0 ? t : 0.0;
#endif
  }
  // [rt-end]
  [[nodiscard]] Activation activate_nonuniform(double x) const noexcept;

  // The fields activate() reads come first, so they share one cache line.
  bool uniform_ = false;
  std::uint32_t last_pair_ = 0;  // N - 2: the highest valid `lower`
  double min_ = 0.0;
  double inv_step_ = 0.0;         // 1 / (c_{k+1} - c_k) for uniform partitions
  double last_coordinate_ = 0.0;  // N - 1: the grid coordinate of the last centre
  double max_ = 0.0;
  std::vector<double> centres_;
  std::string name_;
};

}  // namespace ehlc::fuzzy
