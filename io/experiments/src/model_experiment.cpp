// kind = "model": the fuzzy models offline on recorded P-regulated runs, one experiment per
// scenario ([experiment] name): the model update after a load change (Figs. 7-8), the inverse
// model (Fig. 10), and simulated direct compensation (Figs. 12-14).
#include <algorithm>
#include <array>
#include <sstream>

#include "ehlc/fuzzy/online_learner.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/files/memory_budget.h"

namespace ehlc::io::detail {
namespace {

struct ModelExperiment {
  ModelExperimentKind kind = ModelExperimentKind::kLoadUpdate;
  Reference reference;
  double seconds = 60.0;
  double load_mass_kg = kNoOverride;
  double update_seconds = 10.0;
  double forgetting = 0.95;
  fuzzy::Assignment assignment = fuzzy::Assignment::kWinner;
  training::ModelKind model = training::ModelKind::kCompensator;
  /// "paper": uniform speed sets, no offline interpolation, and the load update by Wang's
  /// table look-up (each example replaces its winner cell's rule) instead of a recency mean.
  Profile profile = Profile::kProject;
};

ModelExperiment read_experiment(const ConfigTable& root, double time_scale) {
  const ConfigTable t = root.table("experiment");
  ModelExperiment e;
  e.kind = t.choice("name", kModelExperimentNames);
  if (t.has("reference")) e.reference = read_reference(t.table("reference"), e.reference, ReferenceKinds::kWaves);
  e.seconds = t.number_or("seconds", e.seconds, 0.1, 1e5) * time_scale;
  e.profile = t.choice_or("profile", e.profile, kProfileNames);
  if (e.kind == ModelExperimentKind::kLoadUpdate) {
    e.load_mass_kg = t.number("load_mass_kg", 0.0, 10000.0);
    e.update_seconds = t.number_or("update_seconds", e.update_seconds, 0.1, 1e5) * time_scale;
    e.forgetting = t.number_or("forgetting", e.forgetting, 1e-6, 1.0);
    e.model = t.choice_or("model", e.model, kUpdatedModelNames);
    e.assignment = t.choice_or("assignment", e.assignment, kAssignmentNames);
  }
  t.reject_unknown_keys();
  return e;
}

// A model's conclusion at a row, NaN where it concludes nothing.
double infer_at(const fuzzy::RuleBase& rb, std::array<double, 4> x, std::size_t n) {
  const fuzzy::Inference inf = rb.infer(std::span<const double>(x.data(), n));
  return inf.defined ? inf.value : std::numeric_limits<double>::quiet_NaN();
}

// The model `kind` at a recorded row, NaN where it concludes nothing.
double infer_row(const fuzzy::RuleBase& rb, training::ModelKind kind, const training::TraceRow& r) {
  std::array<double, 4> x{};
  const std::size_t n = training::model_inputs(kind, r, x);
  return infer_at(rb, x, n);
}

struct Rms {
  double sum = 0.0;
  std::size_t n = 0;
  void add(double e) {
    if (std::isnan(e)) return;
    sum += e * e;
    ++n;
  }
  [[nodiscard]] double percent(double amplitude) const {
    return n > 0 ? 100.0 * std::sqrt(sum / static_cast<double>(n)) / amplitude
                 : std::numeric_limits<double>::quiet_NaN();
  }
};

// What every experiment works on: the training stage, and a P-regulated test run it was not
// trained on. Each experiment writes its columns to `csv` and its figures into `fig`.
struct ModelBench {
  const ModelExperiment& e;
  const TrainingSpec& training;
  const PlantConfig& rig;
  Training& stage;
  plant::ActuatorParams test_params;
  std::vector<training::TraceRow> test;
  std::ostream& csv;
  json& result;
  json& fig;
};

// ---------------------------------------------------------------- Figs. 7-8: load update

// The trained model after learning from `update_seconds` of each training reference at the
// test load.
fuzzy::RuleBase updated_model(const ModelBench& b, std::size_t& samples) {
  training::TrainingSpec update_runs;
  update_runs.references = b.training.runs.references;
  update_runs.seconds_per_reference = b.e.update_seconds;
  update_runs.seed = b.rig.noise_seed;
  const std::vector<training::TraceRow> examples = training::record_training(b.test_params, b.rig.noise, update_runs);
  fuzzy::RuleBase updated = b.stage.model(b.e.model);
  const fuzzy::OnlineLearner learner({b.e.forgetting, b.e.assignment, 0.0});
  std::array<double, 4> x{};
  for (const training::TraceRow& r : examples) {
    const std::size_t n = training::model_inputs(b.e.model, r, x);
    const std::span<const double> in(x.data(), n);
    if (b.e.profile == Profile::kPaper) {
      (void)fuzzy::table_lookup_update(updated, in, training::model_target(b.e.model, r),
                                       fuzzy::ConflictRule::kReplace);
    } else {
      (void)learner.update(updated, in, training::model_target(b.e.model, r));
    }
  }
  samples = examples.size();
  return updated;
}

// Half the range of the model's target on the test run: the errors' normalisation.
double half_range(const ModelBench& b) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const training::TraceRow& r : b.test) {
    lo = std::min(lo, training::model_target(b.e.model, r));
    hi = std::max(hi, training::model_target(b.e.model, r));
  }
  return std::max(1e-12, 0.5 * (hi - lo));
}

