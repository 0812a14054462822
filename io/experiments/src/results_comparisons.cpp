// The results table's comparisons (results_table.h): every figure of the paper three ways (what
// it reports, its method as written, the project's default), the evaluation set at and off the
// training point, and the load pressure as a fourth input.
#include "results_table.h"

#include <map>
#include <string>

namespace ehlc::io::results_table {
namespace {

// One figure of the paper: what it reports, and the run of each profile that stands for it.
struct FigureRow {
  std::string figure;
  const json* reported = nullptr;
  const json* paper = nullptr;    ///< the paper profile's run (or model experiment)
  const json* project = nullptr;  ///< the project default's
  /// The project's default with the paper's compensator inputs, h*(y_ref, v, y) (no anticipation).
  const json* project_paper_inputs = nullptr;
  std::string paper_where;
  std::string project_where;
  std::string project_paper_inputs_where;
};

// "max 4.45 % · RMS 2.56 %", "(unstable)" where it rings; a model experiment's RMS error.
std::string figure_value(const json* run) {
  if (run == nullptr) return "–";
  if (run->contains("model_error_percent")) return "RMS " + pct((*run)["model_error_percent"]) + " (model error)";
  if (!run->contains("max_error_last_periods_percent")) return "the plant's, no method";
  std::string v = "max " + pct((*run)["max_error_last_periods_percent"]) + " · RMS " +
                  pct((*run)["rms_error_last_periods_percent"]);
  if ((*run)["unstable"].get<bool>()) v += " **(unstable)**";
  return v;
}

// Whether the paper profile comes within 2x of the paper's envelope, where the paper gives one;
// where it does not, the K_p (a parameter the paper does not give) at which it does, if any.
std::string versus_paper(const std::vector<json>& results, const FigureRow& row) {
  if (row.reported == nullptr || !(*row.reported)["envelope_percent"].is_number() || row.paper == nullptr ||
      !row.paper->contains("max_error_last_periods_percent")) {
    return "–";
  }
  const double envelope = (*row.reported)["envelope_percent"].get<double>();
  const double ratio = (*row.paper)["max_error_last_periods_percent"].get<double>() / envelope;
  const bool within = ratio <= kPaperRatio && ratio >= 1.0 / kPaperRatio;
  const std::string bound = "within " + num(kPaperRatio, 0, "x");
  std::string v = (within ? bound : "**not " + bound + "**") + " (" + num(ratio, 2, "x") + ")";
  if (!within) v += kp_within_paper(results, row.figure, envelope);
  return v;
}

FigureRow& row_of(std::vector<FigureRow>& rows, const std::string& figure) {
  for (FigureRow& r : rows) {
    if (r.figure == figure) return r;
  }
  rows.push_back(FigureRow{figure, nullptr, nullptr, nullptr, nullptr, {}, {}, {}});
  return rows.back();
}

// Whether a project-profile run asks indirect compensation at the measured speed, the paper's
// h*(y_ref, v, y), instead of the project's default, the reference's velocity.
bool paper_inputs(const json& run) {
  return run.contains("controller") && run["controller"] == "indirect" && run["anticipation"] == "none";
}

void place(FigureRow& row, const json& run, const std::string& profile, const std::string& where) {
  if (profile == "paper" && row.paper == nullptr) {
    row.paper = &run;
    row.paper_where = where;
  } else if (profile == "project" && paper_inputs(run)) {
    if (row.project_paper_inputs == nullptr) {
      row.project_paper_inputs = &run;
      row.project_paper_inputs_where = where;
    }
  } else if (profile == "project" && row.project == nullptr) {
    row.project = &run;
    row.project_where = where;
  }
}

std::vector<FigureRow> figure_rows(const std::vector<json>& results) {
  std::vector<FigureRow> rows;
  for (const json& r : results) {
    const std::string scenario = r["scenario"].get<std::string>();
    for (const json& rep : r["reported"]) row_of(rows, rep["figure"].get<std::string>()).reported = &rep;
    if (r.contains("runs")) {
      for (const json& run : r["runs"]) {
        if (!run["figure"].is_string()) continue;
        place(row_of(rows, run["figure"].get<std::string>()), run, run["profile"].get<std::string>(),
              scenario + "/" + run["name"].get<std::string>());
      }
    } else if (r.contains("profile")) {  // a model experiment or the characteristic: one per file
      FigureRow& row = row_of(rows, r["figures"].get<std::string>());
      place(row, r, r["profile"].get<std::string>(), scenario);
      if (r["profile"].get<std::string>() == "both") {
        place(row, r, "paper", scenario);
        place(row, r, "project", scenario);
      }
    }
  }
  return rows;
}

// The evaluation set (scenarios/eval/): each reference at the training point and off it, with the
// project's default (anticipation, feedback-error learning) and with the paper's compensator inputs.
std::string eval_cell(const json* run) {
  if (run == nullptr) return "–";
  const json& settled = (*run)["rms_error_settled_percent"];
  std::string c = pct(settled.is_number() ? settled : (*run)["rms_error_last_periods_percent"]);
  if ((*run)["unstable"].get<bool>()) c += " (unstable)";
  if ((*run)["saturated"].get<bool>()) c += " (saturated)";
  return c;
}

}  // namespace

void write_profiles(const std::vector<json>& results, std::ostream& md) {
  md << "\n## The paper, the paper profile and the project's default\n\n"
     << "Every figure of the paper three ways: what the paper reports, the paper's method as written\n"
     << "(`profile = \"paper\"`, docs/paper-method.md) and this project's default. The paper's statistic is the\n"
     << "error's steady-state envelope read off its plots; *max* is that envelope here, the largest |y_ref - y|\n"
     << "over the steady state, beside its RMS, both in % of the amplitude. The paper gives numbers for Figs.\n"
     << "27 and 28 only; docs/paper-method.md says why the paper profile lands where it does.\n\n"
     << "| Fig. | The paper | Paper profile | Project default | Project default with the paper's inputs h*(y_ref, v, "
        "y) | "
        "Paper profile against the paper | Runs |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (const FigureRow& row : figure_rows(results)) {
    std::string paper = row.reported != nullptr ? (*row.reported)["says"].get<std::string>() : "–";
    if (row.reported != nullptr && (*row.reported)["envelope_percent"].is_number()) {
      paper += " (envelope " + pct((*row.reported)["envelope_percent"], 1) + ")";
    }
    std::string where = row.paper_where;
    for (const std::string* w : {&row.project_where, &row.project_paper_inputs_where}) {
      if (!w->empty()) where += (where.empty() ? "" : ", ") + *w;
    }
    md << "| " << row.figure << " | " << cell(paper) << " | " << figure_value(row.paper) << " | "
       << figure_value(row.project) << " | " << figure_value(row.project_paper_inputs) << " | "
       << versus_paper(results, row) << " | " << cell(where) << " |\n";
  }
}

