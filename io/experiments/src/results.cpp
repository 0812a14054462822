// `ehlc results`: every experiment scenario of a directory checked, then run, then the results
// table written section by section from their metrics: the targets, each experiment beside
// what the paper reports, and the load pressure as a fourth input. `--from DIR` reads the
// metrics of runs already on disk instead.
#include "ehlc/io/experiments/results.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "ehlc/io/base/output_dir.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/experiments/scenario.h"

namespace ehlc::io {
namespace {

using nlohmann::json;

// ---------------------------------------------------------------- formatting

std::string pct(const json& v, int digits = 2) {
  if (!v.is_number()) return "–";
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v.get<double>() << " %";
  return s.str();
}

std::string num(const json& v, int digits = 2, const char* unit = "") {
  if (!v.is_number()) return "–";
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v.get<double>() << unit;
  return s.str();
}

std::string cell(std::string text) {  // a Markdown table cell
  for (std::size_t i = 0; (i = text.find('|', i)) != std::string::npos; i += 2) text.replace(i, 1, "\\|");
  return text;
}

// ---------------------------------------------------------------- names in the metrics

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

RunNames names_of(const json& run) {
  return {read_name(run["runtime"], kRuntimeNames), read_name(run["controller"], kControllerNames),
          read_name(run["learning"], kLearningNames),
          run["target"].is_string() ? read_name(run["target"], kTargetNames) : Target::kNone};
}

ScenarioKind kind_of(const json& result) { return read_name(result["kind"], kScenarioKindNames); }

// ---------------------------------------------------------------- running the scenarios

struct Item {
  ScenarioDocument doc;
  ScenarioMeta meta;
};

// The scenarios of `dir`, then those of its evaluation set, `dir/eval/` (where there is one).
std::vector<std::filesystem::path> scenario_files(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  const auto add = [&files](const std::filesystem::path& from) {
    const std::size_t before = files.size();
    for (const auto& entry : std::filesystem::directory_iterator(from)) {
      if (entry.is_regular_file() && entry.path().extension() == ".toml") files.push_back(entry.path());
    }
    std::sort(files.begin() + static_cast<std::ptrdiff_t>(before), files.end());
  };
  add(dir);
  if (std::filesystem::is_directory(dir / "eval")) add(dir / "eval");
  if (files.empty()) throw ConfigError("no scenario files (*.toml) in " + dir.string());
  return files;
}

// Every experiment file, read and checked before any runs (the engine demo is left out: it
// runs on synthetic data, not one of the paper's experiments).
std::vector<Item> check_all(const std::vector<std::filesystem::path>& files, const ExperimentOptions& options) {
  std::vector<Item> items;
  for (const auto& f : files) {
    Item it{load_scenario(f), {}};
    const ConfigTable root(it.doc.table, it.doc.source, "");
    it.meta = read_meta(root, it.doc.base_dir);
    if (it.meta.kind == ScenarioKind::kEngineDemo) continue;
    for (const Item& other : items) {
      if (other.meta.name == it.meta.name) {
        throw ConfigError(it.doc.source + " and " + other.doc.source + " have the same scenario name '" + it.meta.name +
                          "' (their output would share a directory)");
      }
    }
    ExperimentOptions check = options;
    check.check_only = true;
    std::ostringstream ignored;
    (void)run_experiment(root, it.meta, check, ignored);
    items.push_back(std::move(it));
  }
  return items;
}

// Every scenario into its folder of `dir` (the staging directory of o.out_dir).
std::vector<json> run_all(const std::vector<Item>& items, const ResultsOptions& o, const std::filesystem::path& dir,
                          std::ostream& out) {
  std::vector<json> results;
  for (const Item& it : items) {
    ExperimentOptions e = o.experiment;
    e.out_dir = dir / it.meta.name;
    e.shown_out_dir = o.out_dir / it.meta.name;
    out << "== " << it.meta.name << "\n";
    results.push_back(run_experiment(ConfigTable(it.doc.table, it.doc.source, ""), it.meta, e, out));
    results.back()["file"] = it.doc.source;
  }
  return results;
}

// ---------------------------------------------------------------- runs already on disk

// Whether `file` is a scenario's metrics.json (it names the kind; a run's does not).
std::optional<json> scenario_metrics(const std::filesystem::path& file) {
  if (!std::filesystem::is_regular_file(file)) return std::nullopt;
  json j;
  try {
    j = json::parse(read_text_file(file, "metrics", kDataFileMaxBytes));
  } catch (const json::exception& e) {
    throw ConfigError(file.string() + ": " + e.what());
  }
  if (!j.is_object() || !j.contains("kind")) return std::nullopt;
  j["file"] = file.string();
  return j;
}

// The scenarios' metrics under `dir`: its own metrics.json (an offline run's out/<scenario>/,
// a recording), or else each of its folders' (out/results/).
std::vector<json> read_results(const std::filesystem::path& dir) {
  if (std::optional<json> j = scenario_metrics(dir / "metrics.json")) return {*j};
  std::vector<std::filesystem::path> folders;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_directory()) folders.push_back(entry.path());
  }
  std::sort(folders.begin(), folders.end());
  std::vector<json> results;
  for (const std::filesystem::path& f : folders) {
    if (std::optional<json> j = scenario_metrics(f / "metrics.json")) results.push_back(std::move(*j));
  }
  if (results.empty()) {
    throw ConfigError("no scenario's metrics.json in " + dir.string() +
                      " or its folders (`ehlc run` and `ehlc record` write DIR/metrics.json)");
  }
  return results;
}