// For scale: the trained model on the same reference at the load it was trained at.
Rms error_at_training_load(const ModelBench& b) {
  const fuzzy::RuleBase& trained = b.stage.model(b.e.model);
  plant::Actuator same(b.stage.params(), plant::ActuatorDrift{}, b.rig.noise, b.rig.noise_seed);
  Rms rms;
  for (const training::TraceRow& r : training::run_p_sine(same, control::PRegulator{}, b.e.reference, b.e.seconds)) {
    rms.add(training::model_target(b.e.model, r) - infer_row(trained, b.e.model, r));
  }
  return rms;
}

void load_update_figure(const ModelBench& b, bool position, const std::string& u) {
  const double scale = position ? 1000.0 : 1.0;
  b.fig["title"] = std::string("Figs. 7-8: ") + training::model_name(b.e.model) + " trained at " +
                   std::to_string(std::lround(b.stage.params().load_mass_kg)) + " kg, tested at " +
                   std::to_string(std::lround(b.test_params.load_mass_kg)) + " kg, before and after the update";
  const std::string ylabel = position ? "position [mm]" : "pump speed [rad/s]";
  const std::string elabel = position ? "model error [mm]" : "model error [rad/s]";
  b.fig["panels"] = {{{"ylabel", ylabel},
                      {"series",
                       {series("target" + u, "measured", scale), series("before" + u, "model before", scale, "dashed"),
                        series("after" + u, "model after", scale, "dotted")}}},
                     {{"ylabel", elabel},
                      {"series",
                       {series("e_before" + u, "before the update (Fig. 7)", scale),
                        series("e_after" + u, "after (Fig. 8)", scale)}}}};
}

// A model trained at one load meets the actuator with another, then learns from a few examples
// with the new load. Errors in % of the target's half range on the test run.
void run_load_update(ModelBench& b, std::ostream& out) {
  const training::ModelKind kind = b.e.model;
  const fuzzy::RuleBase& trained = b.stage.model(kind);
  std::size_t samples = 0;
  const fuzzy::RuleBase updated = updated_model(b, samples);
  const double range = half_range(b);
  const bool position = kind == training::ModelKind::kDirect;
  const std::string u = position ? "_m" : "_rad_s";
  b.csv << "t_s,target" << u << ",before" << u << ",after" << u << ",e_before" << u << ",e_after" << u << "\n";
  Rms before;
  Rms after;
  for (const training::TraceRow& r : b.test) {
    const double target = training::model_target(kind, r);
    const double yb = infer_row(trained, kind, r);
    const double ya = infer_row(updated, kind, r);
    before.add(target - yb);
    after.add(target - ya);
    b.csv << r.t_s << ',' << target << ',' << yb << ',' << ya << ',' << target - yb << ',' << target - ya << '\n';
  }
  const Rms at_training_load = error_at_training_load(b);
  b.result["rms_error_at_training_load_percent"] = at_training_load.percent(range);
  b.result["model"] = training::model_name(kind);
  b.result["normalised_by"] = range;
  b.result["rms_error_before_update_percent"] = before.percent(range);
  b.result["rms_error_after_update_percent"] = after.percent(range);
  b.result["model_error_percent"] = after.percent(range);
  b.result["update_samples"] = samples;
  b.result["test_load_mass_kg"] = b.test_params.load_mass_kg;
  load_update_figure(b, position, u);
  out << "model     " << training::model_name(kind) << " trained at " << b.stage.params().load_mass_kg
      << " kg, tested at " << b.test_params.load_mass_kg << " kg: error " << before.percent(range)
      << " % RMS of the half range before, " << after.percent(range) << " % after learning " << samples
      << " loaded samples (at " << b.stage.params().load_mass_kg << " kg it errs " << at_training_load.percent(range)
      << " %)\n";
}

// ---------------------------------------------------------------- Fig. 10: the inverse model

