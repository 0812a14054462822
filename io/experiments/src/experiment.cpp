// The parts every experiment shares (experiments/scenario_parts.h), and run_experiment, which checks a
// scenario's [scenario] and hands it to its kind.
#include "ehlc/io/experiments/experiment.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "ehlc/io/base/plot_script.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/experiments/scenario_parts.h"

namespace ehlc::io {
namespace detail {

// ---------------------------------------------------------------- reading the scenario

PlantSpec read_plant_spec(const ConfigTable& root, const ScenarioMeta& meta, bool load_key, bool drift_key) {
  PlantSpec p;
  std::string params = "lab-rig";
  double load = kNoOverride;
  std::optional<bool> drift;
  std::uint64_t seed = 1;
  if (root.has("plant")) {
    const ConfigTable t = root.table("plant");
    params = t.text_or("params", params);
    if (load_key && t.has("load_mass_kg")) load = t.number("load_mass_kg", 0.0, 10000.0);
    if (drift_key && t.has("drift")) drift = t.boolean_or("drift", false);
    seed = static_cast<std::uint64_t>(t.integer_or("seed", 1, 0, INT64_MAX));
    t.reject_unknown_keys();
  }
  if (params == "lab-rig") {
    p.config = load_plant("");
    p.source = "embedded lab-rig";
  } else {
    const std::filesystem::path path = meta.base_dir / params;
    p.config = load_plant(path.string());
    p.source = path.string();
  }
  if (!std::isnan(load)) p.config.params.load_mass_kg = load;
  if (drift) p.config.drift.enabled = *drift;
  p.config.noise_seed = seed;
  return p;
}

namespace {

// A key of the shape being read: inherited from the base when the base has that shape (a
// [[variant]] changing one key of [control]'s reference), else required.
double shape_number(const ConfigTable& t, bool inherited, const std::string& key, double base, double min, double max) {
  return inherited ? t.number_or(key, base, min, max) : t.number(key, min, max);
}

void read_move(const ConfigTable& t, Reference& r, bool inherited) {
  r.target_m = shape_number(t, inherited, "target_m", r.target_m, 0.0, 10.0);
  r.frequency_hz = t.number_or("frequency_hz", r.frequency_hz, 1e-4, 100.0);
  if (!inherited) r.limits = {};
  if (r.shape == Reference::Shape::kStep) {
    r.limits.velocity_m_s = t.number_or("rate_limit_m_s", r.limits.velocity_m_s, 1e-6, 100.0);
    r.limits.acceleration_m_s2 = 0.0;
    r.limits.jerk_m_s3 = 0.0;
  } else {
    r.limits.velocity_m_s = shape_number(t, inherited, "max_velocity_m_s", r.limits.velocity_m_s, 1e-6, 100.0);
    r.limits.acceleration_m_s2 =
        shape_number(t, inherited, "max_acceleration_m_s2", r.limits.acceleration_m_s2, 1e-6, 1e4);
    r.limits.jerk_m_s3 = r.shape == Reference::Shape::kSCurve
                             ? shape_number(t, inherited, "max_jerk_m_s3", r.limits.jerk_m_s3, 1e-6, 1e6)
                             : 0.0;
  }
  if (!(std::fabs(r.target_m - r.centre_m) >= 1e-4)) {  // the metrics measure errors against the move's length
    throw ConfigError(t.where("target_m") + " = " + fmt(r.target_m) + " is within 0.0001 m of centre_m = " +
                      fmt(r.centre_m) + ", where the move starts: a move of at least 0.0001 m is needed");
  }
  const double move_s = r.move_plan().duration_s();
  if (move_s > 0.5 / r.frequency_hz) {
    throw ConfigError(t.where("frequency_hz") + " = " + fmt(r.frequency_hz) + ": the move takes " + fmt(move_s) +
                      " s within its limits, more than half the cycle (" + fmt(0.5 / r.frequency_hz) +
                      " s: out in the first half, back in the second)");
  }
}

void read_multi_sine(const ConfigTable& t, Reference& r, bool inherited) {
  if (inherited && !t.has("amplitudes_m") && !t.has("frequencies_hz")) return;
  const std::vector<double> amplitudes = t.numbers("amplitudes_m", 1e-4, 10.0);
  const std::vector<double> frequencies = t.numbers("frequencies_hz", 1e-4, 100.0);
  if (amplitudes.size() > Reference::kMaxSines) {  // (numbers() refuses an empty array)
    throw ConfigError(t.where("amplitudes_m") + " holds " + std::to_string(amplitudes.size()) + " sines; at most " +
                      std::to_string(Reference::kMaxSines) + " are allowed");
  }
  if (frequencies.size() != amplitudes.size()) {
    throw ConfigError(t.where("frequencies_hz") + " holds " + std::to_string(frequencies.size()) +
                      " frequencies for the " + std::to_string(amplitudes.size()) + " amplitudes of amplitudes_m");
  }
  r.sines = amplitudes.size();
  r.amplitudes_m = {};
  r.frequencies_hz = {};
  std::copy(amplitudes.begin(), amplitudes.end(), r.amplitudes_m.begin());
  std::copy(frequencies.begin(), frequencies.end(), r.frequencies_hz.begin());
}

void read_chirp(const ConfigTable& t, Reference& r, bool inherited) {
  r.amplitude_m = t.number_or("amplitude_m", r.amplitude_m, 1e-4, 10.0);
  r.frequency_hz = shape_number(t, inherited, "start_frequency_hz", r.frequency_hz, 1e-4, 100.0);
  r.end_frequency_hz = shape_number(t, inherited, "end_frequency_hz", r.end_frequency_hz, 1e-4, 100.0);
  r.sweep_s = shape_number(t, inherited, "sweep_s", r.sweep_s, 0.01, 1e6);
}

// A profile keeps its base's points unless the table names a file.
void read_profile(const ConfigTable& t, Reference& r, bool inherited, ProfileSource* source) {
  if (source == nullptr) throw ConfigError(t.where("shape") + ": a profile reference is not allowed here");
  if (!inherited || t.has("file") || source->table == nullptr) {
    if (!t.has("file")) throw ConfigError(t.where("file") + " is missing");
    source->file = t.text_or("file", "");
    const std::filesystem::path path = source->base_dir / source->file;
    source->table = load_profile_csv(path, t.where("file"));
  }
  r.profile = source->table.get();
  r.repeat = t.boolean_or("repeat", inherited && r.repeat);
  const control::ProfileTable& p = *r.profile;
  const std::size_t last = p.points - 1;
  // Repeated, its end runs into its start: a jump there would be a step each cycle.
  if (r.repeat && (std::fabs(p.y_m[last] - p.y_m[0]) > 1e-6 || std::fabs(p.v_m_s[last] - p.v_m_s[0]) > 1e-6)) {
    throw ConfigError(t.where("repeat") + " = true needs the profile to end as it starts: " + source->file +
                      " starts at " + fmt(p.y_m[0]) + " m" + (p.has_velocity ? ", " + fmt(p.v_m_s[0]) + " m/s" : "") +
                      " and ends at " + fmt(p.y_m[last]) + " m" +
                      (p.has_velocity ? ", " + fmt(p.v_m_s[last]) + " m/s" : ""));
  }
}

[[noreturn]] void refuse_field(const std::string& at, const std::string& text) {
  throw ConfigError(at + "'" + text + "' is not a finite number");
}

// One row's numbers; FILE:LINE: in every error.
std::vector<double> parse_row(const std::string& line, const std::string& at) {
  std::vector<double> values;
  std::istringstream fields(line);
  for (std::string field; std::getline(fields, field, ',');) {
    const std::size_t first = field.find_first_not_of(" \t\r");
    const std::size_t last = field.find_last_not_of(" \t\r");
    const std::string text = first == std::string::npos ? "" : field.substr(first, last - first + 1);
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
      refuse_field(at, text);
    }
    values.push_back(v);
  }
  return values;
}

// Checks a row against the rows before it and stores it.
void add_row(control::ProfileTable& p, const std::vector<double>& row, std::size_t columns, const std::string& at) {
  if (row.size() != columns) {
    throw ConfigError(at + std::to_string(row.size()) + " columns, where the first row has " + std::to_string(columns));
  }
  if (p.points == control::ProfileTable::kMaxPoints) {
    throw ConfigError(at + "more than " + std::to_string(control::ProfileTable::kMaxPoints) + " rows");
  }
  if (p.points == 0 && row[0] < 0.0) throw ConfigError(at + "time " + fmt(row[0]) + " s is negative");
  if (p.points > 0 && !(row[0] > p.t_s[p.points - 1])) {
    throw ConfigError(at + "time " + fmt(row[0]) + " s is not after the row before's " + fmt(p.t_s[p.points - 1]));
  }
  p.t_s[p.points] = row[0];
  p.y_m[p.points] = row[1];
  p.v_m_s[p.points] = columns == 3 ? row[2] : 0.0;
  ++p.points;
}

}  // namespace

std::shared_ptr<const control::ProfileTable> load_profile_csv(const std::filesystem::path& path,
                                                              const std::string& what) {
  const std::string text = read_text_file(path, what, std::size_t{16} << 20);
  auto p = std::make_shared<control::ProfileTable>();
  std::istringstream in(text);
  std::size_t columns = 0;
  std::size_t number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    const std::size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    const bool header = columns == 0 && p->points == 0 && (std::isalpha(static_cast<unsigned char>(line[start])) != 0);
    if (header) continue;
    const std::string at = path.string() + ":" + std::to_string(number) + ": ";
    const std::vector<double> row = parse_row(line, at);
    if (columns == 0) {
      if (row.size() != 2 && row.size() != 3) {
        throw ConfigError(at + std::to_string(row.size()) + " columns; a row is t_s, y_m[, v_m_s]");
      }
      columns = row.size();
      p->has_velocity = columns == 3;
    }
    add_row(*p, row, columns, at);
  }
  if (p->points < 2)
    throw ConfigError(path.string() + ": " + std::to_string(p->points) + " rows; at least 2 are needed");
  return p;
}

