// Internal to the experiments (experiment*.cpp, experiments/src/control_plan.cpp): the parts every kind of
// scenario shares, reading [plant], [training] and references, the training stage, figures and
// JSON output, and the entry point of each kind.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "ehlc/control/reference.h"
#include "ehlc/fuzzy/completion.h"
#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/base/config.h"
#include "ehlc/io/experiments/experiment.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/plant/dead_zone.h"
#include "ehlc/training/closed_loop.h"
#include "ehlc/training/training.h"

namespace ehlc::io {

using TrainingRecord = std::shared_ptr<const std::vector<training::TraceRow>>;

/// Training records shared by experiments whose [plant] and [training] are the same (a stability
/// scenario's cases, a sweep's points: experiment.h), keyed by ExperimentOptions::training_key
/// and the K_p. Experiments on threads of their own may share one: a record is made once, by
/// the first that needs it, while the others that need it wait.
struct TrainingRecordCache {
  std::mutex m;
  std::map<std::pair<std::string, double>, TrainingRecord> records;
};

/// The key of a scenario's training record: its [plant] and [training] as run, and the time
/// scale (what the record is made of).
std::string training_key(const toml::table& doc, double time_scale);

}  // namespace ehlc::io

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

/// Which references a table may hold: every kind (a control run's), or the paper's waves
/// (a model experiment's test run, which measures against the amplitude of a periodic wave).
enum class ReferenceKinds : std::uint8_t { kAll, kWaves };

/// Where a profile reference's file is read from and who owns its points: in, the base's (a
/// variant keeps [control]'s profile unless it names another file); out, the reference's.
struct ProfileSource {
  std::filesystem::path base_dir;  ///< a relative `file` is relative to the scenario's folder
  std::shared_ptr<const control::ProfileTable> table;
  std::string file;
};

/// A reference table over `base`: `{ shape, centre_m, ... }` with the keys of its shape
/// (docs/scenarios.md, References). A key of the shape that `base` does not have is required;
/// a move that does not fit in half its cycle is refused. A profile needs `profile`.
Reference read_reference(const ConfigTable& t, Reference base, ReferenceKinds kinds = ReferenceKinds::kAll,
                         ProfileSource* profile = nullptr);

/// The points of a profile reference from a CSV file: rows `t_s, y_m[, v_m_s]` (an optional
/// header row, `#` comments), times strictly increasing from t >= 0, 2 to
/// ProfileTable::kMaxPoints rows, every row with as many columns as the first. Throws
/// ConfigError "FILE:LINE: ..." naming the row; `what` names the key that gave the file.
std::shared_ptr<const control::ProfileTable> load_profile_csv(const std::filesystem::path& path,
                                                              const std::string& what);

/// How a model is built beyond its kind: the speed inputs' partition, whether null rules are
/// filled by interpolation afterwards, and the K_p of the training stage's P regulator that
/// made the record it is extracted from.
struct ModelBuild {
  bool dense_speeds = true;
  bool interpolate = true;
  double training_kp_rad_s_per_m = control::PRegulator{}.gain_rad_s_per_m;
  friend auto operator<=>(const ModelBuild&, const ModelBuild&) = default;
};

struct TrainingSpec {
  bool present = false;
  double load_mass_kg = kNoOverride;
  training::TrainingSpec runs;
  training::ModelOptions model;
  bool complete = true;
  /// [training]'s kp_rad_s_per_m: every run's model is trained at it. Unset: each run's model
  /// is trained at the run's own K_p (one value for both), runs.regulator's K_p the nominal.
  bool kp_given = false;

  /// [training]'s own choice (speed_sets, complete, kp_rad_s_per_m).
  [[nodiscard]] ModelBuild build() const noexcept {
    return {model.dense_speeds_near_zero, complete, runs.regulator.gain_rad_s_per_m};
  }
};

/// [training], if there is one.
TrainingSpec read_training(const ConfigTable& root);

/// The most references a training stage may hold (shapes x amplitudes x frequencies; the
/// shipped scenarios hold 18).
inline constexpr std::size_t kMaxTrainingReferences = 1000;