// The inverse model y*_ref = g*(y, omega, v) on a run it was not trained on, worst where the
// pump sits in its dead-zone.
void run_inverse(ModelBench& b, std::ostream& out) {
  const fuzzy::RuleBase& g = b.stage.model(training::ModelKind::kInverse);
  const plant::DeadZone dz = plant::measure_dead_zone(b.test_params);
  const double amp = b.e.reference.amplitude_m;
  b.csv << "t_s,y_ref_m,y_ref_star_m,e_m,omega_rad_s,in_dead_zone\n";
  Rms all;
  Rms inside;
  Rms outside;
  for (const training::TraceRow& r : b.test) {
    const double y = infer_row(g, training::ModelKind::kInverse, r);
    const bool in_dz = dz.contains(r.omega_rad_s);
    all.add(r.y_ref_m - y);
    (in_dz ? inside : outside).add(r.y_ref_m - y);
    b.csv << r.t_s << ',' << r.y_ref_m << ',' << y << ',' << r.y_ref_m - y << ',' << r.omega_rad_s << ','
          << (in_dz ? 1 : 0) << '\n';
  }
  b.result["rms_error_percent"] = all.percent(amp);
  b.result["model_error_percent"] = all.percent(amp);
  b.result["rms_error_in_dead_zone_percent"] = inside.percent(amp);
  b.result["rms_error_outside_dead_zone_percent"] = outside.percent(amp);
  b.result["dead_zone_fraction"] = static_cast<double>(inside.n) / static_cast<double>(std::max<std::size_t>(1, all.n));
  b.fig["title"] = "Fig. 10: the inverse model y*_ref = g*(y, omega, v) against the reference";
  b.fig["panels"] = {
      {{"ylabel", "position [mm]"},
       {"series", {series("y_ref_m", "y_ref", 1000.0), series("y_ref_star_m", "y*_ref = g*", 1000.0, "dashed")}}},
      {{"ylabel", "error y_ref - y*_ref [mm]"},
       {"series", {series("e_m", "error", 1000.0)}},
       {"shade", {{"column", "in_dead_zone"}, {"label", "pump in the dead-zone"}}}}};
  out << "model     g*(y, omega, v) -> y_ref on a new run: error " << all.percent(amp) << " % RMS of the amplitude; "
      << inside.percent(amp) << " % while the pump is in the dead-zone, " << outside.percent(amp) << " % outside\n";
}

// ---------------------------------------------------------------- Figs. 12-14: simulated direct compensation

void simulated_direct_figure(const ModelBench& b) {
  b.fig["title"] = "Figs. 12-14: simulated direct compensation, g* in series with f*";
  b.fig["panels"] = {{{"ylabel", "position [mm]"},
                      {"series",
                       {series("y_ref_m", "y_ref", 1000.0, "dashed"), series("y_star_m", "y* = f*(y_ref)", 1000.0),
                        series("y_star_comp_m", "y* = f*(g*(y_ref))", 1000.0)}}},
                     {{"ylabel", "error [mm]"},
                      {"series",
                       {series("e_model_m", "before compensation (Fig. 12)", 1000.0),
                        series("e_compensated_m", "after (Fig. 14)", 1000.0)}}}};
}

// The inverse model in series with the direct model, no actuator: how much of the actuator's
// error the inverse would take away.
void run_simulated_direct(ModelBench& b, std::ostream& out) {
  const fuzzy::RuleBase& f = b.stage.model(training::ModelKind::kDirect);
  const fuzzy::RuleBase& g = b.stage.model(training::ModelKind::kInverse);
  const double amp = b.e.reference.amplitude_m;
  b.csv << "t_s,y_ref_m,y_m,y_star_m,y_star_comp_m,y_ref_star_m,e_actuator_m,e_model_m,e_compensated_m\n";
  Rms actuator;
  Rms model;
  Rms compensated;
  for (const training::TraceRow& r : b.test) {
    const double y_model = infer_at(f, {r.y_ref_m, r.omega_rad_s, r.v_m_s, 0.0}, 3);
    const double y_ref_star = infer_at(g, {r.y_ref_m, r.omega_rad_s, r.v_m_s, 0.0}, 3);
    const double y_comp =
        std::isnan(y_ref_star) ? y_ref_star : infer_at(f, {y_ref_star, r.omega_rad_s, r.v_m_s, 0.0}, 3);
    actuator.add(r.y_ref_m - r.y_m);
    model.add(r.y_ref_m - y_model);
    compensated.add(r.y_ref_m - y_comp);
    b.csv << r.t_s << ',' << r.y_ref_m << ',' << r.y_m << ',' << y_model << ',' << y_comp << ',' << y_ref_star << ','
          << r.y_ref_m - r.y_m << ',' << r.y_ref_m - y_model << ',' << r.y_ref_m - y_comp << '\n';
  }
  b.result["rms_error_actuator_percent"] = actuator.percent(amp);
  b.result["rms_error_direct_model_percent"] = model.percent(amp);
  b.result["rms_error_compensated_percent"] = compensated.percent(amp);
  b.result["model_error_percent"] = compensated.percent(amp);
  simulated_direct_figure(b);
  out << "model     f* follows y_ref with " << model.percent(amp)
      << " % RMS error (the actuator: " << actuator.percent(amp)
      << " %); g* in series with f*: " << compensated.percent(amp) << " %\n";
}

