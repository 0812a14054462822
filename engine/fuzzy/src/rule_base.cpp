#include "ehlc/fuzzy/rule_base.h"

#include <stdexcept>

namespace ehlc::fuzzy {
namespace {

// Sums of one inference: firing on valid rules, firing on null rules, and sum of w * theta.
struct Sums {
  double valid = 0.0;
  double null = 0.0;
  double weighted = 0.0;

  // Branch-free: `valid_bit` is 1 for a valid rule, 0 for a null one. A null rule's
  // consequent is always a finite value (0, set_null), so 0 * w * theta adds nothing.
  void add(const Rule& r, double w) noexcept {
    const double valid_w = static_cast<double>((r.flags & kRuleNull) ^ 1U) * w;
    valid += valid_w;
    null += w - valid_w;
    weighted += valid_w * r.consequent;
  }

  [[nodiscard]] Inference finish(NullPolicy policy) const noexcept {
    const double total = valid + null;
    Inference out;
    out.null_weight = total > 0.0 ? null / total : 1.0;
    out.defined = valid > 0.0;
    const double denominator = policy == NullPolicy::kAsZero ? total : valid;
    out.value = out.defined ? weighted / denominator : 0.0;
    return out;
  }
};

// [rt-begin] inference, every tick
// Sparse inference with the input count known at compile time, so the loops unroll.
//
// With the product t-norm, sum_k w_k(x) g_k over the 2^N active corners is the multilinear
// interpolation of g between the corners, with the upper memberships as coordinates. So the
// numerator (g_k = valid_k theta_k) and the valid firing (g_k = valid_k) are each reduced one
// input at a time with (1 - f) a + f b: 2^N - 1 interpolations of depth N rather than 2^N
// products summed in a serial chain. The convex form matters near a null cell: there the valid
// firing is tiny, and a + f (b - a) would leave a rounding error in the numerator that the
// division magnifies. The total firing is 1 (strong partitions), so the null
// share is 1 - valid firing. Corner k takes the upper set of input j when bit j of k is set.
template <std::size_t N>
Inference infer_n(const double* x, const Partition* parts, const std::uint32_t* strides,
                  const std::uint32_t* corner_offsets, const Rule* rules, NullPolicy policy) noexcept {
  constexpr std::size_t kCorners = std::size_t{1} << N;
  std::array<double, N> f{};
  std::array<double, N> g{};  // 1 - f: the convex form g a + f b stays within [a, b]
  std::uint32_t base = 0;
#pragma GCC unroll 5
  for (std::size_t j = 0; j < N; ++j) {
    const double xj = x[j];
    if (xj != xj) return {};  // NaN input: no conclusion
    const Activation a = parts[j].activate(xj);
    f[j] = a.upper_membership;
    g[j] = 1.0 - a.upper_membership;
    base += a.lower * strides[j];
  }
  const Rule* const at = rules + base;
  std::uint32_t flags = 0;
#pragma GCC unroll 32
  for (std::size_t k = 0; k < kCorners; ++k) flags |= at[corner_offsets[k]].flags;
  std::array<double, kCorners> num{};
  if ((flags & kRuleNull) == 0) {
    // Fast path, every active rule valid: the valid firing is 1 and only the numerator is needed.
#pragma GCC unroll 32
    for (std::size_t k = 0; k < kCorners; ++k) num[k] = at[corner_offsets[k]].consequent;
    std::size_t width = kCorners;
#pragma GCC unroll 5
    for (std::size_t j = 0; j < N; ++j) {
      width /= 2;
#pragma GCC unroll 16
      for (std::size_t m = 0; m < width; ++m) num[m] = num[2 * m] + f[j] * (num[2 * m + 1] - num[2 * m]);
    }
    return {num[0], 0.0, true};
  }
  std::array<double, kCorners> valid{};
#pragma GCC unroll 32
  for (std::size_t k = 0; k < kCorners; ++k) {
    // 1 for a valid rule, 0 for a null one; a null rule's consequent is always finite (0).
    const Rule& r = at[corner_offsets[k]];
    valid[k] = static_cast<double>((r.flags & kRuleNull) ^ 1U);
    num[k] = valid[k] * r.consequent;
  }
  std::size_t width = kCorners;
#pragma GCC unroll 5
  for (std::size_t j = 0; j < N; ++j) {
    width /= 2;
#pragma GCC unroll 16
    for (std::size_t m = 0; m < width; ++m) {
      num[m] = g[j] * num[2 * m] + f[j] * num[2 * m + 1];
      valid[m] = g[j] * valid[2 * m] + f[j] * valid[2 * m + 1];
    }
  }
  Inference out;
  const double v = valid[0];
  out.defined = v > 0.0;
  const double null_share = 1.0 - v;
  out.null_weight = null_share > 0.0 ? null_share : 0.0;
  const double denominator = policy == NullPolicy::kAsZero ? 1.0 : v;
  out.value = out.defined ? num[0] / denominator : 0.0;
  return out;
}
// [rt-end]

}  // namespace

RuleBase::RuleBase(std::vector<Partition> inputs, std::string output_name, NullPolicy null_policy)
    : inputs_(std::move(inputs)), output_name_(std::move(output_name)), null_policy_(null_policy) {
  if (inputs_.empty() || inputs_.size() > kMaxInputs) {
    throw std::invalid_argument("a rule base needs 1 to " + std::to_string(kMaxInputs) + " inputs, not " +
                                std::to_string(inputs_.size()));
  }
  check_variable_name(output_name_, "output variable");
  std::size_t cells = 1;
  for (std::size_t j = 0; j < inputs_.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      if (inputs_[i].name() == inputs_[j].name()) {
        throw std::invalid_argument("inputs " + std::to_string(i) + " and " + std::to_string(j) + " share the name '" +
                                    inputs_[j].name() + "'");
      }
    }
    if (inputs_[j].name() == output_name_) {
      throw std::invalid_argument("output variable '" + output_name_ + "' has the name of an input");
    }
    strides_[j] = static_cast<std::uint32_t>(cells);
    cells *= inputs_[j].size();
    if (cells > kMaxCells) {
      throw std::invalid_argument("the grid of " + std::to_string(inputs_.size()) + " inputs has more than " +
                                  std::to_string(kMaxCells) + " cells; use fewer sets per input");
    }
  }
  rules_.assign(cells, Rule{});
  for (std::size_t k = 0; k < (std::size_t{1} << inputs_.size()); ++k) {
    std::uint32_t offset = 0;
    for (std::size_t j = 0; j < inputs_.size(); ++j) offset += ((k >> j) & 1U) != 0 ? strides_[j] : 0U;
    corner_offsets_[k] = offset;
  }
}

