// Offline operations on the completeness of a rule base: filling null rules by
// interpolation from their neighbours (Part I's "interpolative rules"), and the seeded
// perturbation that nulls a fraction of the rules (the paper's §III Experiment 1).
//
// Interpolation, one wave at a time. Positions are normalised per input,
// p = (c - min) / (max - min), so inputs in different units weigh alike. For a null cell k
// and each input axis j, the nearest valid rules along the axis below (a) and above (b):
//
//     both found:  v_j = theta_a + (theta_b - theta_a) (p_k - p_a) / (p_b - p_a),  q_j = 1 / (p_b - p_a)
//     one found:   v_j = theta_found,                                             q_j = 1 / (2 |p_k - p_found|)
//
//     theta_k = sum_j q_j v_j / sum_j q_j
//
// so a bracketed estimate (linear interpolation) counts more than a one-sided one (constant
// extrapolation), and a near neighbour more than a far one. Every null cell of a wave is
// estimated from the rules valid at the start of that wave, so the result does not depend on
// the order cells are visited; waves repeat until no null cell is left or none can be filled
// (a rule base without any valid rule stays empty). Filled rules carry kRuleInterpolated and
// weight 0: they are no evidence, and the first learnt sample replaces them (online_learner.h).
#pragma once

#include <cstddef>
#include <cstdint>

#include "ehlc/fuzzy/rule_base.h"

namespace ehlc::fuzzy {

struct CompletionReport {
  std::size_t filled = 0;     ///< null cells that received an interpolated rule
  std::size_t waves = 0;      ///< interpolation waves run
  std::size_t remaining = 0;  ///< null cells left (only when no valid rule can reach them)
};

/// Fills the null rules of `rules` by interpolation. Offline: allocates, O(cells * n * N).
CompletionReport complete_by_interpolation(RuleBase& rules);

/// Nulls round(fraction * valid rules) valid rules chosen uniformly at random with the given
/// seed (same seed, same rules). Returns how many were nulled. Throws std::invalid_argument
/// when fraction is outside [0, 1].
std::size_t perturb_to_null(RuleBase& rules, double fraction, std::uint64_t seed);

}  // namespace ehlc::fuzzy
