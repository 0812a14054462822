// Internal to the experiments (experiment*.cpp, control_spec.cpp): the parts every kind of
// scenario shares, reading [plant], [training] and references, the training stage, figures and
// JSON output, and the entry point of each kind.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "ehlc/control/reference.h"
#include "ehlc/fuzzy/completion.h"
#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/config.h"
#include "ehlc/io/experiment.h"
#include "ehlc/io/plant_config.h"
#include "ehlc/plant/dead_zone.h"
#include "ehlc/training/closed_loop.h"
#include "ehlc/training/training.h"

namespace ehlc::io::detail {

using control::Reference;
using nlohmann::json;

/// An optional number that the file did not give.
inline constexpr double kNoOverride = std::numeric_limits<double>::quiet_NaN();

struct PlantSpec {
  PlantConfig config;
  std::string source;
};

/// [plant]; `load_key` and `drift_key`: whether the kind uses those keys (a key it would ignore
/// is refused).
PlantSpec read_plant_spec(const ConfigTable& root, const ScenarioMeta& meta, bool load_key, bool drift_key);

/// A reference table, `{ shape, centre_m, amplitude_m, frequency_hz }`, over `base`.
Reference read_reference(const ConfigTable& t, Reference base);

struct TrainingSpec {
  bool present = false;
  double load_mass_kg = kNoOverride;
  training::TrainingSpec runs;
  training::ModelOptions model;
  bool complete = true;
};

/// [training], if there is one.
TrainingSpec read_training(const ConfigTable& root);

std::string fmt(double v);
void write_json(const std::filesystem::path& path, const json& j);
/// Draws a figure from its spec with io/plots/experiment_figure.py (unless plots are off).
void plot(const ExperimentOptions& o, const std::filesystem::path& spec);
/// One series of a figure spec.
json series(const std::string& column, const std::string& label, double scale = 1.0, const char* style = "solid");

/// The training stage of a scenario: the record is made once, each model extracted once.
class Training {
 public:
  Training(const TrainingSpec& spec, const PlantConfig& plant, double time_scale) : spec_(spec), plant_(plant) {
    spec_.runs.seconds_per_reference *= time_scale;
    if (!std::isnan(spec.load_mass_kg)) plant_.params.load_mass_kg = spec.load_mass_kg;
  }

  [[nodiscard]] bool present() const noexcept { return spec_.present; }
  [[nodiscard]] const plant::ActuatorParams& params() const noexcept { return plant_.params; }

  const std::vector<training::TraceRow>& rows() {
    if (rows_.empty()) rows_ = training::record_training(plant_.params, plant_.noise, spec_.runs);
    return rows_;
  }

  /// The model extracted from the training record (completed by interpolation if asked).
  const fuzzy::RuleBase& model(training::ModelKind kind) {
    auto it = models_.find(kind);
    if (it != models_.end()) return it->second;
    fuzzy::ExtractionReport report;
    fuzzy::RuleBase rb = training::extract_model(kind, rows(), spec_.model, &report);
    const std::size_t nulls = rb.null_count();
    std::size_t filled = 0;
    if (spec_.complete) filled = fuzzy::complete_by_interpolation(rb).filled;
    const double rms = training::model_rms_error(kind, rb, rows());
    summary_["models"][training::model_name(kind)] = {{"cells", rb.cell_count()},
                                                      {"rules_extracted", report.rules_created},
                                                      {"null_after_extraction", nulls},
                                                      {"interpolated", filled},
                                                      {"rms_fit_on_training", rms}};
    return models_.emplace(kind, std::move(rb)).first->second;
  }

  [[nodiscard]] json summary() const {
    json j = summary_;
    j["load_mass_kg"] = plant_.params.load_mass_kg;
    j["references"] = spec_.runs.references.size();
    j["seconds_per_reference"] = spec_.runs.seconds_per_reference;
    j["samples"] = rows_.size();
    j["sets"] = spec_.model.sets;
    return j;
  }

  void save(const std::filesystem::path& dir) const {
    for (const auto& [kind, rb] : models_) {
      const char* file = kind == training::ModelKind::kDirect                    ? "f.ehlc"
                         : kind == training::ModelKind::kInverse                 ? "g.ehlc"
                         : kind == training::ModelKind::kCompensatorWithPressure ? "h-pl.ehlc"
                                                                                 : "h.ehlc";
      fuzzy::save_rule_base(rb, dir / file);
    }
  }

  void describe(std::ostream& out) const {
    out << "training  P regulator, " << spec_.runs.references.size() << " references x "
        << spec_.runs.seconds_per_reference << " s at " << plant_.params.load_mass_kg << " kg: " << rows_.size()
        << " samples\n";
    for (const auto& [kind, rb] : models_) {
      const json& m = summary_["models"][training::model_name(kind)];
      out << "          " << std::left << std::setw(30) << training::model_name(kind) << std::right
          << m["rules_extracted"].get<std::size_t>() << " rules extracted of " << rb.cell_count() << ", "
          << m["interpolated"].get<std::size_t>() << " interpolated\n";
    }
  }

 private:
  TrainingSpec spec_;
  PlantConfig plant_;
  std::vector<training::TraceRow> rows_;
  std::map<training::ModelKind, fuzzy::RuleBase> models_;
  json summary_ = json::object();
};

// Each kind of experiment (experiment.h): reads and checks the whole scenario, then, unless
// o.check_only, runs it into o.out_dir and returns its metrics.
json run_control(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out);
json run_model(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out);
json run_characteristic(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o,
                        std::ostream& out);

}  // namespace ehlc::io::detail