Reference read_reference(const ConfigTable& t, Reference base, ReferenceKinds kinds, ProfileSource* profile) {
  const Reference::Shape shape = kinds == ReferenceKinds::kWaves ? t.choice_or("shape", base.shape, kWaveShapeNames)
                                                                 : t.choice_or("shape", base.shape, kShapeNames);
  const bool inherited = shape == base.shape;
  base.shape = shape;
  base.centre_m = t.number_or("centre_m", base.centre_m, 0.0, 10.0);
  if (base.is_move()) {
    read_move(t, base, inherited);
  } else if (shape == Reference::Shape::kMultiSine) {
    read_multi_sine(t, base, inherited);
  } else if (shape == Reference::Shape::kChirp) {
    read_chirp(t, base, inherited);
  } else if (shape == Reference::Shape::kProfile) {
    read_profile(t, base, inherited, profile);
  } else {
    base.amplitude_m = t.number_or("amplitude_m", base.amplitude_m, 1e-4, 10.0);
    base.frequency_hz = t.number_or("frequency_hz", base.frequency_hz, 1e-4, 100.0);
  }
  t.reject_unknown_keys();
  return base;
}

TrainingSpec read_training(const ConfigTable& root) {
  TrainingSpec s;
  if (!root.has("training")) return s;
  const ConfigTable t = root.table("training");
  s.present = true;
  if (t.has("load_mass_kg")) s.load_mass_kg = t.number("load_mass_kg", 0.0, 10000.0);
  const std::vector<Reference::Shape> shapes = t.choices("shapes", kWaveShapeNames);
  const auto amplitudes = t.numbers("amplitudes_m", 1e-4, 1.0);
  const auto frequencies = t.numbers("frequencies_hz", 1e-3, 10.0);
  const double centre = t.number_or("centre_m", 0.125, 0.0, 10.0);
  const std::size_t count = shapes.size() * amplitudes.size() * frequencies.size();
  if (count > kMaxTrainingReferences) {
    throw ConfigError(t.where("shapes") + " x amplitudes_m x frequencies_hz = " + std::to_string(shapes.size()) +
                      " x " + std::to_string(amplitudes.size()) + " x " + std::to_string(frequencies.size()) + " = " +
                      std::to_string(count) + " references; at most " + std::to_string(kMaxTrainingReferences) +
                      " are allowed");
  }
  for (const Reference::Shape shape : shapes) {
    for (const double a : amplitudes) {
      for (const double f : frequencies) s.runs.references.push_back({shape, centre, a, f});
    }
  }
  s.runs.seconds_per_reference = t.number("seconds", 0.1, 1e5);
  s.model.sets = static_cast<std::size_t>(t.integer_or("sets", 15, 3, 63));
  s.model.dense_speeds_near_zero =
      t.choice_or("speed_sets", SpeedSets::kDenseNearZero, kSpeedSetsNames) == SpeedSets::kDenseNearZero;
  s.complete = t.boolean_or("complete", true);
  s.kp_given = t.has("kp_rad_s_per_m");
  s.runs.regulator.gain_rad_s_per_m = t.number_or("kp_rad_s_per_m", s.runs.regulator.gain_rad_s_per_m, 1.0, 1e7);
  t.reject_unknown_keys();
  return s;
}