void write_evaluation_set(const std::vector<json>& results, std::ostream& md) {
  md << "\n## The evaluation set: references users send, at and off the training point\n\n"
     << "`scenarios/eval/`: indirect compensation learning from the start, 120 s (the multi-sine 300 s, the profile\n"
     << "240 s), at the "
     << "training point (the rig as trained: no added load, 40 bar, 25 C) and off it (+40 kg, the accumulator at\n"
     << "32 bar, the oil 20 K warmer at 45 C, drifting, 30 % of the rules null), with the project's default,\n"
     << "*anticipation* (h* asked at the reference's velocity, h*(y_ref, dy_ref/dt, y)) learning by feedback\n"
     << "error at that speed, and with the paper's inputs h*(y_ref, v, y) learning the measured relation by the\n"
     << "recency mean (docs/paper-method.md, steps 6 to 8). Steady error over the last three periods (three\n"
     << "out-and-back moves, three machine cycles), in % of the amplitude, a move's length, a multi-sine's peak or\n"
     << "half a profile's range; a step's from 2 s after each jump (`settle_s`). Every reference but the chirp is\n"
     << "held to 2 % (target `eval`); the chirp, at 1 Hz in its steady state, is reported.\n\n"
     << "| Reference | Training point, project's default | Training point, paper's h* | Off-training, project's "
        "default | "
        "Off-training, paper's h* |\n|---|---|---|---|---|\n";
  for (const json& r : results) {
    if (!r.contains("runs") || !r["scenario"].get<std::string>().starts_with("eval-")) continue;
    std::map<std::string, const json*> by_name;
    for (const json& run : r["runs"]) by_name[run["name"].get<std::string>()] = &run;
    const auto at = [&by_name](const char* name) {
      const auto it = by_name.find(name);
      return it == by_name.end() ? nullptr : it->second;
    };
    md << "| " << r["scenario"].get<std::string>().substr(5) << " | " << eval_cell(at("training-point")) << " | "
       << eval_cell(at("training-point-no-anticipation")) << " | " << eval_cell(at("off-training")) << " | "
       << eval_cell(at("off-training-no-anticipation")) << " |\n";
  }
}

// P_l as a fourth input: each scenario that runs indirect compensation with and without it.
void write_load_pressure(const std::vector<json>& results, std::ostream& md) {
  md << "\n## The load pressure P_l as a fourth input of h*\n\n"
     << "The paper left P_l out of its models and notes that it added to the error under heavy load (end of\n"
     << "§III). Each load-change scenario runs h*(y_ref, v, y) and h*(y_ref, v, y, P_l) side by side.\n\n"
     << "| Scenario | h*(y_ref, v, y) | h*(y_ref, v, y, P_l) | Lower with P_l? |\n|---|---|---|---|\n";
  for (const json& r : results) {
    if (!r.contains("runs")) continue;
    const json* three = nullptr;
    const json* four = nullptr;
    for (const json& run : r["runs"]) {
      if (names_of(run).controller != control::Topology::kIndirect) continue;
      (run["load_pressure_input"].get<bool>() ? four : three) = &run;
    }
    if (three == nullptr || four == nullptr) continue;
    const double a = (*three)["rms_error_last_periods_percent"].get<double>();
    const double b = (*four)["rms_error_last_periods_percent"].get<double>();
    md << "| " << r["scenario"].get<std::string>() << " | " << pct(a) << " | " << pct(b) << " | "
       << (b < a ? "yes" : "no") << " (" << num(b / a, 2, "x") << ") |\n";
  }
}

}  // namespace ehlc::io::results_table