/// The training stage as it will run (the time scale, its load) checked against the rig: the
/// simulator's checks with its load, each reference within the stroke, its record's memory.
/// Returns the bytes of the training record.
double check_training_as_run(const TrainingSpec& training, const PlantConfig& rig, double time_scale,
                             const std::string& source);

std::string fmt(double v);
/// Writes `j` to `path` (to a temporary, then renamed: never half-written).
void write_json(const std::filesystem::path& path, const json& j);
/// What a scenario's metrics.json says of the scenario itself: [scenario] and the time scale.
void describe_scenario(json& j, const ScenarioMeta& meta, double time_scale);
/// Draws a figure from its spec with io/plots/experiment_figure.py (unless plots are off).
void plot(const ExperimentOptions& o, const std::filesystem::path& spec);
/// One series of a figure spec.
json series(const std::string& column, const std::string& label, double scale = 1.0, const char* style = "solid");

/// The training stage of a scenario: the record is made once per K_p (or taken from `cache`
/// under `key`, where given), each model extracted once.
class Training {
 public:
  Training(const TrainingSpec& spec, const PlantConfig& plant, double time_scale, TrainingRecordCache* cache = nullptr,
           std::string key = {})
      : spec_(spec), plant_(plant), cache_(cache), key_(std::move(key)) {
    spec_.runs.seconds_per_reference *= time_scale;
    spec_.runs.seed = plant.noise_seed;
    if (!std::isnan(spec.load_mass_kg)) plant_.params.load_mass_kg = spec.load_mass_kg;
  }

  [[nodiscard]] bool present() const noexcept { return spec_.present; }
  [[nodiscard]] const plant::ActuatorParams& params() const noexcept { return plant_.params; }

  /// The training record at the K_p of `build`, made once per K_p.
  const std::vector<training::TraceRow>& rows(const ModelBuild& build) {
    const double kp = build.training_kp_rad_s_per_m;
    TrainingRecord& rows = rows_[kp];
    if (rows) return *rows;
    if (cache_ != nullptr) {
      const std::lock_guard<std::mutex> lock(cache_->m);
      TrainingRecord& cached = cache_->records[{key_, kp}];
      if (!cached) cached = record(kp);
      rows = cached;
    } else {
      rows = record(kp);
    }
    return *rows;
  }

  /// The model extracted from the training record as [training] says.
  const fuzzy::RuleBase& model(training::ModelKind kind) { return model(kind, spec_.build()); }

  /// The model extracted from the training record, with the speed sets and interpolation of
  /// `build`; each (kind, build) is extracted once.
  const fuzzy::RuleBase& model(training::ModelKind kind, const ModelBuild& build) {
    const Key key{kind, build};
    auto it = models_.find(key);
    if (it != models_.end()) return it->second;
    training::ModelOptions options = spec_.model;
    options.dense_speeds_near_zero = build.dense_speeds;
    fuzzy::ExtractionReport report;
    const std::vector<training::TraceRow>& record = rows(build);
    fuzzy::RuleBase rb = training::extract_model(kind, record, options, &report);
    const std::size_t nulls = rb.null_count();
    std::size_t filled = 0;
    if (build.interpolate) filled = fuzzy::complete_by_interpolation(rb).filled;
    const double rms = training::model_rms_error(kind, rb, record);
    summary_["models"][name(key)] = {{"cells", rb.cell_count()},
                                     {"rules_extracted", report.rules_created},
                                     {"null_after_extraction", nulls},
                                     {"interpolated", filled},
                                     {"speed_sets", build.dense_speeds ? "dense-near-zero" : "uniform"},
                                     {"training_kp_rad_s_per_m", build.training_kp_rad_s_per_m},
                                     {"rms_fit_on_training", rms}};
    return models_.emplace(key, std::move(rb)).first->second;
  }

  [[nodiscard]] json summary() const {
    json j = summary_;
    j["load_mass_kg"] = plant_.params.load_mass_kg;
    j["references"] = spec_.runs.references.size();
    j["seconds_per_reference"] = spec_.runs.seconds_per_reference;
    j["samples"] = samples();
    j["kp_rad_s_per_m"] = spec_.runs.regulator.gain_rad_s_per_m;
    j["sets"] = spec_.model.sets;
    return j;
  }