double check_training_as_run(const TrainingSpec& training, const PlantConfig& rig, double time_scale,
                             const std::string& source) {
  if (!training.present) return 0.0;
  plant::ActuatorParams params = rig.params;
  if (!std::isnan(training.load_mass_kg)) params.load_mass_kg = training.load_mass_kg;
  PlantConfig undrifted = rig;
  undrifted.drift.enabled = false;  // the training stage runs without the drift (training::record_training)
  check_plant_as_run(params, undrifted, source + ": [training] ");
  for (const Reference& r : training.runs.references) check_reference_in_stroke(r, params, source + ": [training] ");
  // The record: one row per period of every reference (training::record_training).
  const double rows = static_cast<double>(training.runs.references.size()) *
                      std::ceil(training.runs.seconds_per_reference * time_scale / training.runs.period_s);
  return rows * static_cast<double>(sizeof(training::TraceRow));
}

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void write_json(const std::filesystem::path& path, const json& j) {
  write_text_file_atomically(path, j.dump(2) + "\n");
}

// Draws a figure from its spec (io/plots/experiment_figure.py).
void plot(const ExperimentOptions& o, const std::filesystem::path& spec) {
  if (!o.plots) return;
  run_plot_script(o.plot_dir / "experiment_figure.py", spec);
}