// ---------------------------------------------------------------- the table's sections

void write_introduction(const ResultsOptions& o, const std::vector<json>& results, std::ostream& md) {
  md << "# Results: the paper's experiments on the simulated actuator\n\n";
  double time_scale = o.experiment.time_scale;
  std::string runs_at = o.out_dir.string() + "/<scenario>/<run>/";
  if (o.from.empty()) {
    md << "Generated by `ehlc results` (`./setup.sh results`), which runs every scenario in `scenarios/` and\n"
       << "rewrites this file; do not edit it by hand. The runs are deterministic: the same file gives the\n"
       << "same figures on every run (lockstep runtime; checked bit for bit on this build). ";
  } else {
    md << "Generated by `ehlc results --from " << o.from.string() << "` from the runs already there (nothing was "
       << "run). ";
    time_scale = results.front().value("time_scale", 1.0);
    const bool one = results.size() == 1 && results.front()["file"] == (o.from / "metrics.json").string();
    runs_at = o.from.string() + (one ? "/<run>/" : "/<scenario>/<run>/");
  }
  md << "Errors are the RMS of y_ref - y in %\n"
     << "of the reference's amplitude; *steady* means over the last reference periods of the run (3 unless\n"
     << "the scenario says otherwise). Each run's figure, telemetry and metrics are under `" << runs_at
     << "`. The metrics are defined in `docs/scenarios.md`.\n";
  if (time_scale != 1.0) {
    md << "\n**Quick version: every duration scaled by " << time_scale
       << "; the figures are not the scenarios' own.**\n";
  }
}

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

// Returns whether every target holds; a target no run is tagged with counts against it only when
// every target is `required` (every scenario was run).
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
  md << "\nA run is *unstable* when, in its steady state, the pump speed's oscillation about its 100 ms moving mean\n"
     << "reaches 5 rad/s, or its command swings across half its limit more than twice as often as the reference\n"
     << "reverses (and twice more), or the error's envelope grows more than 1.5x from the first period to the\n"
     << "last while above 10 % of the amplitude. A run at the motor's speed limit more than 1 % of the time is\n"
     << "*saturated* (at capacity), not unstable by that alone: the error while saturated is given apart.\n";
  return all_hold;
}