void run_one(ModelBench& b, std::ostream& out) {
  switch (b.e.kind) {
    case ModelExperimentKind::kLoadUpdate: run_load_update(b, out); break;
    case ModelExperimentKind::kInverse: run_inverse(b, out); break;
    case ModelExperimentKind::kSimulatedDirect: run_simulated_direct(b, out); break;
  }
}

// The experiment's runs against the rig as they will run, and the memory of their records: the
// training record, the test run (twice: recorded, and again as the simulated-direct chain's) and
// the load update's runs, one row per millisecond each (training::run_p_sine).
void check_as_run(const ModelExperiment& e, const TrainingSpec& training, const PlantSpec& rig,
                  const ExperimentOptions& o, const std::string& source) {
  const double training_bytes = check_training_as_run(training, rig.config, o.time_scale, source);
  plant::ActuatorParams test = rig.config.params;
  if (!std::isnan(training.load_mass_kg)) test.load_mass_kg = training.load_mass_kg;
  if (!std::isnan(e.load_mass_kg)) test.load_mass_kg = e.load_mass_kg;
  PlantConfig undrifted = rig.config;
  undrifted.drift.enabled = false;
  check_plant_as_run(test, undrifted, source + ": [experiment] ");
  check_reference_in_stroke(e.reference, test, source + ": [experiment] ");
  const double period_s = training::TrainingSpec{}.period_s;
  const double rows = 2.0 * std::ceil(e.seconds / period_s) +
                      static_cast<double>(training.runs.references.size()) * std::ceil(e.update_seconds / period_s);
  std::ostringstream what;
  what << rows << " rows of records at " << sizeof(training::TraceRow) << " bytes, and the training record's "
       << describe_bytes(training_bytes);
  check_memory_budget(rows * sizeof(training::TraceRow) + training_bytes, o.memory_budget_bytes, source + ": ",
                      what.str());
}

}  // namespace

json run_model(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out) {
  const PlantSpec rig = read_plant_spec(root, meta, true, false);  // the model runs are recorded without drift
  TrainingSpec training_spec = read_training(root);
  if (!training_spec.present) throw ConfigError(root.source() + ": a model experiment needs [training]");
  const ModelExperiment e = read_experiment(root, o.time_scale);
  if (e.profile == Profile::kPaper) {
    training_spec.model.dense_speeds_near_zero = false;
    training_spec.complete = false;
  }
  root.reject_unknown_keys();
  check_as_run(e, training_spec, rig, o, root.source());
  if (o.check_only) return json::object();

  Training stage(training_spec, rig.config, o.time_scale);
  plant::ActuatorParams test_params = stage.params();
  if (!std::isnan(e.load_mass_kg)) test_params.load_mass_kg = e.load_mass_kg;
  plant::Actuator test_plant(test_params, plant::ActuatorDrift{}, rig.config.noise, rig.config.noise_seed);
  std::vector<training::TraceRow> test =
      training::run_p_sine(test_plant, control::PRegulator{}, e.reference, e.seconds);

  std::filesystem::create_directories(o.out_dir);
  const std::filesystem::path csv_path = o.out_dir / "model.csv";
  std::ostringstream csv;  // written whole once complete (text_file.h)
  csv << std::setprecision(9);
  json result;
  json fig = {{"csv", "model.csv"}, {"png", "figure.png"}, {"x", {{"column", "t_s"}, {"label", "time [s]"}}}};
  out << std::fixed << std::setprecision(2);
  ModelBench bench{e, training_spec, rig.config, stage, test_params, std::move(test), csv, result, fig};
  run_one(bench, out);
  write_text_file_atomically(csv_path, csv.view());
  write_json(o.out_dir / "figure.json", fig);
  plot(o, o.out_dir / "figure.json");
  stage.save(o.out_dir);
  stage.describe(out);
  result["experiment"] = name_of(kModelExperimentNames, e.kind);
  result["profile"] = name_of(kProfileNames, e.profile);
  result["training"] = stage.summary();
  return result;
}

}  // namespace ehlc::io::detail
