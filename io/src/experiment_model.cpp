// kind = "model": the fuzzy models offline on recorded P-regulated runs (Figs. 7-8, 10, 12-14);
// kind = "characteristic": the actuator's v x omega characteristic (Figs. 29-30).
#include <algorithm>
#include <fstream>

#include "ehlc/fuzzy/online_learner.h"
#include "experiment_detail.h"
#include "ehlc/io/plant_command.h"

namespace ehlc::io::detail {
namespace {

// ---------------------------------------------------------------- kind = "model"

struct ModelExperiment {
  std::string name;
  Reference reference;
  double seconds = 60.0;
  double load_mass_kg = kNoOverride;
  double update_seconds = 10.0;
  double forgetting = 0.95;
  fuzzy::Assignment assignment = fuzzy::Assignment::kWinner;
  training::ModelKind model = training::ModelKind::kCompensator;
};

// A model's conclusion at a row, NaN where it concludes nothing.
double infer_at(const fuzzy::RuleBase& rb, std::array<double, 4> x, std::size_t n) {
  const fuzzy::Inference inf = rb.infer(std::span<const double>(x.data(), n));
  return inf.defined ? inf.value : std::numeric_limits<double>::quiet_NaN();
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
    return n > 0 ? 100.0 * std::sqrt(sum / static_cast<double>(n)) / amplitude : std::numeric_limits<double>::quiet_NaN();
  }
};

}  // namespace