std::string model_summary(const json& j) {
  if (!j.contains("experiment")) return "";
  switch (read_name(j["experiment"], kModelExperimentNames)) {
    case ModelExperimentKind::kLoadUpdate:
      return j["model"].get<std::string>() + " trained at " + num(j["training"]["load_mass_kg"], 0, " kg") +
             ", tested at " + num(j["test_load_mass_kg"], 0, " kg") + ": " + pct(j["rms_error_before_update_percent"]) +
             " RMS error (of the half range) before the update, " + pct(j["rms_error_after_update_percent"]) +
             " after " + std::to_string(j["update_samples"].get<std::size_t>()) + " loaded samples; " +
             pct(j["rms_error_at_training_load_percent"]) + " at the training load";
    case ModelExperimentKind::kInverse:
      return "g* errs " + pct(j["rms_error_percent"]) + " RMS of the amplitude; " +
             pct(j["rms_error_in_dead_zone_percent"]) + " while the pump is in the dead-zone, " +
             pct(j["rms_error_outside_dead_zone_percent"]) + " outside";
    case ModelExperimentKind::kSimulatedDirect:
      return "f* alone follows y_ref with " + pct(j["rms_error_direct_model_percent"]) +
             " RMS error (the actuator: " + pct(j["rms_error_actuator_percent"]) +
             "); g* in series with f*: " + pct(j["rms_error_compensated_percent"]);
  }
  return "";
}

void write_characteristic(const json& r, std::ostream& md) {
  md << "| Load | Dead-zone (pump speed at rest) | v x omega hysteresis |\n|---|---|---|\n";
  for (const json& l : r["loads"]) {
    md << "| " << num(l["load_kg"], 0, " kg") << " | [" << num(l["dead_zone_lower_rad_s"]) << ", "
       << num(l["dead_zone_upper_rad_s"]) << "] rad/s | " << num(l["hysteresis_area"], 4) << " |\n";
  }
  md << "\nDrift (Fig. 30): 60 kg over " << num(r["drift"]["duration_s"], 0, " s") << ", accumulator to "
     << num(r["drift"]["accumulator_end_pa"].get<double>() / 1e5, 0, " bar") << ", oil to "
     << num(r["drift"]["temperature_end_c"], 0, " °C") << "; figures `characteristic.png`, `drift.png`.\n";
}

// "0.0 %", or the share at the limit and the error there: "12.3 % (4.10 % RMS there)".
std::string saturation_cell(const json& run) {
  const double share = run["saturation_fraction"].get<double>();
  std::string cell = num(share * 100.0, 1, " %");
  if (share > 0.0) cell += " (" + pct(run["rms_error_saturated_percent"]) + " RMS there)";
  return cell;
}

void write_run_row(const json& run, std::ostream& md) {
  const std::string name = run["name"].get<std::string>();
  const std::string label = run["label"].get<std::string>();
  md << "| " << cell(name + (label.empty() ? "" : ": " + label)) << " (" << run["runtime"].get<std::string>() << ") | "
     << pct(run["rms_error_last_periods_percent"]) << " | " << pct(run["rms_error_percent"]) << " | "
     << pct(run["max_error_last_periods_percent"]) << " | "
     << pct(run.value("rms_error_before_learning_percent", json())) << " | "
     << pct(run.value("rms_error_first_period_after_percent", json())) << " | " << num(run["time_to_halve_s"], 1, " s")
     << " | " << num(run["dead_zone_fraction"].get<double>() * 100.0, 1, " %") << " | "
     << num(run["omega_oscillation_rad_s"], 2, " rad/s") << " | " << saturation_cell(run) << " | "
     << (run["unstable"].get<bool>() ? "**yes**" : "no") << " | " << run["snapshots"]["applied"].get<std::uint64_t>()
     << " | " << run["deadline_misses"].get<std::uint64_t>() << " |\n";
}

// The serial cycle beside the same controller, learning the same way, on the two-thread runtime.
void write_serial_cycle_comparison(const json& runs, std::ostream& md) {
  for (const json& serial : runs) {
    const RunNames l = names_of(serial);
    if (l.runtime != rt::Mode::kSerialCycle) continue;
    for (const json& peer : runs) {
      const RunNames p = names_of(peer);
      if (p.runtime == rt::Mode::kSerialCycle || p.controller != l.controller || p.learning != l.learning ||
          peer["profile"] != serial["profile"]) {
        continue;
      }
      md << "\nThe serial cycle against the two-thread runtime, " << serial["controller"].get<std::string>()
         << " compensation: omega oscillation " << num(serial["omega_oscillation_rad_s"], 2) << " against "
         << num(peer["omega_oscillation_rad_s"], 2) << " rad/s ("
         << num(serial["omega_oscillation_rad_s"].get<double>() / peer["omega_oscillation_rad_s"].get<double>(), 1, "x")
         << "), steady error " << pct(serial["rms_error_last_periods_percent"]) << " against "
         << pct(peer["rms_error_last_periods_percent"]) << ".\n";
      break;
    }
  }
}

