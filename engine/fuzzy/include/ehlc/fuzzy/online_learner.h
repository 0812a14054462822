// Online learning of a rule base, one sample at a time, while the actuator runs.
//
// A sample (x, u) moves the rules of the cells it activates towards u. For every cell k
// that the sample reaches with firing w = w_k(x) > 0 (all 2^n active cells, or only the
// maximum-membership cell under Assignment::kWinner, where w is its degree):
//
//     S_k     <- min(S_k, S_max)                                  S_max = 1 / (1 - lambda)
//     S_k     <- (1 - (1 - lambda) w) S_k + w                     evidence with forgetting
//     theta_k <- theta_k + (w / S_k) (u - theta_k)                recency-weighted mean
//
// S_k is the rule's weight (Rule::weight) and lambda in (0, 1] the forgetting factor per
// full-membership visit. What follows from these equations:
//  - A null cell (S_k = 0) takes u as its conclusion at once: a missing rule is created by
//    the first sample that reaches its cell.
//  - With lambda = 1 theta_k is the firing-weighted mean of every sample seen: the batch
//    weighted-average extraction (extraction.h), computed recursively. S_k is stored as a
//    float, so without forgetting it is capped at S_max = 10^6 (float resolves increments of
//    w there); beyond 10^6 full-weight visits per cell the mean becomes a slow moving average.
//  - With lambda < 1, S_k - S_max shrinks by the factor (1 - (1 - lambda) w) per visit, so
//    S_k tends to S_max from either side and the gain settles at (1 - lambda) w: evidence
//    older than about 1 / (1 - lambda) full visits fades, and a model trained on one
//    dynamics relearns a changed one (the paper's Figs. 7 -> 8). A weak visit (small w)
//    forgets little, so a cell is not emptied by samples that barely touch it.
//  - The cap S_max makes a rule extracted from a large batch (S_k >> S_max) as quick to
//    relearn as one built online.
// Keeping the highest-degree sample (batch Wang-Mendel) can never replace a rule once a
// high-degree sample has set it; that is why the online update is a forgetting mean.
//
// update() is real-time safe: no allocation, no lock, no exception, a bounded loop of at
// most 2^n cells.
#pragma once

#include <cstdint>
#include <span>

#include "ehlc/fuzzy/rule_base.h"

namespace ehlc::fuzzy {

/// Which cells a sample updates.
enum class Assignment : std::uint8_t {
  kAllActive = 0,  ///< every active cell, weighted by its firing strength (default)
  kWinner = 1,     ///< only the maximum-membership cell, weighted by its degree (Wang-Mendel)
};

struct LearningConfig {
  double forgetting = 0.98;  ///< lambda in (0, 1]; 1 = no forgetting
  Assignment assignment = Assignment::kAllActive;
  double min_firing = 0.0;  ///< cells fired at or below this are left alone, in [0, 1)
};

/// What one update did.
struct UpdateStats {
  std::uint32_t created = 0;  ///< null cells that received their first rule
  std::uint32_t updated = 0;  ///< existing rules moved towards the sample (or replaced by it)
  std::uint32_t kept = 0;     ///< table look-up: learnt rules that kept their conclusion (higher degree)
  bool accepted = false;      ///< false when the sample held a NaN/Inf or a missing input
};

/// S_max without forgetting (lambda = 1); see the header comment.
inline constexpr double kMaxWeightWithoutForgetting = 1.0e6;

class OnlineLearner {
 public:
  /// Throws std::invalid_argument when forgetting is outside (0, 1] or min_firing outside [0, 1).
  explicit OnlineLearner(LearningConfig config);

  /// Learns one sample: x holds rules.input_count() values, u the observed conclusion.
  /// Real-time safe.
  UpdateStats update(RuleBase& rules, std::span<const double> x, double u) const noexcept;

  [[nodiscard]] const LearningConfig& config() const noexcept { return config_; }

 private:
  LearningConfig config_;
  double one_minus_lambda_;
  double max_weight_;
};

/// Feedback-error learning (Kawato's scheme, the paper's ref. [4]): the feedback regulator's
/// output `delta` is taken as the error of the feedforward model at x, and every active cell
/// moves along it in proportion to its firing strength w:
///
///     theta_k <- theta_k + rate * w * delta
///
/// Where the model already explains the motion the regulator's output, and so the update,
/// fades to zero. A null cell is created from what it concluded before plus the step, so a
/// missing rule is completed without a jump in the output: from 0 under NullPolicy::kAsZero,
/// from the model's output at x under kExclude (0 where the model concludes nothing). The rule's weight counts the
/// evidence as in OnlineLearner (capped at S_max). Real-time safe: no allocation, no lock, no exception, at most 2^n
/// cells.
UpdateStats feedback_error_update(RuleBase& rules, std::span<const double> x, double delta, double rate,
                                  double max_weight = kMaxWeightWithoutForgetting) noexcept;

/// How table_lookup_update settles a sample that lands on a cell holding a learnt rule.
enum class ConflictRule : std::uint8_t {
  kReplace = 0,       ///< the newly extracted rule replaces the stored one
  kHigherDegree = 1,  ///< ... only when its degree is higher (Wang-Mendel's conflict rule)
};

/// Wang's table look-up ("fuzzy simplified") algorithm applied online, one sample at a time:
/// the sample (x, u) is extracted into one rule, in the cell of x's maximum-membership sets,
/// k = (argmax_i mu_{1,i}(x_1), ..., argmax_i mu_{n,i}(x_n)), with the sample's conclusion u
/// and degree D = prod_j max_i mu_{j,i}(x_j). That rule updates the model:
///   - a null cell, or one holding an interpolated rule, takes it (a new rule; created);
///   - a learnt rule is replaced by it under kReplace, and under kHigherDegree only when
///     D > the stored rule's degree (Rule::weight), as batch extraction resolves conflicts
///     (extraction.h); otherwise the sample is accepted and the model left as it was (kept).
/// The stored rule's weight becomes D. No step size, no forgetting, no neighbouring cell: the
/// update the paper describes (§I-B), as docs/paper-method.md reads it. Real-time safe: no
/// allocation, no lock, no exception, one cell.
UpdateStats table_lookup_update(RuleBase& rules, std::span<const double> x, double u, ConflictRule conflict) noexcept;

}  // namespace ehlc::fuzzy
