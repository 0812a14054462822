#include "ehlc/fuzzy/online_learner.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ehlc::fuzzy {

OnlineLearner::OnlineLearner(LearningConfig config)
    : config_(config),
      one_minus_lambda_(1.0 - config.forgetting),
      max_weight_(config.forgetting < 1.0 ? 1.0 / (1.0 - config.forgetting) : kMaxWeightWithoutForgetting) {
  if (!(config.forgetting > 0.0 && config.forgetting <= 1.0)) {
    throw std::invalid_argument("forgetting factor must be in (0, 1], not " + std::to_string(config.forgetting));
  }
  if (!(config.min_firing >= 0.0 && config.min_firing < 1.0)) {
    throw std::invalid_argument("min_firing must be in [0, 1), not " + std::to_string(config.min_firing));
  }
}

UpdateStats OnlineLearner::update(RuleBase& rules, std::span<const double> x, double u) const noexcept {
  UpdateStats stats;
  if (!std::isfinite(u)) return stats;
  for (std::size_t j = 0; j < rules.input_count() && j < x.size(); ++j) {
    if (!std::isfinite(x[j])) return stats;
  }
  ActiveCells active;
  if (config_.assignment == Assignment::kWinner) {
    double degree = 0.0;
    if (!rules.winner_cell(x, active.cell[0], degree)) return stats;
    active.firing[0] = degree;
    active.count = 1;
  } else if (!rules.active_cells(x, active)) {
    return stats;
  }
  stats.accepted = true;
  std::span<Rule> table = rules.rules();
  for (std::uint32_t i = 0; i < active.count; ++i) {
    const double w = active.firing[i];
    if (w <= config_.min_firing || w <= 0.0) continue;
    Rule& r = table[active.cell[i]];
    double s = r.is_null() ? 0.0 : static_cast<double>(r.weight);
    if (s > max_weight_) s = max_weight_;
    s = (1.0 - one_minus_lambda_ * w) * s + w;
    if (r.is_null()) {
      r.consequent = u;
      ++stats.created;
    } else {
      r.consequent += (w / s) * (u - r.consequent);
      ++stats.updated;
    }
    r.weight = static_cast<float>(s);
    r.flags = 0;  // a learnt rule is neither null nor interpolated any more
  }
  return stats;
}

UpdateStats feedback_error_update(RuleBase& rules, std::span<const double> x, double delta, double rate,
                                  double max_weight) noexcept {
  UpdateStats stats;
  if (!std::isfinite(delta) || !std::isfinite(rate)) return stats;
  for (std::size_t j = 0; j < rules.input_count() && j < x.size(); ++j) {
    if (!std::isfinite(x[j])) return stats;
  }
  ActiveCells active;
  if (!rules.active_cells(x, active)) return stats;
  stats.accepted = true;
  // What a null rule concluded so far: 0 where null rules count as 0, else the model's output.
  const Inference before = rules.infer(x);
  const double start = rules.null_policy() == NullPolicy::kAsZero ? 0.0 : (before.defined ? before.value : 0.0);
  std::span<Rule> table = rules.rules();
  for (std::uint32_t i = 0; i < active.count; ++i) {
    const double w = active.firing[i];
    if (w <= 0.0) continue;
    Rule& r = table[active.cell[i]];
    if (r.is_null()) {
      r.consequent = start + rate * w * delta;
      r.weight = static_cast<float>(w);
      ++stats.created;
    } else {
      r.consequent += rate * w * delta;
      const double s = static_cast<double>(r.weight) + w;
      r.weight = static_cast<float>(s < max_weight ? s : max_weight);
      ++stats.updated;
    }
    r.flags = 0;
  }
  return stats;
}

UpdateStats table_lookup_update(RuleBase& rules, std::span<const double> x, double u, ConflictRule conflict) noexcept {
  UpdateStats stats;
  if (!std::isfinite(u)) return stats;
  for (std::size_t j = 0; j < rules.input_count() && j < x.size(); ++j) {
    if (!std::isfinite(x[j])) return stats;
  }
  std::uint32_t cell = 0;
  double degree = 0.0;
  if (!rules.winner_cell(x, cell, degree)) return stats;
  stats.accepted = true;
  const Rule& r = rules.rule(cell);
  const auto degree_f = static_cast<float>(degree);
  if (r.is_null() || (r.flags & kRuleInterpolated) != 0) {
    rules.set_rule(cell, u, degree_f);
    ++stats.created;
  } else if (conflict == ConflictRule::kReplace || degree_f > r.weight) {
    rules.set_rule(cell, u, degree_f);
    ++stats.updated;
  } else {
    ++stats.kept;
  }
  return stats;
}

}  // namespace ehlc::fuzzy
