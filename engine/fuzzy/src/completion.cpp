#include "ehlc/fuzzy/completion.h"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "ehlc/numeric/random.h"

namespace ehlc::fuzzy {
namespace {

double normalised_position(const Partition& p, std::uint32_t set) {
  return (p.centres()[set] - p.min()) / (p.max() - p.min());
}

}  // namespace

CompletionReport complete_by_interpolation(RuleBase& rules) {
  CompletionReport report;
  const std::size_t n = rules.input_count();
  const auto cells = static_cast<std::uint32_t>(rules.cell_count());
  std::vector<std::uint32_t> pending;
  for (std::uint32_t c = 0; c < cells; ++c) {
    if (rules.rule(c).is_null()) pending.push_back(c);
  }
  std::vector<std::uint8_t> valid(cells);
  std::vector<double> estimate;
  std::vector<std::uint32_t> still_pending;
  while (!pending.empty()) {
    for (std::uint32_t c = 0; c < cells; ++c) valid[c] = rules.rule(c).is_null() ? 0 : 1;
    estimate.assign(pending.size(), std::nan(""));
    std::array<std::uint32_t, kMaxInputs> sets{};
    for (std::size_t i = 0; i < pending.size(); ++i) {
      const std::uint32_t c = pending[i];
      rules.cell_sets(c, sets);
      double sum_q = 0.0;
      double sum_qv = 0.0;
      for (std::size_t j = 0; j < n; ++j) {
        const Partition& part = rules.input(j);
        const std::uint32_t stride = rules.stride(j);
        const std::uint32_t k = sets[j];
        const double pk = normalised_position(part, k);
        long below = -1;
        for (long s = static_cast<long>(k) - 1; s >= 0; --s) {
          if (valid[c - (k - static_cast<std::uint32_t>(s)) * stride] != 0) {
            below = s;
            break;
          }
        }
        long above = -1;
        for (auto s = static_cast<long>(k) + 1; s < static_cast<long>(part.size()); ++s) {
          if (valid[c + (static_cast<std::uint32_t>(s) - k) * stride] != 0) {
            above = s;
            break;
          }
        }
        if (below < 0 && above < 0) continue;
        double v = 0.0;
        double q = 0.0;
        if (below >= 0 && above >= 0) {
          const auto a = static_cast<std::uint32_t>(below);
          const auto b = static_cast<std::uint32_t>(above);
          const double ta = rules.rule(c - (k - a) * stride).consequent;
          const double tb = rules.rule(c + (b - k) * stride).consequent;
          const double pa = normalised_position(part, a);
          const double pb = normalised_position(part, b);
          v = ta + (tb - ta) * (pk - pa) / (pb - pa);
          q = 1.0 / (pb - pa);
        } else {
          const auto f = static_cast<std::uint32_t>(below >= 0 ? below : above);
          const std::uint32_t cf = f < k ? c - (k - f) * stride : c + (f - k) * stride;
          v = rules.rule(cf).consequent;
          q = 1.0 / (2.0 * std::abs(pk - normalised_position(part, f)));
        }
        sum_q += q;
        sum_qv += q * v;
      }
      if (sum_q > 0.0) estimate[i] = sum_qv / sum_q;
    }
    ++report.waves;
    still_pending.clear();
    for (std::size_t i = 0; i < pending.size(); ++i) {
      if (std::isnan(estimate[i])) {
        still_pending.push_back(pending[i]);
      } else {
        rules.set_rule(pending[i], estimate[i], 0.0F, kRuleInterpolated);
        ++report.filled;
      }
    }
    if (still_pending.size() == pending.size()) break;  // nothing valid can reach the rest
    pending.swap(still_pending);
  }
  report.remaining = rules.null_count();
  return report;
}

std::size_t perturb_to_null(RuleBase& rules, double fraction, std::uint64_t seed) {
  if (!(fraction >= 0.0 && fraction <= 1.0)) {
    throw std::invalid_argument("perturbation fraction must be in [0, 1], not " + std::to_string(fraction));
  }
  std::vector<std::uint32_t> valid;
  for (std::uint32_t c = 0; c < rules.cell_count(); ++c) {
    if (!rules.rule(c).is_null()) valid.push_back(c);
  }
  const auto count = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(valid.size())));
  numeric::Random rng(seed);
  // Partial Fisher-Yates: the first `count` entries become a uniform random subset.
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t j = i + static_cast<std::size_t>(rng.below(valid.size() - i));
    std::swap(valid[i], valid[j]);
    rules.set_null(valid[i]);
  }
  return count;
}

}  // namespace ehlc::fuzzy