json run_model(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out) {
  const PlantSpec rig = read_plant_spec(root, meta, true, false);  // the model runs are recorded without drift
  const TrainingSpec training_spec = read_training(root);
  if (!training_spec.present) throw ConfigError(root.source() + ": a model experiment needs [training]");
  const ConfigTable t = root.table("experiment");
  ModelExperiment e;
  e.name = t.choice("name", {"load-update", "inverse", "simulated-direct"});
  if (t.has("reference")) e.reference = read_reference(t.table("reference"), e.reference);
  e.seconds = t.number_or("seconds", e.seconds, 0.1, 1e5) * o.time_scale;
  if (e.name == "load-update") {
    e.load_mass_kg = t.number("load_mass_kg", 0.0, 10000.0);
    e.update_seconds = t.number_or("update_seconds", e.update_seconds, 0.1, 1e5) * o.time_scale;
    e.forgetting = t.number_or("forgetting", e.forgetting, 1e-6, 1.0);
    e.model = t.choice_or("model", "compensator", {"compensator", "direct"}) == "direct" ? training::ModelKind::kDirect
                                                                                      : training::ModelKind::kCompensator;
    e.assignment = t.choice_or("assignment", "winner", {"winner", "all-active"}) == "winner" ? fuzzy::Assignment::kWinner
                                                                                           : fuzzy::Assignment::kAllActive;
  }
  t.reject_unknown_keys();
  root.reject_unknown_keys();
  if (o.check_only) return json::object();

  Training stage(training_spec, rig.config, o.time_scale);
  plant::ActuatorParams test_params = stage.params();
  if (!std::isnan(e.load_mass_kg)) test_params.load_mass_kg = e.load_mass_kg;
  plant::Actuator test_plant(test_params, plant::ActuatorDrift{}, rig.config.noise);
  const std::vector<training::TraceRow> test = training::run_p_sine(test_plant, control::PRegulator{}, e.reference, e.seconds);
  const plant::DeadZone dz = plant::measure_dead_zone(test_params);
  const double amp = e.reference.amplitude_m;

  std::filesystem::create_directories(o.out_dir);
  const std::filesystem::path csv_path = o.out_dir / "model.csv";
  std::ofstream csv(csv_path);
  csv << std::setprecision(9);
  json result;
  json fig = {{"csv", "model.csv"}, {"png", "figure.png"}, {"x", {{"column", "t_s"}, {"label", "time [s]"}}}};
  out << std::fixed << std::setprecision(2);
  std::array<double, 4> x{};
  if (e.name == "load-update") {
    // Figs. 7-8: a model trained at one load meets the actuator with another, then learns
    // from a few examples with the new load. Errors in % of the target's half range on the test run.
    const training::ModelKind kind = e.model;
    const fuzzy::RuleBase& trained = stage.model(kind);
    fuzzy::RuleBase updated = trained;
    training::TrainingSpec update_runs;
    update_runs.references = training_spec.runs.references;
    update_runs.seconds_per_reference = e.update_seconds;
    const std::vector<training::TraceRow> examples = training::record_training(test_params, rig.config.noise, update_runs);
    const fuzzy::OnlineLearner learner({e.forgetting, e.assignment, 0.0});
    for (const training::TraceRow& r : examples) {
      const std::size_t n = training::model_inputs(kind, r, x);
      (void)learner.update(updated, std::span<const double>(x.data(), n), training::model_target(kind, r));
    }
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (const training::TraceRow& r : test) {
      lo = std::min(lo, training::model_target(kind, r));
      hi = std::max(hi, training::model_target(kind, r));
    }
    const double half_range = std::max(1e-12, 0.5 * (hi - lo));
    const bool position = kind == training::ModelKind::kDirect;
    const char* unit = position ? "_m" : "_rad_s";
    csv << "t_s,target" << unit << ",before" << unit << ",after" << unit << ",e_before" << unit << ",e_after" << unit << "\n";
    Rms before;
    Rms after;
    for (const training::TraceRow& r : test) {
      const std::size_t n = training::model_inputs(kind, r, x);
      const double target = training::model_target(kind, r);
      const double yb = infer_at(trained, x, n);
      const double ya = infer_at(updated, x, n);
      before.add(target - yb);
      after.add(target - ya);
      csv << r.t_s << ',' << target << ',' << yb << ',' << ya << ',' << target - yb << ',' << target - ya << '\n';
    }
    // For scale: the same model on the same reference at the load it was trained at.
    plant::Actuator same(stage.params(), plant::ActuatorDrift{}, rig.config.noise);
    Rms at_training_load;
    for (const training::TraceRow& r : training::run_p_sine(same, control::PRegulator{}, e.reference, e.seconds)) {
      const std::size_t n = training::model_inputs(kind, r, x);
      at_training_load.add(training::model_target(kind, r) - infer_at(trained, x, n));
    }
    result["rms_error_at_training_load_percent"] = at_training_load.percent(half_range);
    result["model"] = training::model_name(kind);
    result["normalised_by"] = half_range;
    result["rms_error_before_update_percent"] = before.percent(half_range);
    result["rms_error_after_update_percent"] = after.percent(half_range);
    result["update_samples"] = examples.size();
    result["test_load_mass_kg"] = test_params.load_mass_kg;
    const double scale = position ? 1000.0 : 1.0;
    const std::string u = std::string(unit);
    fig["title"] = std::string("Figs. 7-8: ") + training::model_name(kind) + " trained at " +
                   std::to_string(std::lround(stage.params().load_mass_kg)) + " kg, tested at " +
                   std::to_string(std::lround(test_params.load_mass_kg)) + " kg, before and after the update";
    const std::string ylabel = position ? "position [mm]" : "pump speed [rad/s]";
    const std::string elabel = position ? "model error [mm]" : "model error [rad/s]";
    fig["panels"] = {{{"ylabel", ylabel},
                      {"series", {series("target" + u, "measured", scale), series("before" + u, "model before", scale, "dashed"),
                                  series("after" + u, "model after", scale, "dotted")}}},
                     {{"ylabel", elabel},
                      {"series", {series("e_before" + u, "before the update (Fig. 7)", scale),
                                  series("e_after" + u, "after (Fig. 8)", scale)}}}};
    out << "model     " << training::model_name(kind) << " trained at " << stage.params().load_mass_kg << " kg, tested at "
        << test_params.load_mass_kg << " kg: error " << before.percent(half_range) << " % RMS of the half range before, "
        << after.percent(half_range) << " % after learning " << examples.size() << " loaded samples (at "
        << stage.params().load_mass_kg << " kg it errs " << at_training_load.percent(half_range) << " %)\n";
  } else if (e.name == "inverse") {
    // Fig. 10: the inverse model y*_ref = g*(y, omega, v) on a run it was not trained on.
    const fuzzy::RuleBase& g = stage.model(training::ModelKind::kInverse);
    csv << "t_s,y_ref_m,y_ref_star_m,e_m,omega_rad_s,in_dead_zone\n";
    Rms all;
    Rms inside;
    Rms outside;
    for (const training::TraceRow& r : test) {
      const std::size_t n = training::model_inputs(training::ModelKind::kInverse, r, x);
      const double y = infer_at(g, x, n);
      const bool in_dz = dz.contains(r.omega_rad_s);
      all.add(r.y_ref_m - y);
      (in_dz ? inside : outside).add(r.y_ref_m - y);
      csv << r.t_s << ',' << r.y_ref_m << ',' << y << ',' << r.y_ref_m - y << ',' << r.omega_rad_s << ',' << (in_dz ? 1 : 0)
          << '\n';
    }
    result["rms_error_percent"] = all.percent(amp);
    result["rms_error_in_dead_zone_percent"] = inside.percent(amp);
    result["rms_error_outside_dead_zone_percent"] = outside.percent(amp);
    result["dead_zone_fraction"] = static_cast<double>(inside.n) / static_cast<double>(std::max<std::size_t>(1, all.n));
    fig["title"] = "Fig. 10: the inverse model y*_ref = g*(y, omega, v) against the reference";
    fig["panels"] = {{{"ylabel", "position [mm]"},
                      {"series", {series("y_ref_m", "y_ref", 1000.0), series("y_ref_star_m", "y*_ref = g*", 1000.0, "dashed")}}},
                     {{"ylabel", "error y_ref - y*_ref [mm]"},
                      {"series", {series("e_m", "error", 1000.0)}},
                      {"shade", {{"column", "in_dead_zone"}, {"label", "pump in the dead-zone"}}}}};
    out << "model     g*(y, omega, v) -> y_ref on a new run: error " << all.percent(amp) << " % RMS of the amplitude; "
        << inside.percent(amp) << " % while the pump is in the dead-zone, " << outside.percent(amp) << " % outside\n";
  } else {
    // Figs. 12-14: the inverse model in series with the direct model, no actuator.
    const fuzzy::RuleBase& f = stage.model(training::ModelKind::kDirect);
    const fuzzy::RuleBase& g = stage.model(training::ModelKind::kInverse);
    csv << "t_s,y_ref_m,y_m,y_star_m,y_star_comp_m,y_ref_star_m,e_actuator_m,e_model_m,e_compensated_m\n";
    Rms actuator;
    Rms model;
    Rms compensated;
    for (const training::TraceRow& r : test) {
      const double y_model = infer_at(f, {r.y_ref_m, r.omega_rad_s, r.v_m_s, 0.0}, 3);
      const double y_ref_star = infer_at(g, {r.y_ref_m, r.omega_rad_s, r.v_m_s, 0.0}, 3);
      const double y_comp = std::isnan(y_ref_star) ? y_ref_star : infer_at(f, {y_ref_star, r.omega_rad_s, r.v_m_s, 0.0}, 3);
      actuator.add(r.y_ref_m - r.y_m);
      model.add(r.y_ref_m - y_model);
      compensated.add(r.y_ref_m - y_comp);
      csv << r.t_s << ',' << r.y_ref_m << ',' << r.y_m << ',' << y_model << ',' << y_comp << ',' << y_ref_star << ','
          << r.y_ref_m - r.y_m << ',' << r.y_ref_m - y_model << ',' << r.y_ref_m - y_comp << '\n';
    }
    result["rms_error_actuator_percent"] = actuator.percent(amp);
    result["rms_error_direct_model_percent"] = model.percent(amp);
    result["rms_error_compensated_percent"] = compensated.percent(amp);
    fig["title"] = "Figs. 12-14: simulated direct compensation, g* in series with f*";
    fig["panels"] = {{{"ylabel", "position [mm]"},
                      {"series", {series("y_ref_m", "y_ref", 1000.0, "dashed"), series("y_star_m", "y* = f*(y_ref)", 1000.0),
                                  series("y_star_comp_m", "y* = f*(g*(y_ref))", 1000.0)}}},
                     {{"ylabel", "error [mm]"},
                      {"series", {series("e_model_m", "before compensation (Fig. 12)", 1000.0),
                                  series("e_compensated_m", "after (Fig. 14)", 1000.0)}}}};
    out << "model     f* follows y_ref with " << model.percent(amp) << " % RMS error (the actuator: "
        << actuator.percent(amp) << " %); g* in series with f*: " << compensated.percent(amp) << " %\n";
  }
  if (!csv) throw std::runtime_error("cannot write " + csv_path.string());
  csv.close();
  write_json(o.out_dir / "figure.json", fig);
  plot(o, o.out_dir / "figure.json");
  stage.save(o.out_dir);
  stage.describe(out);
  result["experiment"] = e.name;
  result["training"] = stage.summary();
  return result;
}

// ---------------------------------------------------------------- kind = "characteristic"

json run_characteristic(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out) {
  // The characterisation sets its own loads and always runs the drift (docs/actuator.md).
  const PlantSpec rig = read_plant_spec(root, meta, false, false);
  root.reject_unknown_keys();
  if (o.check_only) return json::object();
  run_plant_command(rig.config, {o.out_dir, o.plot_dir / "plant_figures.py", o.plots}, out);
  std::ifstream in(o.out_dir / "summary.json");
  return json::parse(in);
}


}  // namespace ehlc::io::detail
