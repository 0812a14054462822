// Batch extraction of a rule base from data: the training stage (Wang's table look-up,
// the "fuzzy simplified" algorithm, and a weighted-average variant).
//
// Data: M samples (x_m, u_m), x_m in R^n (one row of `inputs`), u_m the conclusion.
//
// ExtractionMethod::kWangMendel. Each sample is assigned to the cell of its
// maximum-membership sets, k(m) = (argmax_i mu_{1,i}(x_1), ..., argmax_i mu_{n,i}(x_n)),
// with degree D_m = prod_j max_i mu_{j,i}(x_{m,j}). Conflicting samples in one cell are
// resolved by the highest degree:
//
//     theta_k = u_{m*},  m* = argmax_{m : k(m) = k} D_m,     Rule::weight = D_{m*}
//
// An existing learnt rule takes part in the contest with its stored weight as its degree, so
// Wang-Mendel is meant for a fresh rule base or one it extracted itself: after weighted or
// online learning the weights exceed 1 and no sample could win (use kWeightedAverage to merge
// data into a learnt model). Interpolated rules are replaced by the first sample. Ties keep
// the earlier rule, so the result depends on nothing but the data and its order.
//
// ExtractionMethod::kWeightedAverage. Every sample contributes, weighted by its firing
// strength w_k(x_m) on the cells it reaches (all active cells by default, or only the
// winner cell with Assignment::kWinner):
//
//     theta_k = (S_k^0 theta_k^0 + sum_m w_k(x_m) u_m) / (S_k^0 + sum_m w_k(x_m)),
//     Rule::weight = S_k^0 + sum_m w_k(x_m)
//
// where S_k^0, theta_k^0 are an existing rule's weight and consequent (0 for a null cell),
// so extracting more data into a trained rule base merges with what it holds.
//
// Cells no sample reaches stay null (see completion.h to fill them). Rows with a NaN or
// infinite value are skipped and counted.
#pragma once

#include <cstddef>

#include <Eigen/Core>

#include "ehlc/fuzzy/online_learner.h"
#include "ehlc/fuzzy/rule_base.h"

namespace ehlc::fuzzy {

/// Data matrix: one sample per row, one input per column (rows contiguous in memory).
using SampleMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

enum class ExtractionMethod : std::uint8_t {
  kWangMendel = 0,       ///< max-membership cell, highest degree wins
  kWeightedAverage = 1,  ///< firing-weighted mean of every sample
};

struct ExtractionOptions {
  ExtractionMethod method = ExtractionMethod::kWangMendel;
  Assignment assignment = Assignment::kAllActive;  ///< kWeightedAverage only
};

struct ExtractionReport {
  std::size_t samples = 0;        ///< rows used
  std::size_t skipped = 0;        ///< rows with a non-finite value
  std::size_t rules_created = 0;  ///< cells that were null or interpolated and now hold a learnt rule
  std::size_t conflicts = 0;      ///< Wang-Mendel: samples landing on a cell that already had a rule
  std::size_t replaced = 0;       ///< Wang-Mendel: conflicts won by the newer sample
};

/// Extracts rules from the data into `rules`. Throws std::invalid_argument when the matrix
/// has not input_count() columns or `outputs` has not one value per row.
ExtractionReport extract(RuleBase& rules, const SampleMatrix& inputs, const Eigen::VectorXd& outputs,
                         const ExtractionOptions& options = {});

/// Root-mean-square error of the model on the data (rows where the model is undefined or the
/// data non-finite are left out; `defined_rows` says how many counted).
double rms_error(const RuleBase& rules, const SampleMatrix& inputs, const Eigen::VectorXd& outputs,
                 std::size_t* defined_rows = nullptr);

}  // namespace ehlc::fuzzy
