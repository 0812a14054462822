// The results table's targets (results_table.h): the steady error of the runs tagged with each
// target against its limit, and no instability of the project's method.
#include "results_table.h"

#include <cstddef>
#include <string>

namespace ehlc::io::results_table {
namespace {

// The row of a target on the steady error of the runs tagged with it; false when one of them
// misses it, or none is tagged and the target is `required`.
bool write_target_row(const std::vector<json>& results, Target target, const char* what, const char* paper,
                      double limit, bool required, std::ostream& md) {
  bool found = false;
  bool hold = true;
  for (const json& r : results) {
    if (!r.contains("runs")) continue;
    for (const json& run : r["runs"]) {
      if (names_of(run).target != target) continue;
      found = true;
      // A step is scored once it has settled (settle_s), where the run gives that figure.
      const json& settled = run["rms_error_settled_percent"];
      const double v =
          settled.is_number() ? settled.get<double>() : run["rms_error_last_periods_percent"].get<double>();
      const bool holds = v <= limit;
      hold = hold && holds;
      md << "| " << what << " ≤ " << num(limit, 0, " %") << " | " << paper << " | " << pct(v) << " | "
         << r["scenario"].get<std::string>() << "/" << run["name"].get<std::string>() << " | "
         << (holds ? "yes" : "**no**") << " |\n";
    }
  }
  if (!found) {  // a target with no run to show it does not hold, unless it is not asked for
    md << "| " << what << " ≤ " << num(limit, 0, " %") << " | " << paper << " | no run is tagged target = \""
       << name_of(kTargetNames, target) << "\" | – | " << (required ? "**no**" : "–") << " |\n";
    return !required;
  }
  return hold;
}

// A run of the evaluation set with the paper's compensator inputs, h*(y_ref, v, y): the set's
// comparison, not the project's default (a step cycles through its limits without anticipation).
bool paper_inputs_in_eval(const json& scenario, const json& run) {
  return scenario["scenario"].get<std::string>().starts_with("eval-") && run["anticipation"] == "none";
}

// The row of the stability target: no run of the project's method on the two-thread
// runtime is unstable. The serial cycle's runs, the paper profile's and the runs that learn by
// the paper's table look-up are counted apart. False when one of the project's is unstable.
bool write_stability_row(const std::vector<json>& results, std::ostream& md) {
  double worst = 0.0;
  std::string worst_run;
  std::size_t runs = 0;
  std::size_t unstable = 0;
  std::size_t apart_unstable = 0;
  std::size_t apart_runs = 0;
  for (const json& r : results) {
    if (!r.contains("runs")) continue;
    for (const json& run : r["runs"]) {
      const std::size_t fails = run["unstable"].get<bool>() ? 1U : 0U;
      const RunNames n = names_of(run);
      if (n.runtime == rt::Mode::kSerialCycle || run["profile"].get<std::string>() == "paper" ||
          n.learning == Learning::kTableLookup || paper_inputs_in_eval(r, run)) {
        ++apart_runs;
        apart_unstable += fails;
        continue;
      }
      ++runs;
      unstable += fails;
      if (run["omega_oscillation_rad_s"].get<double>() > worst) {
        worst = run["omega_oscillation_rad_s"].get<double>();
        worst_run = r["scenario"].get<std::string>() + "/" + run["name"].get<std::string>();
      }
    }
  }
  md << "| No instability of the project's method on the two-thread runtime, in any scenario | unstable with its "
        "serial cycle (Fig. 19) | "
     << unstable << " of " << runs << " runs unstable; largest omega oscillation " << num(worst, 2, " rad/s")
     << " (the serial cycle, the paper profile, the table look-up update and the evaluation set's runs without "
        "anticipation: "
     << apart_unstable << " of " << apart_runs << " unstable) | " << worst_run << " | "
     << (unstable == 0 ? "yes" : "**no**") << " |\n";
  return unstable == 0;
}

}  // namespace

bool write_targets(const std::vector<json>& results, bool required, std::ostream& md) {
  md << "\n## Targets\n\n| Target | The paper | Measured | Run | Holds |\n|---|---|---|---|---|\n";
  bool all_hold =
      write_target_row(results, Target::kIndirectWithLearning, "Indirect compensation with learning, steady error",
                       "about 2.5 % (Fig. 28)", 1.0, required, md);
  all_hold = write_target_row(results, Target::kIndirectWithoutLearning,
                              "Indirect compensation without learning, steady error", "about 5 % (Fig. 27)", 3.0,
                              required, md) &&
             all_hold;
  all_hold = write_target_row(results, Target::kEval,
                              "The evaluation set (scenarios/eval/) with learning, steady error (a step's settled)",
                              "not in the paper", 2.0, required, md) &&
             all_hold;
  all_hold = write_stability_row(results, md) && all_hold;
  all_hold = write_paper_pattern_row(results, required, md) && all_hold;
  md << "\nA run is *unstable* when, in its steady state, the pump speed's oscillation about its 100 ms moving mean\n"
     << "reaches 5 rad/s, or its command swings across half its limit more than twice as often as the reference\n"
     << "reverses (and twice more), or the error's envelope grows more than 1.5x from the first period to the\n"
     << "last while above 10 % of the amplitude. A run at the motor's speed limit more than 1 % of the time is\n"
     << "*saturated* (at capacity), not unstable by that alone: the error while saturated is given apart.\n";
  return all_hold;
}

}  // namespace ehlc::io::results_table
