// kind = "stability" (docs/scenarios.md): the paper profile's runs that stand for a figure, in
// other scenario files, run again with K_p scaled (the training stage at the same K_p) and on a
// noisy rig over several seeds: whether each figure's stable or unstable flag holds away from
// the nominal set-up, and how near each run came to the instability criteria (its margin).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "ehlc/io/base/parallel.h"
#include "ehlc/io/experiments/control_plan.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/files/memory_budget.h"
#include "ehlc/io/files/metrics.h"

namespace ehlc::io::detail {
namespace {

// One set-up the figures are run at: K_p times `kp_scale`, on the noisy rig with `seed` or not.
struct Case {
  std::string name;
  double kp_scale = 1.0;
  bool noisy = false;
  std::int64_t seed = 1;
  std::optional<double> extrapolation_gain;  ///< set in each run the case runs (serial cycle)
};

struct StabilitySpec {
  std::vector<std::filesystem::path> scenarios;
  std::set<std::string> unstable_figures;  ///< the paper's pattern: these ring, the others do not
  std::vector<Case> cases;
  std::filesystem::path noisy_plant;
};

std::string scale_name(double s) {
  std::ostringstream o;
  o << "kp-x" << s;
  return o.str();
}

StabilitySpec read_stability(const ConfigTable& root, const ScenarioMeta& meta) {
  const ConfigTable t = root.table("stability");
  StabilitySpec s;
  for (const std::string& f : t.texts("scenarios")) s.scenarios.push_back(meta.base_dir / f);
  if (t.has("unstable_figures")) {
    for (const std::string& f : t.texts("unstable_figures")) s.unstable_figures.insert(f);
  }
  s.cases.push_back({"nominal", 1.0, false, 1, std::nullopt});
  for (const double k : t.numbers("kp_scales", 0.01, 100.0)) {
    if (k == 1.0) throw ConfigError(t.where("kp_scales") + ": 1 is the nominal case, run anyway");
    s.cases.push_back({scale_name(k), k, false, 1, std::nullopt});
  }
  if (t.has("seeds")) {
    s.noisy_plant = meta.base_dir / t.text_or("noisy_plant", "plant/noisy-rig.toml");
    for (const std::int64_t seed : t.integers("seeds", 0, INT64_MAX)) {
      s.cases.push_back({"noisy-seed-" + std::to_string(seed), 1.0, true, seed, std::nullopt});
    }
  } else if (t.has("noisy_plant")) {
    throw ConfigError(t.where("noisy_plant") + " needs seeds: the noisy rig's seeds to run it with");
  }
  if (t.has("extrapolation_gains")) {
    for (const double g : t.numbers("extrapolation_gains", -10.0, 10.0)) {
      s.cases.push_back({"extrapolated-" + fmt(g), 1.0, false, 1, g});
    }
  }
  t.reject_unknown_keys();
  root.reject_unknown_keys();
  return s;
}

// K_p times `scale` in [control], in every [[variant]] that sets its own, and in [training].
void scale_gains(toml::table& doc, double scale) {
  const double nominal = control::PRegulator{}.gain_rad_s_per_m;
  const auto scaled = [&](toml::table& t, bool always) {
    const std::optional<double> kp = t["kp_rad_s_per_m"].value<double>();
    if (kp || always) t.insert_or_assign("kp_rad_s_per_m", kp.value_or(nominal) * scale);
  };
  if (toml::table* c = doc["control"].as_table()) scaled(*c, true);
  if (toml::table* tr = doc["training"].as_table()) scaled(*tr, false);
  if (toml::array* vs = doc["variant"].as_array()) {
    for (toml::node& v : *vs) {
      if (toml::table* vt = v.as_table()) scaled(*vt, false);
    }
  }
}

// The extrapolation gain `gain` in each of `runs` (serial-cycle runs: a figure's paper runs).
void extrapolate(toml::table& doc, const std::vector<std::string>& runs, double gain) {
  if (toml::array* vs = doc["variant"].as_array()) {
    for (toml::node& v : *vs) {
      toml::table* vt = v.as_table();
      if (vt == nullptr) continue;
      const std::optional<std::string> name = (*vt)["name"].value<std::string>();
      if (name && std::find(runs.begin(), runs.end(), *name) != runs.end())
        vt->insert_or_assign("extrapolation_gain", gain);
    }
  }
}

// The rig with sensor noise, seeded; refused where the scenario has a plant of its own.
void make_noisy(toml::table& doc, const Case& c, const StabilitySpec& s, const std::string& source) {
  if (!doc.contains("plant")) doc.insert("plant", toml::table{});
  toml::table& plant = *doc["plant"].as_table();
  const std::string params = plant["params"].value_or(std::string("lab-rig"));
  if (params != "lab-rig") {
    throw ConfigError(source + ": [plant] params = '" + params +
                      "': the noisy cases replace the embedded lab-rig only (the noisy rig is the lab-rig with noise)");
  }
  plant.insert_or_assign("params", s.noisy_plant.string());
  plant.insert_or_assign("seed", c.seed);
}

// The runs of a scenario that stand for a compensating figure with the paper profile.
std::vector<std::string> figure_runs(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o) {
  std::ostringstream ignored;
  const ControlPlan plan = read_control_plan(root, meta, o, ignored);
  std::vector<std::string> names;
  for (const ControlRun& r : plan.runs) {
    if (r.spec.profile == Profile::kPaper && !r.spec.figure.empty() && r.compensates()) names.push_back(r.spec.name);
  }
  return names;
}

// The criterion nearest its limit, as the fraction of the way from a quiet run to the limit
// (1 and more: flagged unstable): the pump speed's oscillation of its limit; the command's
// reversals beyond the reference's, of the limit's excess over them; the error envelope's
// growth beyond none (x1), of the limit's (x1.5), where the error is above the floor.
json margin_of(const json& run) {
  const double osc = run["omega_oscillation_rad_s"].get<double>() / kUnstableOscillation;
  const double reference = run["reference_reversals"].get<double>();
  const double reversal_limit = static_cast<double>(kUnstableReversals) * reference + 2.0;
  const double rev = std::max(0.0, run["command_reversals"].get<double>() - reference) / (reversal_limit - reference);
  const bool above_floor = run["max_error_last_periods_percent"].get<double>() > kUnstableGrowthFloor;
  const double growth =
      above_floor ? std::max(0.0, run["error_growth"].get<double>() - 1.0) / (kUnstableGrowth - 1.0) : 0.0;
  const char* by = "oscillation";
  double worst = osc;
  if (rev > worst) {
    worst = rev;
    by = "reversals";
  }
  if (growth > worst) {
    worst = growth;
    by = "growth";
  }
  return {{"fraction", worst}, {"criterion", by}};
}

struct Scenario {
  ScenarioDocument doc;
  ScenarioMeta meta;
  std::vector<std::string> runs;
};

}  // namespace

json run_stability(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out) {
  const StabilitySpec spec = read_stability(root, meta);
  if (o.remote != nullptr || o.checkpoint.saving() || o.checkpoint.resuming()) {
    throw ConfigError(root.source() +
                      ": a stability scenario runs the simulated rig only (no --dds, --checkpoint, --resume)");
  }
  // Every file and every case checked before anything runs; the training records a case
  // shares (one per [plant] and [training] and K_p) held against the memory budget.
  std::vector<Scenario> scenarios;
  std::vector<std::map<std::pair<std::string, double>, double>> shared(spec.cases.size());
  for (const std::filesystem::path& f : spec.scenarios) {
    Scenario s{load_scenario(f), {}, {}};
    const ConfigTable r(s.doc.table, s.doc.source, "");
    s.meta = read_meta(r, s.doc.base_dir);
    if (s.meta.kind != ScenarioKind::kControl)
      throw ConfigError(root.source() + ": " + f.string() + " is not a control scenario");
    s.runs = figure_runs(r, s.meta, o);
    if (s.runs.empty()) {
      throw ConfigError(root.source() + ": " + f.string() +
                        " has no paper-profile run that stands for a compensating figure");
    }
    for (std::size_t k = 0; k < spec.cases.size(); ++k) {
      const Case& c = spec.cases[k];
      toml::table doc = s.doc.table;
      scale_gains(doc, c.kp_scale);
      if (c.noisy) make_noisy(doc, c, spec, s.doc.source);
      if (c.extrapolation_gain) extrapolate(doc, s.runs, *c.extrapolation_gain);
      ExperimentOptions check = o;
      check.check_only = true;
      check.only_runs = s.runs;
      std::ostringstream ignored;
      const ConfigTable as_run(doc, s.doc.source + " (" + c.name + ")", "");
      (void)run_experiment(as_run, s.meta, check, ignored);
      const ControlPlan plan = read_control_plan(as_run, s.meta, check, ignored);
      const double bytes = check_training_as_run(plan.training, plan.rig.config, o.time_scale, as_run.source());
      for (const ControlRun& run : plan.runs) {
        if (std::find(s.runs.begin(), s.runs.end(), run.spec.name) == s.runs.end()) continue;
        shared[k][{training_key(doc, o.time_scale), run.spec.training_kp_rad_s_per_m}] = bytes;
      }
    }
    scenarios.push_back(std::move(s));
  }
  double largest = 0.0;  // a case's shared training records, the most
  for (std::size_t k = 0; k < spec.cases.size(); ++k) {
    double bytes = 0.0;
    for (const auto& [key, b] : shared[k]) bytes += b;
    largest = std::max(largest, bytes);
    check_memory_budget(bytes, o.memory_budget_bytes, root.source() + ": case '" + spec.cases[k].name + "': ",
                        std::to_string(shared[k].size()) +
                            " training records its scenarios share, beside each run's own, checked with its scenario");
  }
  // o.jobs cases at once (real-time pacing: one), as many as the budget holds the shared training
  // records of (each case alone within it, as checked above).
  const double budget =
      static_cast<double>(o.memory_budget_bytes > 0 ? o.memory_budget_bytes : default_memory_budget_bytes());
  const auto fit = largest > 0.0 ? static_cast<unsigned>(std::clamp(std::floor(budget / largest), 1.0, 1024.0)) : ~0U;
  const unsigned jobs = o.realtime_pacing || o.realtime_setup ? 1U : std::min(fit, jobs_for(o.jobs, spec.cases.size()));
  json j = {{"kind", "stability"}, {"cases", json::array()}, {"stability_runs", json::array()}};
  for (const Case& c : spec.cases) {
    j["cases"].push_back({{"name", c.name},
                          {"kp_scale", c.kp_scale},
                          {"noisy", c.noisy},
                          {"seed", c.seed},
                          {"extrapolation_gain", c.extrapolation_gain ? json(*c.extrapolation_gain) : json(nullptr)}});
  }
  if (o.check_only) return j;
  // Case by case, so that the scenarios of one [plant] and [training] share their training
  // records (the same inputs make the same record) and only a case's are held by its job;
  // `jobs` cases at once, their lines printed in case order (parallel.h).
  out << std::fixed << std::setprecision(2);
  // per case, per scenario, per run: its entry; and the case's lines
  std::vector<std::vector<std::vector<json>>> entries(spec.cases.size());
  std::vector<std::string> lines(spec.cases.size());
  std::vector<std::vector<rt::StopReport>> stops(spec.cases.size());  // each case's, then o.stops in order
  std::vector<std::vector<std::string>> figure(scenarios.size());
  for (std::size_t k = 0; k < scenarios.size(); ++k) figure[k].resize(scenarios[k].runs.size());
  for (std::vector<std::vector<json>>& e : entries) {
    e.resize(scenarios.size());
    for (std::size_t k = 0; k < scenarios.size(); ++k) e[k].resize(scenarios[k].runs.size());
  }
  const auto run_case = [&](std::size_t ci) {
    const Case& c = spec.cases[ci];
    TrainingRecordCache records;
    std::ostringstream said;
    said << std::fixed << std::setprecision(2);
    for (std::size_t k = 0; k < scenarios.size(); ++k) {
      const Scenario& s = scenarios[k];
      toml::table doc = s.doc.table;
      scale_gains(doc, c.kp_scale);
      if (c.noisy) make_noisy(doc, c, spec, s.doc.source);
      if (c.extrapolation_gain) extrapolate(doc, s.runs, *c.extrapolation_gain);
      ExperimentOptions e = o;
      e.out_dir = o.out_dir / s.meta.name / c.name;
      e.only_runs = s.runs;
      e.progress = false;
      e.plots = false;  // the figures' own scenarios draw them; these are their margins
      e.training_records = &records;
      e.training_key = training_key(doc, o.time_scale);
      e.stops = o.stops != nullptr ? &stops[ci] : nullptr;
      std::ostringstream log;
      const json result = run_experiment(ConfigTable(doc, s.doc.source + " (" + c.name + ")", ""), s.meta, e, log);
      for (const json& run : result["runs"]) {
        const auto at = std::find(s.runs.begin(), s.runs.end(), run["name"].get<std::string>());
        if (at == s.runs.end()) continue;
        const auto i = static_cast<std::size_t>(at - s.runs.begin());
        const json margin = margin_of(run);
        entries[ci][k][i] = {
            {"case", c.name},
            {"kp_rad_s_per_m", run["kp_rad_s_per_m"]},
            {"unstable", run["unstable"]},
            {"saturated", run["saturated"]},
            {"max_error_last_periods_percent", run["max_error_last_periods_percent"]},
            {"rms_error_last_periods_percent", run["rms_error_last_periods_percent"]},
            {"omega_oscillation_rad_s", run["omega_oscillation_rad_s"]},
            {"error_growth", run["error_growth"]},
            {"margin", margin},
            {"speed_loop_gain", run.contains("speed_loop") ? run["speed_loop"]["gain"] : json(nullptr)},
            {"command_hash", run["command_hash"]}};
        if (ci == 0) figure[k][i] = run["figure"].get<std::string>();  // the same in every case
        said << "stability " << s.meta.name << "/" << s.runs[i] << " " << c.name << ": max "
             << run["max_error_last_periods_percent"].get<double>() << " % RMS "
             << run["rms_error_last_periods_percent"].get<double>() << " %, "
             << (run["unstable"].get<bool>() ? "UNSTABLE" : "stable") << " (" << margin["criterion"].get<std::string>()
             << " at " << margin["fraction"].get<double>() << " of its limit)\n";
      }
    }
    lines[ci] = said.str();
  };
  run_in_order(spec.cases.size(), jobs, run_case, [&](std::size_t ci) {
    out << lines[ci] << std::flush;
    if (o.stops != nullptr) o.stops->insert(o.stops->end(), stops[ci].begin(), stops[ci].end());
  });
  std::vector<std::vector<json>> per_run(scenarios.size());
  for (std::size_t k = 0; k < scenarios.size(); ++k) {
    per_run[k].assign(scenarios[k].runs.size(), json::array());
    for (std::size_t i = 0; i < scenarios[k].runs.size(); ++i) {
      for (std::size_t ci = 0; ci < spec.cases.size(); ++ci) {
        if (!entries[ci][k][i].is_null()) per_run[k][i].push_back(entries[ci][k][i]);
      }
    }
  }
  for (std::size_t k = 0; k < scenarios.size(); ++k) {
    for (std::size_t i = 0; i < scenarios[k].runs.size(); ++i) {
      j["stability_runs"].push_back({{"figure", figure[k][i]},
                                     {"scenario", scenarios[k].meta.name},
                                     {"run", scenarios[k].runs[i]},
                                     {"paper_unstable", spec.unstable_figures.count(figure[k][i]) > 0},
                                     {"cases", per_run[k][i]}});
    }
  }
  return j;
}

}  // namespace ehlc::io::detail