// [rt-begin] inference, every tick
Inference RuleBase::infer(std::span<const double> x) const noexcept {
  const std::size_t n = inputs_.size();
  if (x.size() < n) return {};
  const double* xp = x.data();
  const Partition* p = inputs_.data();
  const std::uint32_t* st = strides_.data();
  const std::uint32_t* off = corner_offsets_.data();
  const Rule* r = rules_.data();
  switch (n) {
    case 1: return infer_n<1>(xp, p, st, off, r, null_policy_);
    case 2: return infer_n<2>(xp, p, st, off, r, null_policy_);
    case 3: return infer_n<3>(xp, p, st, off, r, null_policy_);
    case 4: return infer_n<4>(xp, p, st, off, r, null_policy_);
    case 5: return infer_n<5>(xp, p, st, off, r, null_policy_);
    default: return {};
  }
}
// [rt-end]

Inference RuleBase::infer_full_grid(std::span<const double> x) const noexcept {
  const std::size_t n = inputs_.size();
  if (x.size() < n) return {};
  for (std::size_t j = 0; j < n; ++j) {
    if (x[j] != x[j]) return {};
  }
  std::array<std::uint32_t, kMaxInputs> sets{};
  Sums s;
  for (std::uint32_t c = 0; c < rules_.size(); ++c) {
    cell_sets(c, sets);
    double w = 1.0;
    for (std::size_t j = 0; j < n; ++j) w *= inputs_[j].membership(sets[j], x[j]);
    s.add(rules_[c], w);
  }
  return s.finish(null_policy_);
}

bool RuleBase::active_cells(std::span<const double> x, ActiveCells& out) const noexcept {
  out.count = 0;
  const std::size_t n = inputs_.size();
  if (x.size() < n) return false;
  std::uint32_t base = 0;
  out.firing[0] = 1.0;
  std::uint32_t filled = 1;
  for (std::size_t j = 0; j < n; ++j) {
    if (x[j] != x[j]) return false;
    const Activation a = inputs_[j].activate(x[j]);
    base += a.lower * strides_[j];
    const double hi = a.upper_membership;
    const double lo = 1.0 - hi;
    for (std::uint32_t k = 0; k < filled; ++k) {
      out.firing[k + filled] = out.firing[k] * hi;
      out.firing[k] *= lo;
    }
    filled *= 2;
  }
  for (std::uint32_t k = 0; k < filled; ++k) out.cell[k] = base + corner_offsets_[k];
  out.count = filled;
  return true;
}

bool RuleBase::winner_cell(std::span<const double> x, std::uint32_t& cell, double& degree) const noexcept {
  const std::size_t n = inputs_.size();
  if (x.size() < n) return false;
  std::uint32_t c = 0;
  double d = 1.0;
  for (std::size_t j = 0; j < n; ++j) {
    if (x[j] != x[j]) return false;
    const Activation a = inputs_[j].activate(x[j]);
    // Ties (exactly between two centres) go to the lower set, so the choice is deterministic.
    const bool upper = a.upper_membership > 0.5;
    c += (a.lower + (upper ? 1U : 0U)) * strides_[j];
    d *= upper ? a.upper_membership : 1.0 - a.upper_membership;
  }
  cell = c;
  degree = d;
  return true;
}

std::size_t RuleBase::null_count() const noexcept {
  std::size_t count = 0;
  for (const Rule& r : rules_) count += r.is_null() ? 1U : 0U;
  return count;
}

std::uint32_t RuleBase::cell_index(std::span<const std::uint32_t> sets) const noexcept {
  std::uint32_t c = 0;
  for (std::size_t j = 0; j < inputs_.size(); ++j) c += sets[j] * strides_[j];
  return c;
}

void RuleBase::cell_sets(std::uint32_t cell, std::span<std::uint32_t> sets) const noexcept {
  for (std::size_t j = 0; j < inputs_.size(); ++j) {
    const auto n = static_cast<std::uint32_t>(inputs_[j].size());
    sets[j] = cell % n;
    cell /= n;
  }
}

void RuleBase::cell_centre(std::uint32_t cell, std::span<double> point) const noexcept {
  std::array<std::uint32_t, kMaxInputs> sets{};
  cell_sets(cell, sets);
  for (std::size_t j = 0; j < inputs_.size(); ++j) point[j] = inputs_[j].centres()[sets[j]];
}

void RuleBase::set_rule(std::uint32_t cell, double consequent, float weight, std::uint8_t extra_flags) noexcept {
  Rule& r = rules_[cell];
  r.consequent = consequent;
  r.weight = weight;
  r.flags = static_cast<std::uint8_t>(extra_flags & ~kRuleNull);
}

void RuleBase::set_null(std::uint32_t cell) noexcept { rules_[cell] = Rule{}; }

}  // namespace ehlc::fuzzy
