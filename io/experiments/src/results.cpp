// `ehlc results` (experiments/results.h): every experiment scenario of a directory checked, then
// run, or with `--from DIR` the metrics of runs already on disk read; then the results table
// written from their metrics, section by section (results_table.h).
#include "ehlc/io/experiments/results.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <iomanip>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "ehlc/io/base/output_dir.h"
#include "ehlc/io/base/parallel.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/experiments/scenario.h"
#include "results_table.h"

namespace ehlc::io {
namespace {

using nlohmann::json;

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

// Every scenario into its folder of `dir` (the staging directory of o.out_dir), o.jobs at a
// time (parallel.h), each one's output printed whole, in name order: the same output, metrics
// and table at any number of jobs. Progress bars only for one at a time (they would overwrite
// each other).
std::vector<json> run_all(const std::vector<Item>& items, const ResultsOptions& o, const std::filesystem::path& dir,
                          std::ostream& out) {
  const unsigned jobs = jobs_for(o.jobs, items.size());
  ExperimentOptions base = o.experiment;  // the memory budget each scenario's own, as one at a time
  if (jobs > 1) base.progress = false;
  if (o.jobs > 0) base.jobs = o.jobs;  // a stability scenario's cases too: --jobs 1, one run at a time
  std::vector<json> results(items.size());
  std::vector<std::string> logs(items.size());
  std::vector<std::vector<rt::StopReport>> stops(items.size());  // each one's, then the caller's in order
  run_in_order(
      items.size(), jobs,
      [&](std::size_t i) {
        ExperimentOptions e = base;
        e.out_dir = dir / items[i].meta.name;
        e.shown_out_dir = o.out_dir / items[i].meta.name;
        e.stops = base.stops != nullptr ? &stops[i] : nullptr;
        std::ostringstream log;
        try {
          results[i] = run_experiment(ConfigTable(items[i].doc.table, items[i].doc.source, ""), items[i].meta, e, log);
        } catch (...) {
          logs[i] = log.str();  // what it said before it failed
          throw;
        }
        results[i]["file"] = items[i].doc.source;
        logs[i] = log.str();
      },
      [&](std::size_t i) {
        out << "== " << items[i].meta.name << "\n" << logs[i] << std::flush;
        if (base.stops != nullptr) base.stops->insert(base.stops->end(), stops[i].begin(), stops[i].end());
      });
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

// The table's path checked before anything runs (the table is written only after every run):
// not a directory, and its nearest existing folder a folder this process may write in.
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
  const auto started = std::chrono::steady_clock::now();
  const std::vector<json> results = o.from.empty() ? run_into_out_dir(o, out) : read_results(o.from);
  if (o.from.empty()) {
    // The wall time of the runs (not of the table): what a speed-up of the simulator or the
    // runtime buys every user of `ehlc results`, and CI.
    const std::chrono::duration<double> took = std::chrono::steady_clock::now() - started;
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << "results   " << results.size() << " scenarios run in " << took.count()
         << " s\n";
    out << line.str();
  }
  std::ostringstream md;
  results_table::write_introduction(o, results, md);
  const bool all_hold = results_table::write_targets(results, o.from.empty(), md);
  results_table::write_profiles(results, md);
  results_table::write_paper_stability(results, md);
  results_table::write_evaluation_set(results, md);
  results_table::write_experiments(results, md);
  results_table::write_load_pressure(results, md);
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