// Each run's RMS error period by period (show_periods): how fast each one adapts.
void write_periods(const json& runs, std::ostream& md) {
  md << "\nRMS error of each reference period (% of the amplitude):\n\n| Period |";
  std::size_t periods = 0;
  for (const json& run : runs) {
    md << " " << cell(run["name"].get<std::string>()) << " |";
    periods = std::max(periods, run["period_rms_error_percent"].size());
  }
  md << "\n|---|";
  for (std::size_t i = 0; i < runs.size(); ++i) md << "---|";
  md << "\n";
  for (std::size_t p = 0; p < periods; ++p) {
    md << "| " << p + 1 << " |";
    for (const json& run : runs) {
      const json& e = run["period_rms_error_percent"];
      md << " " << (p < e.size() ? num(e[p]) : std::string("–")) << " |";
    }
    md << "\n";
  }
}

void write_control_runs(const json& r, std::ostream& md) {
  md << "| Run | Steady error | Whole run | Max (steady) | Before learning (and compensation) | First period after | "
        "Halved after | Pump in dead-zone | Omega oscillation | Saturated | Unstable | Versions applied | Deadline "
        "misses "
        "|\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& run : r["runs"]) write_run_row(run, md);
  write_serial_cycle_comparison(r["runs"], md);
  if (r.value("show_periods", false)) write_periods(r["runs"], md);
}

// Every experiment, with what the paper says.
void write_experiments(const std::vector<json>& results, std::ostream& md) {
  md << "\n## Experiments\n";
  for (const json& r : results) {
    const std::string figures = r["figures"].get<std::string>();
    md << "\n### " << (figures.empty() ? "" : "Fig. " + figures + ": ") << r["title"].get<std::string>() << "\n\n"
       << "`" << r["file"].get<std::string>() << "`. **The paper:** " << r["paper"].get<std::string>() << "\n\n";
    if (!r["note"].get<std::string>().empty()) md << "**Note:** " << r["note"].get<std::string>() << "\n\n";
    switch (kind_of(r)) {
      case ScenarioKind::kModel: md << "**Measured:** " << model_summary(r) << ".\n"; break;
      case ScenarioKind::kCharacteristic: write_characteristic(r, md); break;
      case ScenarioKind::kControl:
      case ScenarioKind::kEngineDemo: write_control_runs(r, md); break;
    }
  }
}

// ---------------------------------------------------------------- the paper, its method, ours

