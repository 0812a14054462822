// The results table's account of the paper profile's stability (results_table.h), from the
// stability scenario (kind = "stability", scenarios/paper-stability.toml): the target that the
// paper's pattern holds (stable in every compensating figure but those the paper shows ringing),
// each figure's margin at K_p +-20 %, on the noisy rig over three seeds and with the
// extrapolation, and the K_p table.
#include <algorithm>
#include <cmath>
#include <string>

#include "results_table.h"

namespace ehlc::io::results_table {
namespace {

const json* stability_result(const std::vector<json>& results) {
  for (const json& r : results) {
    if (kind_of(r) == ScenarioKind::kStability) return &r;
  }
  return nullptr;
}

const json* case_of(const json& figure, const std::string& name) {
  for (const json& c : figure["cases"]) {
    if (c["case"] == name) return &c;
  }
  return nullptr;
}

// "stable (oscillation 0.62)", "**unstable** (growth 1.17)": the flag and the criterion nearest
// its limit, as a fraction of it.
std::string flag_cell(const json* c) {
  if (c == nullptr) return "–";
  const bool unstable = (*c)["unstable"].get<bool>();
  return std::string(unstable ? "**unstable**" : "stable") + " (" + (*c)["margin"]["criterion"].get<std::string>() +
         " " + num((*c)["margin"]["fraction"], 2) + ")";
}

std::string error_cell(const json* c) {
  if (c == nullptr) return "–";
  std::string v = "max " + pct((*c)["max_error_last_periods_percent"], 1) + " · RMS " +
                  pct((*c)["rms_error_last_periods_percent"], 1);
  if ((*c)["unstable"].get<bool>()) v += " **(unstable)**";
  return v;
}

// A case that changes the K_p alone (the K_p table's), not the rig or the extrapolation.
bool gain_only(const json& c) { return !c["noisy"].get<bool>() && c["extrapolation_gain"].is_null(); }

std::string case_title(const json& c) {
  if (c["noisy"].get<bool>()) return "noisy rig, seed " + std::to_string(c["seed"].get<std::int64_t>());
  if (!c["extrapolation_gain"].is_null()) return "extrapolated, g = " + num(c["extrapolation_gain"], 1);
  if (c["kp_scale"].get<double>() == 1.0) return "as run";
  return "K_p x" + num(c["kp_scale"], 1);
}

// Whether a case belongs in the pattern's table: the nominal, K_p within 20 %, the noisy seeds,
// the extrapolated runs.
bool near_nominal(const json& c) {
  const double k = c["kp_scale"].get<double>();
  return !gain_only(c) || (k >= 0.8 - 1e-9 && k <= 1.2 + 1e-9);
}

}  // namespace

std::string kp_within_paper(const std::vector<json>& results, const std::string& figure, double envelope) {
  const json* s = stability_result(results);
  if (s == nullptr) return "";
  for (const json& f : (*s)["stability_runs"]) {
    if (f["figure"] != figure) continue;
    const json* best = nullptr;
    for (const json& c : f["cases"]) {
      const json* described = nullptr;
      for (const json& d : (*s)["cases"]) {
        if (d["name"] == c["case"]) described = &d;
      }
      if (described == nullptr || !gain_only(*described) || c["unstable"].get<bool>()) continue;
      const double ratio = c["max_error_last_periods_percent"].get<double>() / envelope;
      if (ratio > kPaperRatio || ratio < 1.0 / kPaperRatio) continue;
      const double distance = std::abs(std::log((*described)["kp_scale"].get<double>()));
      if (best == nullptr || distance < std::abs(std::log((*best)["kp_scale"].get<double>()))) best = described;
    }
    if (best == nullptr) return "; at no K_p of the K_p table";
    const json* c = case_of(f, (*best)["name"].get<std::string>());
    return "; within " + num(kPaperRatio, 0, "x") + " at K_p " + num((*c)["kp_rad_s_per_m"], 0) + " (" +
           num((*c)["max_error_last_periods_percent"].get<double>() / envelope, 2, "x") + ", the K_p table)";
  }
  return "";
}

bool write_paper_pattern_row(const std::vector<json>& results, bool required, std::ostream& md) {
  const json* s = stability_result(results);
  const char* what = "The paper profile's pattern of stability: every compensating figure stable but Fig. 19";
  if (s == nullptr) {
    md << "| " << what << " | Fig. 19 alone oscillates | no stability scenario was run | – | "
       << (required ? "**no**" : "–") << " |\n";
    return !required;
  }
  std::size_t stable = 0;
  std::size_t unstable = 0;
  std::string wrong;
  for (const json& f : (*s)["stability_runs"]) {
    const json* nominal = case_of(f, "nominal");
    const bool is_unstable = nominal != nullptr && (*nominal)["unstable"].get<bool>();
    (is_unstable ? unstable : stable) += 1;
    if (nominal == nullptr || is_unstable != f["paper_unstable"].get<bool>()) {
      wrong += (wrong.empty() ? "" : ", ") + std::string("Fig. ") + f["figure"].get<std::string>();
    }
  }
  md << "| " << what << " | Fig. 19 alone oscillates | " << stable << " figures stable, " << unstable << " unstable"
     << (wrong.empty() ? "" : "; against the paper: " + wrong) << " | " << (*s)["scenario"].get<std::string>() << " | "
     << (wrong.empty() ? "yes" : "**no**") << " |\n";
  return wrong.empty();
}

void write_paper_stability(const std::vector<json>& results, std::ostream& md) {
  const json* s = stability_result(results);
  if (s == nullptr) return;
  md << "\n## The paper profile's pattern of stability, and its margin\n\n"
     << "The paper profile's run of every compensating figure (`" << (*s)["file"].get<std::string>()
     << "`) as run, with K_p 20 % lower and higher (the training stage\n"
     << "at the same K_p), and on the noisy rig (`scenarios/plant/noisy-rig.toml`: sensor noise, a 12-bit card) with\n"
     << "three seeds, and with §II-C's linear extrapolation of the compensation (g = 1) in every figure's paper\n"
     << "run, not only Fig. 19's. Each cell gives the stability flag and the instability criterion nearest its limit, "
        "as the\n"
     << "fraction of the way from a quiet run (0) to the limit (1): *oscillation*, the pump speed's about its 100 ms\n"
     << "mean, of 5 rad/s; *reversals*, the command's beyond the reference's, of the limit's excess over them (twice\n"
     << "the reference's and two more); *growth*, of the error's envelope beyond none, of the limit's 1.5x (where the\n"
     << "error is above 10 %). The paper shows Fig. 19 alone oscillating (docs/paper-method.md). The loop gain\n"
     << "through v is the compensation's slope in the measured speed times the plant's (metrics.json's\n"
     << "`speed_loop`): near 1, held one 200 ms cycle it is marginal; extrapolated, it rings.\n\n";
  std::vector<const json*> cases;
  for (const json& c : (*s)["cases"]) {
    if (near_nominal(c)) cases.push_back(&c);
  }
  md << "| Fig. | The paper | Loop gain through v, as run |";
  for (const json* c : cases) md << " " << case_title(*c) << " |";
  md << "\n|---|---|---|";
  for (std::size_t i = 0; i < cases.size(); ++i) md << "---|";
  md << "\n";
  for (const json& f : (*s)["stability_runs"]) {
    const json* nominal = case_of(f, "nominal");
    const bool has_gain = nominal != nullptr && (*nominal)["speed_loop_gain"].is_number();
    md << "| " << f["figure"].get<std::string>() << " | " << (f["paper_unstable"].get<bool>() ? "oscillates" : "stable")
       << " | " << (has_gain ? num((*nominal)["speed_loop_gain"], 2) : "– (direct)") << " |";
    for (const json* c : cases) md << " " << flag_cell(case_of(f, (*c)["name"].get<std::string>())) << " |";
    md << "\n";
  }
  md << "\n### K_p, a parameter the paper does not give\n\n"
     << "The same runs' steady error (max and RMS over the last periods, % of the amplitude) at each K_p, the model\n"
     << "trained at the same K_p as it is run with (`[training]` follows the run's `kp_rad_s_per_m` unless it sets\n"
     << "its own). The paper's envelopes: about 5 % in Fig. 27, 2.5 % in Fig. 28.\n\n";
  std::vector<const json*> gains;
  for (const json& c : (*s)["cases"]) {
    if (gain_only(c)) gains.push_back(&c);
  }
  std::sort(gains.begin(), gains.end(), [](const json* a, const json* b) {
    return (*a)["kp_scale"].get<double>() < (*b)["kp_scale"].get<double>();
  });
  const json& first = (*s)["stability_runs"].front();
  md << "| Fig. |";
  for (const json* c : gains) {
    const json* measured = case_of(first, (*c)["name"].get<std::string>());
    md << " K_p " << (measured != nullptr ? num((*measured)["kp_rad_s_per_m"], 0) : "–") << " |";
  }
  md << "\n|---|";
  for (std::size_t i = 0; i < gains.size(); ++i) md << "---|";
  md << "\n";
  for (const json& f : (*s)["stability_runs"]) {
    md << "| " << f["figure"].get<std::string>() << " |";
    for (const json* c : gains) md << " " << error_cell(case_of(f, (*c)["name"].get<std::string>())) << " |";
    md << "\n";
  }
}

}  // namespace ehlc::io::results_table
