// Rule base of a fuzzy model: one rule per cell of the input grid, with sparse inference.
//
// With n inputs partitioned into N_1 x ... x N_n triangular sets (partition.h), cell
// (k_1, ..., k_n) holds the rule of the paper's eq. (3):
//
//     R^(k): IF x_1 is A_1^(k_1) AND ... AND x_n is A_n^(k_n) THEN u is theta_k
//
// with a singleton consequent theta_k, a weight (the rule's degree or accumulated evidence,
// see extraction.h and online_learner.h) and a null flag for a cell no data has covered.
//
// Inference uses the product t-norm and centre-average defuzzification:
//
//     w_k(x) = prod_j mu_{j,k_j}(x_j)
//     u(x)   = sum_{k valid} w_k(x) theta_k / sum_{k counted} w_k(x)
//
// where "counted" is the valid (non-null) rules under NullPolicy::kExclude (the default),
// and every active rule under NullPolicy::kAsZero (null rules conclude 0: the paper's
// perturbed model, Fig. 23). Each input activates only two neighbouring sets, so only the
// 2^n cells of the hypercube around x have w_k > 0; infer() visits exactly those, never the
// whole grid. The share of firing strength that fell on null rules is reported, so a caller
// knows when an answer rests on missing knowledge.
//
// Memory layout: rules are stored contiguously, 16 bytes each, input 0 varying fastest,
// so the two cells along input 0 of every corner pair are neighbours in memory.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <new>
#include <span>
#include <string>
#include <vector>

#include "ehlc/fuzzy/partition.h"

namespace ehlc::fuzzy {

inline constexpr std::size_t kMaxInputs = 5;
inline constexpr std::size_t kMaxActiveCells = std::size_t{1} << kMaxInputs;
inline constexpr std::size_t kMaxCells = std::size_t{1} << 24;  // 16 Mi cells, 256 MiB

/// How null rules enter the centre-average normalisation.
enum class NullPolicy : std::uint8_t {
  kExclude = 0,  ///< null rules are left out; the answer rests on the valid rules around x
  kAsZero = 1,   ///< null rules conclude 0 and count in the normalisation (paper, Fig. 23)
};

/// Bits of Rule::flags.
enum RuleFlag : std::uint8_t {
  kRuleNull = 1U << 0,          ///< no data has covered this cell; consequent is meaningless
  kRuleInterpolated = 1U << 1,  ///< filled by interpolation from neighbouring rules (completion.h)
};

struct Rule {
  double consequent = 0.0;  ///< singleton conclusion theta_k
  float weight = 0.0F;      ///< degree (Wang-Mendel) or accumulated firing evidence S_k
  std::uint8_t flags = kRuleNull;
  std::uint8_t reserved[3] = {0, 0, 0};

  [[nodiscard]] bool is_null() const noexcept { return (flags & kRuleNull) != 0; }
  friend bool operator==(const Rule&, const Rule&) = default;
};
static_assert(sizeof(Rule) == 16, "Rule is laid out for 4 rules per 64-byte cache line");

/// Allocates rule tables on cache-line boundaries, so that the pair of rules next to each
/// other along input 0 never straddles two lines by accident of the heap's alignment.
template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  CacheLineAllocator() noexcept = default;
  template <typename U>
  // Implicit, as the Allocator requirements ask of the rebinding conversion.
  CacheLineAllocator(const CacheLineAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{64})); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete (p, std::align_val_t{64}); }
  template <typename U>
  friend bool operator==(const CacheLineAllocator&, const CacheLineAllocator<U>&) noexcept {
    return true;
  }
};

/// Result of one inference.
struct Inference {
  double value = 0.0;        ///< the model's conclusion; 0 when not defined
  double null_weight = 1.0;  ///< share of the firing strength on null rules, in [0, 1]
  bool defined = false;      ///< false when every active rule is null, or an input is NaN or missing
};