// One figure of the paper: what it reports, and the run of each profile that stands for it.
struct FigureRow {
  std::string figure;
  const json* reported = nullptr;
  const json* paper = nullptr;    ///< the paper profile's run (or model experiment)
  const json* project = nullptr;  ///< the project default's
  std::string paper_where;
  std::string project_where;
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

// Whether the paper profile comes within 1.5x of the paper's envelope, where the paper gives one.
std::string versus_paper(const FigureRow& row) {
  if (row.reported == nullptr || !(*row.reported)["envelope_percent"].is_number() || row.paper == nullptr ||
      !row.paper->contains("max_error_last_periods_percent")) {
    return "–";
  }
  const double ratio =
      (*row.paper)["max_error_last_periods_percent"].get<double>() / (*row.reported)["envelope_percent"].get<double>();
  const bool within = ratio <= 1.5 && ratio >= 1.0 / 1.5;
  return std::string(within ? "within 1.5x" : "**not within 1.5x**") + " (" + num(ratio, 2, "x") + ")";
}

FigureRow& row_of(std::vector<FigureRow>& rows, const std::string& figure) {
  for (FigureRow& r : rows) {
    if (r.figure == figure) return r;
  }
  rows.push_back(FigureRow{figure, nullptr, nullptr, nullptr, {}, {}});
  return rows.back();
}

void place(FigureRow& row, const json& run, const std::string& profile, const std::string& where) {
  if (profile == "paper" && row.paper == nullptr) {
    row.paper = &run;
    row.paper_where = where;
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

void write_profiles(const std::vector<json>& results, std::ostream& md) {
  md << "\n## The paper, the paper profile and the project's default\n\n"
     << "Every figure of the paper three ways: what the paper reports, the paper's method as written\n"
     << "(`profile = \"paper\"`, docs/paper-method.md) and this project's default. The paper's statistic is the\n"
     << "error's steady-state envelope read off its plots; *max* is that envelope here, the largest |y_ref - y|\n"
     << "over the steady state, beside its RMS, both in % of the amplitude. The paper gives numbers for Figs.\n"
     << "27 and 28 only; docs/paper-method.md says why the paper profile lands where it does.\n\n"
     << "| Fig. | The paper | Paper profile | Project default | Paper profile against the paper | Runs |\n"
     << "|---|---|---|---|---|---|\n";
  for (const FigureRow& row : figure_rows(results)) {
    std::string paper = row.reported != nullptr ? (*row.reported)["says"].get<std::string>() : "–";
    if (row.reported != nullptr && (*row.reported)["envelope_percent"].is_number()) {
      paper += " (envelope " + pct((*row.reported)["envelope_percent"], 1) + ")";
    }
    md << "| " << row.figure << " | " << cell(paper) << " | " << figure_value(row.paper) << " | "
       << figure_value(row.project) << " | " << versus_paper(row) << " | " << cell(row.paper_where) << ", "
       << cell(row.project_where) << " |\n";
  }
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

void write_table(const std::filesystem::path& table, const std::string& text) {
  std::filesystem::create_directories(table.parent_path().empty() ? "." : table.parent_path());
  write_text_file_atomically(table, text);
}

// The runs of every scenario, into o.out_dir as a whole (output_dir.h): the table is only
// written once they all are.
std::vector<json> run_into_out_dir(const ResultsOptions& o, std::ostream& out) {
  const std::vector<Item> items = check_all(scenario_files(o.scenarios_dir), o.experiment);
  OutputDir output(o.out_dir, "results");
  std::vector<json> results = run_all(items, o, output.staging(), out);
  output.commit();
  return results;
}

// The table's path checked before anything runs (it was written only after every run): not a
// directory, and its nearest existing folder a folder this process may write in.
void check_table_path(const std::filesystem::path& table) {
  std::error_code ec;
  if (std::filesystem::is_directory(table, ec)) {
    throw ConfigError("--table " + table.string() + " is a directory; it must name a file");
  }
  std::filesystem::path dir = table.parent_path().empty() ? std::filesystem::path(".") : table.parent_path();
  while (!std::filesystem::exists(dir, ec) && dir.has_parent_path() && dir.parent_path() != dir)
    dir = dir.parent_path();
  if (!std::filesystem::is_directory(dir, ec)) {
    throw ConfigError("--table " + table.string() + " cannot be written: " + dir.string() + " is not a directory");
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    throw ConfigError("--table " + table.string() + " cannot be written: " + dir.string() + ": " +
                      std::generic_category().message(errno));
  }
}

}  // namespace

bool run_results(const ResultsOptions& o, std::ostream& out) {
  if (!o.table.empty()) check_table_path(o.table);
  const std::vector<json> results = o.from.empty() ? run_into_out_dir(o, out) : read_results(o.from);
  std::ostringstream md;
  write_introduction(o, results, md);
  const bool all_hold = write_targets(results, o.from.empty(), md);
  write_profiles(results, md);
  write_evaluation_set(results, md);
  write_experiments(results, md);
  write_load_pressure(results, md);
  if (o.table.empty()) {
    out << md.str();
    return all_hold;
  }
  write_table(o.table, md.str());
  const char* holds = o.from.empty() ? " (every target holds)" : " (every target measured holds)";
  out << "wrote " << o.table.string() << (all_hold ? holds : " (a target does NOT hold)") << "\n";
  return all_hold;
}

}  // namespace ehlc::io