json series(const std::string& column, const std::string& label, double scale, const char* style) {
  return {{"column", column}, {"label", label}, {"scale", scale}, {"style", style}};
}

void describe_scenario(json& j, const ScenarioMeta& meta, double time_scale) {
  j["scenario"] = meta.name;
  j["kind"] = name_of(kScenarioKindNames, meta.kind);
  j["figures"] = meta.figures;
  j["title"] = meta.title;
  j["paper"] = meta.paper;
  j["note"] = meta.note;
  j["reported"] = json::array();
  for (const Reported& r : meta.reported) {
    j["reported"].push_back({{"figure", r.figure},
                             {"says", r.says},
                             {"envelope_percent", r.envelope_percent ? json(*r.envelope_percent) : nullptr}});
  }
  j["seed"] = meta.seed;
  j["show_periods"] = meta.show_periods;
  j["time_scale"] = time_scale;
}

}  // namespace detail

DdsPlacement read_dds_placement(const ConfigTable& root) {
  DdsPlacement p;
  if (!root.has("dds")) return p;
  const ConfigTable t = root.table("dds");
  if (t.has("domain")) p.domain = static_cast<int>(t.integer("domain", 0, 232));
  if (t.has("actuator")) p.actuator = static_cast<int>(t.integer("actuator", 0, 65535));
  t.reject_unknown_keys();
  return p;
}

ScenarioMeta read_meta(const ConfigTable& root, std::filesystem::path base_dir) {
  const ConfigTable t = root.table("scenario");
  ScenarioMeta m;
  m.name = t.name("name");
  m.kind = t.choice("kind", kScenarioKindNames);
  m.figures = t.text_or("figures", "");
  m.title = t.text_or("title", m.name);
  m.paper = t.text_or("paper", "");
  m.note = t.text_or("note", "");
  m.show_periods = t.boolean_or("show_periods", false);
  m.seed = static_cast<std::uint64_t>(t.integer_or("seed", 1, 0, INT64_MAX));
  for (const ConfigTable& r : t.tables("reported")) {
    Reported rep{r.text_or("figure", ""), r.text_or("says", ""), std::nullopt};
    if (rep.figure.empty() || rep.says.empty()) {
      throw ConfigError(t.where("reported") + ": each entry needs a figure and what the paper says of it");
    }
    if (r.has("envelope_percent")) rep.envelope_percent = r.number("envelope_percent", 0.0, 1000.0);
    r.reject_unknown_keys();
    m.reported.push_back(std::move(rep));
  }
  t.reject_unknown_keys();
  m.base_dir = std::move(base_dir);
  return m;
}

nlohmann::json run_experiment(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o,
                              std::ostream& out) {
  if (!(o.time_scale > 0.0 && o.time_scale <= 1.0)) throw ConfigError("the time scale must be in (0, 1]");
  (void)root.table("scenario");  // read by read_meta, perhaps through another view of the file
  nlohmann::json j;
  switch (meta.kind) {
    case ScenarioKind::kControl: j = detail::run_control(root, meta, o, out); break;
    case ScenarioKind::kModel: j = detail::run_model(root, meta, o, out); break;
    case ScenarioKind::kCharacteristic: j = detail::run_characteristic(root, meta, o, out); break;
    case ScenarioKind::kStability: j = detail::run_stability(root, meta, o, out); break;
    case ScenarioKind::kEngineDemo:
      throw ConfigError(root.source() + ": kind '" + name_of(kScenarioKindNames, meta.kind) + "' is not an experiment");
  }
  detail::describe_scenario(j, meta, o.time_scale);
  if (!o.check_only) detail::write_json(o.out_dir / "metrics.json", j);
  return j;
}

std::string training_key(const toml::table& doc, double time_scale) {
  std::ostringstream key;
  key << time_scale << "\n";
  for (const char* part : {"plant", "training"}) {
    if (const toml::table* t = doc[part].as_table()) key << "[" << part << "]\n" << *t << "\n";
  }
  return key.str();
}

}  // namespace ehlc::io
