// Private to io/experiments: the results table of `ehlc results` (experiments/results.h), written
// section by section from the scenarios' metrics.json: the introduction and every experiment
// (results_table.cpp), the targets (results_targets.cpp), and the comparisons: the paper beside
// its method and ours, the evaluation set, the load pressure as a fourth input
// (results_comparisons.cpp), the paper profile's stability and K_p (results_stability.cpp).
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ehlc/io/experiments/experiment.h"
#include "ehlc/io/experiments/results.h"

namespace ehlc::io::results_table {

using nlohmann::json;

// ---- formatting: "2.56 %", "0.12 rad/s", "–" for a value the run does not give

std::string pct(const json& v, int digits = 2);
std::string num(const json& v, int digits = 2, const char* unit = "");
std::string cell(std::string text);  // a Markdown table cell

// ---- names in the metrics

// A name that run_experiment wrote into metrics.json, read back into its enum.
template <typename E, std::size_t N>
E read_name(const json& v, const Named<E> (&names)[N]) {
  const std::optional<E> e = value_of(names, v.get<std::string>());
  if (!e) throw std::logic_error("results: '" + v.get<std::string>() + "' is not one of " + quoted_names(names));
  return *e;
}

// The enums of a run's metrics.json.
struct RunNames {
  rt::Mode runtime;
  control::Topology controller;
  Learning learning;
  Target target;
};

RunNames names_of(const json& run);
ScenarioKind kind_of(const json& result);

// ---- the table's sections, in their order

void write_introduction(const ResultsOptions& o, const std::vector<json>& results, std::ostream& md);
// Returns whether every target holds; a target no run is tagged with counts against it only when
// every target is `required` (every scenario was run).
bool write_targets(const std::vector<json>& results, bool required, std::ostream& md);
// The target row of the paper profile's pattern of stability (results_stability.cpp).
bool write_paper_pattern_row(const std::vector<json>& results, bool required, std::ostream& md);
// Every figure of the paper: what it reports, the paper profile's run, the project default's.
void write_profiles(const std::vector<json>& results, std::ostream& md);
// The paper profile's stability at K_p +-20 % and over seeds, and the K_p table.
void write_paper_stability(const std::vector<json>& results, std::ostream& md);
// How near the paper profile comes to the paper's envelope: within kPaperRatio of it either way.
inline constexpr double kPaperRatio = 2.0;
// "; within 2x at K_p 10000 (0.93x, the K_p table)": the K_p nearest the run's at which the
// figure's paper-profile run comes within kPaperRatio of `envelope` and is stable; "" if none.
std::string kp_within_paper(const std::vector<json>& results, const std::string& figure, double envelope);
void write_evaluation_set(const std::vector<json>& results, std::ostream& md);
// Every experiment, with what the paper says.
void write_experiments(const std::vector<json>& results, std::ostream& md);
// P_l as a fourth input: each scenario that runs indirect compensation with and without it.
void write_load_pressure(const std::vector<json>& results, std::ostream& md);

}  // namespace ehlc::io::results_table