  void save(const std::filesystem::path& dir) const {
    for (const auto& [key, rb] : models_) fuzzy::save_rule_base(rb, dir / file_name(key));
  }

  void describe(std::ostream& out) const {
    out << "training  P regulator, " << spec_.runs.references.size() << " references x "
        << spec_.runs.seconds_per_reference << " s at " << plant_.params.load_mass_kg << " kg: " << samples()
        << " samples" << other_gains() << "\n";
    for (const auto& [key, rb] : models_) {
      const json& m = summary_["models"][name(key)];
      out << "          " << std::left << std::setw(30) << training::model_name(key.kind) << std::right
          << m["rules_extracted"].get<std::size_t>() << " rules extracted of " << rb.cell_count() << ", "
          << m["interpolated"].get<std::size_t>() << " interpolated"
          << (key.build.dense_speeds ? "" : ", uniform speed sets") << "\n";
    }
  }

 private:
  struct Key {
    training::ModelKind kind;
    ModelBuild build;
    friend auto operator<=>(const Key&, const Key&) = default;
  };

  [[nodiscard]] TrainingRecord record(double kp) const {
    training::TrainingSpec runs = spec_.runs;
    runs.regulator.gain_rad_s_per_m = kp;
    return std::make_shared<const std::vector<training::TraceRow>>(
        training::record_training(plant_.params, plant_.noise, runs));
  }

  // One record's samples (every K_p's record has as many).
  [[nodiscard]] std::size_t samples() const noexcept { return rows_.empty() ? 0 : rows_.begin()->second->size(); }

  // ", K_p 5000 rad/s per m, and again at K_p 20000" where a run's model was trained at another
  // K_p than [training]'s or that is not the default; nothing otherwise.
  [[nodiscard]] std::string other_gains() const {
    std::string s;
    for (const auto& [kp, rows] : rows_) {
      if (kp != spec_.runs.regulator.gain_rad_s_per_m) s += (s.empty() ? "" : ", ") + fmt(kp);
    }
    const double nominal = spec_.runs.regulator.gain_rad_s_per_m;
    if (s.empty() && nominal == control::PRegulator{}.gain_rad_s_per_m) return "";
    return ", K_p " + fmt(nominal) + " rad/s per m" + (s.empty() ? "" : ", and again at K_p " + s);
  }

  // The [training] build keeps the model's plain name and file; another adds what differs.
  [[nodiscard]] std::string suffix(const ModelBuild& b) const {
    const ModelBuild nominal = spec_.build();
    std::string s;
    if (b.dense_speeds != nominal.dense_speeds || b.interpolate != nominal.interpolate) {
      s = std::string(b.dense_speeds ? "-dense" : "-uniform") + (b.interpolate ? "-interpolated" : "-raw");
    }
    if (b.training_kp_rad_s_per_m != nominal.training_kp_rad_s_per_m) s += "-kp" + fmt(b.training_kp_rad_s_per_m);
    return s;
  }
  [[nodiscard]] std::string name(const Key& k) const { return training::model_name(k.kind) + suffix(k.build); }
  [[nodiscard]] std::string file_name(const Key& k) const {
    const char* base = k.kind == training::ModelKind::kDirect                    ? "f"
                       : k.kind == training::ModelKind::kInverse                 ? "g"
                       : k.kind == training::ModelKind::kCompensatorWithPressure ? "h-pl"
                                                                                 : "h";
    return base + suffix(k.build) + ".ehlc";
  }

  TrainingSpec spec_;
  PlantConfig plant_;
  TrainingRecordCache* cache_;
  std::string key_;
  std::map<double, TrainingRecord> rows_;  ///< the training record per K_p
  std::map<Key, fuzzy::RuleBase> models_;
  json summary_ = json::object();
};

// Each kind of experiment (experiment.h): reads and checks the whole scenario, then, unless
// o.check_only, runs it into o.out_dir and returns its metrics.
json run_control(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out);
json run_model(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out);
json run_characteristic(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o,
                        std::ostream& out);
json run_stability(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out);

}  // namespace ehlc::io::detail