/// The cells active at one input point and their firing strengths (product of memberships).
struct ActiveCells {
  std::array<std::uint32_t, kMaxActiveCells> cell{};
  std::array<double, kMaxActiveCells> firing{};
  std::uint32_t count = 0;
};

class RuleBase {
 public:
  /// A rule base with every rule null. Throws std::invalid_argument when the inputs are
  /// empty or more than kMaxInputs, two inputs share a name, the output name is invalid,
  /// or the grid would exceed kMaxCells.
  RuleBase(std::vector<Partition> inputs, std::string output_name, NullPolicy null_policy = NullPolicy::kExclude);

  /// Sparse inference over the 2^n active cells. x must hold input_count() values; a shorter
  /// span or a NaN value gives an undefined result. Real-time safe: no allocation, no lock.
  [[nodiscard]] Inference infer(std::span<const double> x) const noexcept;

  /// Reference inference over the whole grid, O(cell_count()). For tests and checks only.
  [[nodiscard]] Inference infer_full_grid(std::span<const double> x) const noexcept;

  /// The active cells at x. Returns false (count = 0) when x is short or holds a NaN.
  bool active_cells(std::span<const double> x, ActiveCells& out) const noexcept;

  /// The cell of the maximum-membership set of every input (Wang-Mendel's assignment) and
  /// its degree, the product of those memberships. Returns false when x is short or NaN.
  bool winner_cell(std::span<const double> x, std::uint32_t& cell, double& degree) const noexcept;

  [[nodiscard]] std::size_t input_count() const noexcept { return inputs_.size(); }
  [[nodiscard]] const Partition& input(std::size_t i) const noexcept { return inputs_[i]; }
  [[nodiscard]] const std::vector<Partition>& inputs() const noexcept { return inputs_; }
  [[nodiscard]] const std::string& output_name() const noexcept { return output_name_; }
  [[nodiscard]] NullPolicy null_policy() const noexcept { return null_policy_; }
  void set_null_policy(NullPolicy p) noexcept { null_policy_ = p; }

  [[nodiscard]] std::size_t cell_count() const noexcept { return rules_.size(); }
  [[nodiscard]] std::size_t null_count() const noexcept;
  [[nodiscard]] std::span<const Rule> rules() const noexcept { return rules_; }
  [[nodiscard]] std::span<Rule> rules() noexcept { return rules_; }
  [[nodiscard]] const Rule& rule(std::size_t cell) const noexcept { return rules_[cell]; }

  /// Stride of input j in the cell index (input 0 varies fastest).
  [[nodiscard]] std::uint32_t stride(std::size_t j) const noexcept { return strides_[j]; }
  /// Cell index of the set indices (one per input); indices must be in range.
  [[nodiscard]] std::uint32_t cell_index(std::span<const std::uint32_t> sets) const noexcept;
  /// Set indices of a cell, written to sets[0..input_count()).
  void cell_sets(std::uint32_t cell, std::span<std::uint32_t> sets) const noexcept;
  /// Position of the cell's centre, written to point[0..input_count()).
  void cell_centre(std::uint32_t cell, std::span<double> point) const noexcept;

  /// Makes cell a valid rule with the given consequent and weight (flags cleared but `extra_flags`).
  void set_rule(std::uint32_t cell, double consequent, float weight, std::uint8_t extra_flags = 0) noexcept;
  /// Makes cell null: consequent 0, weight 0, flags = kRuleNull.
  void set_null(std::uint32_t cell) noexcept;

  friend bool operator==(const RuleBase&, const RuleBase&) = default;

 private:
  std::vector<Partition> inputs_;
  std::string output_name_;
  NullPolicy null_policy_ = NullPolicy::kExclude;
  std::array<std::uint32_t, kMaxInputs> strides_{};
  std::array<std::uint32_t, kMaxActiveCells> corner_offsets_{};  // cell offset of each corner from the base cell
  std::vector<Rule, CacheLineAllocator<Rule>> rules_;
};

}  // namespace ehlc::fuzzy
