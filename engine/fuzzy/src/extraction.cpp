#include "ehlc/fuzzy/extraction.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace ehlc::fuzzy {
namespace {

void check_shape(const RuleBase& rules, const SampleMatrix& inputs, const Eigen::VectorXd& outputs) {
  if (static_cast<std::size_t>(inputs.cols()) != rules.input_count()) {
    throw std::invalid_argument("data has " + std::to_string(inputs.cols()) + " input columns, the rule base " +
                                std::to_string(rules.input_count()) + " inputs");
  }
  if (inputs.rows() != outputs.size()) {
    throw std::invalid_argument("data has " + std::to_string(inputs.rows()) + " input rows but " +
                                std::to_string(outputs.size()) + " outputs");
  }
}

bool row_finite(const SampleMatrix& inputs, Eigen::Index m, double u) {
  return std::isfinite(u) && inputs.row(m).allFinite();
}

std::span<const double> row_span(const SampleMatrix& inputs, Eigen::Index m) {
  return {inputs.data() + m * inputs.cols(), static_cast<std::size_t>(inputs.cols())};
}

// Batch Wang-Mendel is the online table look-up (online_learner.h) over the rows in order,
// conflicts resolved by the higher degree.
ExtractionReport extract_wang_mendel(RuleBase& rules, const SampleMatrix& inputs, const Eigen::VectorXd& outputs) {
  ExtractionReport report;
  for (Eigen::Index m = 0; m < inputs.rows(); ++m) {
    const double u = outputs[m];
    if (!row_finite(inputs, m, u)) {
      ++report.skipped;
      continue;
    }
    ++report.samples;
    const UpdateStats s = table_lookup_update(rules, row_span(inputs, m), u, ConflictRule::kHigherDegree);
    report.rules_created += s.created;
    report.conflicts += s.updated + s.kept;
    report.replaced += s.updated;
  }
  return report;
}

ExtractionReport extract_weighted(RuleBase& rules, const SampleMatrix& inputs, const Eigen::VectorXd& outputs,
                                  Assignment assignment) {
  ExtractionReport report;
  const std::size_t cells = rules.cell_count();
  std::vector<double> weight(cells, 0.0);
  std::vector<double> weighted_sum(cells, 0.0);
  for (std::uint32_t c = 0; c < cells; ++c) {
    const Rule& r = rules.rule(c);
    if (!r.is_null()) {
      weight[c] = static_cast<double>(r.weight);
      weighted_sum[c] = static_cast<double>(r.weight) * r.consequent;
    }
  }
  ActiveCells active;
  for (Eigen::Index m = 0; m < inputs.rows(); ++m) {
    const double u = outputs[m];
    if (!row_finite(inputs, m, u)) {
      ++report.skipped;
      continue;
    }
    ++report.samples;
    const std::span<const double> x = row_span(inputs, m);
    if (assignment == Assignment::kWinner) {
      double degree = 0.0;
      rules.winner_cell(x, active.cell[0], degree);
      active.firing[0] = degree;
      active.count = 1;
    } else {
      rules.active_cells(x, active);
    }
    for (std::uint32_t i = 0; i < active.count; ++i) {
      weight[active.cell[i]] += active.firing[i];
      weighted_sum[active.cell[i]] += active.firing[i] * u;
    }
  }
  for (std::uint32_t c = 0; c < cells; ++c) {
    if (!(weight[c] > 0.0)) continue;
    if (rules.rule(c).is_null()) ++report.rules_created;
    // Data reached the cell, so the rule is learnt now, no longer interpolated.
    rules.set_rule(c, weighted_sum[c] / weight[c], static_cast<float>(weight[c]));
  }
  return report;
}

}  // namespace

ExtractionReport extract(RuleBase& rules, const SampleMatrix& inputs, const Eigen::VectorXd& outputs,
                         const ExtractionOptions& options) {
  check_shape(rules, inputs, outputs);
  if (options.method == ExtractionMethod::kWangMendel) return extract_wang_mendel(rules, inputs, outputs);
  return extract_weighted(rules, inputs, outputs, options.assignment);
}

double rms_error(const RuleBase& rules, const SampleMatrix& inputs, const Eigen::VectorXd& outputs,
                 std::size_t* defined_rows) {
  check_shape(rules, inputs, outputs);
  double sum = 0.0;
  std::size_t count = 0;
  for (Eigen::Index m = 0; m < inputs.rows(); ++m) {
    const double u = outputs[m];
    if (!row_finite(inputs, m, u)) continue;
    const Inference inf = rules.infer(row_span(inputs, m));
    if (!inf.defined) continue;
    const double e = inf.value - u;
    sum += e * e;
    ++count;
  }
  if (defined_rows != nullptr) *defined_rows = count;
  return count > 0 ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
}

}  // namespace ehlc::fuzzy
