// load_scenario and run_scenario: a scenario file from its text to its outputs.
#include "ehlc/io/experiments/scenario.h"

#include <ostream>

#include "ehlc/io/base/output_dir.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/experiments/engine_demo.h"
#include "embedded_scenarios.h"

namespace ehlc::io {
namespace {

std::string label(const ScenarioDocument& doc) { return doc.embedded ? "embedded default" : doc.source; }

void run_demo(const ScenarioDocument& doc, const ConfigTable& root, const ScenarioMeta& meta,
              const std::filesystem::path& dir, const ExperimentOptions& options, std::ostream& out) {
  if (options.time_scale != 1.0 || options.realtime_pacing || options.realtime_setup) {
    throw ConfigError(doc.source + ": --time-scale, --realtime and --rt apply to experiments, not to the engine demo");
  }
  const EngineDemoConfig config = read_engine_demo(root, meta.name, meta.seed);
  root.reject_unknown_keys();
  out << "ehlc run: " << meta.name << " (" << label(doc) << ")\n";
  OutputDir output(dir, "run");
  run_engine_demo(config, output.staging(), out, dir);
  output.commit();
}

void announce_experiment(const ScenarioDocument& doc, const ScenarioMeta& meta, std::ostream& out) {
  out << "ehlc run: " << meta.name << " (" << label(doc) << ")"
      << (meta.figures.empty() ? "" : ", the paper's Fig. " + meta.figures) << "\n         " << meta.title << "\n";
}

// What the run wrote: figure.png only where figures were drawn.
void describe_outputs(ScenarioKind kind, const std::filesystem::path& dir, bool plots, std::ostream& out) {
  const char* figure = plots ? "figure.png, " : "";
  if (kind == ScenarioKind::kControl) {
    out << "output    " << dir.string() << "/: metrics.json, the trained models (*.ehlc); per run <run>/:\n"
        << "          " << figure << "telemetry.csv, metrics.json (columns and metrics: docs/scenarios.md)\n";
  } else if (kind == ScenarioKind::kModel) {
    out << "output    " << dir.string() << "/: " << figure << "model.csv, metrics.json, the trained models (*.ehlc)\n";
  }
}

}  // namespace

ScenarioDocument load_scenario(const std::filesystem::path& path) {
  ScenarioDocument doc;
  doc.embedded = path.empty();
  if (doc.embedded) {
    doc.source = std::string("embedded scenario '") + kDefaultScenarioName + "'";
    doc.text = kDefaultScenario;
    doc.table = ConfigTable::parse(doc.text, doc.source);
    doc.base_dir = std::filesystem::current_path();
  } else {
    doc.source = path.string();
    doc.text = read_text_file(path, "scenario");
    doc.table = ConfigTable::parse(doc.text, doc.source);
    doc.base_dir = std::filesystem::absolute(path).parent_path();
  }
  return doc;
}

void run_scenario(const ScenarioDocument& doc, const std::filesystem::path& out_dir, ExperimentOptions options,
                  std::ostream& out) {
  const ConfigTable root(doc.table, doc.source, "");
  const ScenarioMeta meta = read_meta(root, doc.base_dir);
  const std::filesystem::path dir = out_dir.empty() ? std::filesystem::path("out") / meta.name : out_dir;
  if (meta.kind == ScenarioKind::kEngineDemo) {
    run_demo(doc, root, meta, dir, options, out);
    return;
  }
  announce_experiment(doc, meta, out);
  // Written into DIR.tmp-PID, which replaces DIR when the run is complete: a run killed or
  // failing leaves the previous DIR as it was (output_dir.h).
  OutputDir output(dir, "run");
  options.out_dir = output.staging();
  options.shown_out_dir = dir;
  options.scenario_text = doc.text;
  (void)run_experiment(root, meta, options, out);
  output.commit();
  describe_outputs(meta.kind, dir, options.plots, out);
}

}  // namespace ehlc::io
