// kind = "control": the controllers on the runtime against the simulated actuator, one run per
// [[variant]], each with its telemetry, figure and metrics.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "ehlc/io/compensation_runtime.h"
#include "ehlc/io/simulated_plant.h"
#include "experiment_detail.h"
#include "ehlc/io/metrics.h"

namespace ehlc::io::detail {
namespace {

enum class ModelSource : std::uint8_t { kTrained, kEmpty };

// One run of a control scenario: [control] with a [[variant]]'s keys over it.
struct ControlSpec {
  std::string name = "run";
  std::string label;
  std::string target;  // "indirect-with-learning", "indirect-without-learning" or empty
  std::string controller = "indirect";
  std::string learning;  // empty: the controller's default
  double forgetting = 0.99;
  double feedback_error_rate = 3.0e-3;
  bool load_pressure_input = false;
  Reference reference;
  double seconds = 60.0;
  double compensate_from_s = 0.0;
  double learn_from_s = 0.0;
  std::string runtime = "lockstep";
  double period_us = 1000.0;
  std::uint32_t batch = 200;
  std::uint32_t lag = 200;
  ModelSource model = ModelSource::kTrained;
  double null_fraction = 0.0;
  std::string null_policy = "exclude";
  double load_mass_kg = kNoOverride;
  std::uint32_t last_periods = 3;
  std::uint32_t telemetry_every = 10;
};

ControlSpec read_control(const ConfigTable& t, ControlSpec s) {
  s.label = t.text_or("label", s.label);
  s.target = t.choice_or("target", s.target.empty() ? "none" : s.target.c_str(),
                         {"none", "indirect-with-learning", "indirect-without-learning"});
  if (s.target == "none") s.target.clear();
  s.controller = t.choice_or("controller", s.controller.c_str(), {"p-only", "indirect", "direct"});
  s.learning = t.choice_or("learning", s.learning.empty() ? "default" : s.learning.c_str(),
                           {"default", "measured", "feedback-error", "off"});
  s.forgetting = t.number_or("forgetting", s.forgetting, 1e-6, 1.0);
  s.feedback_error_rate = t.number_or("feedback_error_rate", s.feedback_error_rate, 1e-9, 10.0);
  s.load_pressure_input = t.boolean_or("load_pressure_input", s.load_pressure_input);
  if (t.has("reference")) s.reference = read_reference(t.table("reference"), s.reference);
  s.seconds = t.number_or("seconds", s.seconds, 0.01, 1e6);
  s.compensate_from_s = t.number_or("compensate_from_s", s.compensate_from_s, 0.0, 1e6);
  s.learn_from_s = t.number_or("learn_from_s", s.learn_from_s, 0.0, 1e6);
  s.runtime = t.choice_or("runtime", s.runtime.c_str(), {"lockstep", "single-thread", "realtime", "legacy"});
  s.period_us = t.number_or("period_us", s.period_us, 10.0, 1e6);
  s.batch = static_cast<std::uint32_t>(t.integer_or("batch", s.batch, 1, 4000));
  s.lag = static_cast<std::uint32_t>(t.integer_or("lag", s.lag, 1, 4000));
  const std::string model = t.choice_or("model", s.model == ModelSource::kTrained ? "trained" : "empty",
                                        {"trained", "empty"});
  s.model = model == "trained" ? ModelSource::kTrained : ModelSource::kEmpty;
  s.null_fraction = t.number_or("null_fraction", s.null_fraction, 0.0, 1.0);
  s.null_policy = t.choice_or("null_policy", s.null_policy.c_str(), {"exclude", "as-zero"});
  if (t.has("load_mass_kg")) s.load_mass_kg = t.number("load_mass_kg", 0.0, 10000.0);
  s.last_periods = static_cast<std::uint32_t>(t.integer_or("last_periods", s.last_periods, 1, 1000));
  s.telemetry_every = static_cast<std::uint32_t>(t.integer_or("telemetry_every", s.telemetry_every, 1, 100000));
  return s;
}


class Progress {
 public:
  Progress(std::string label, std::uint64_t total, double seconds, bool enabled)
      : label_(std::move(label)), total_(total), seconds_(seconds), enabled_(enabled && isatty(STDERR_FILENO) == 1) {}
  void update(std::uint64_t done) {
    if (!enabled_ || total_ == 0) return;
    const auto percent = static_cast<int>(100 * done / total_);
    if (percent == shown_) return;
    shown_ = percent;
    const int bar = percent * 30 / 100;
    std::fprintf(stderr, "\r  %-28s [%.*s%*s] %3d %%  %6.1f / %.1f s", label_.c_str(), bar,
                 "##############################", 30 - bar, "", percent,
                 seconds_ * static_cast<double>(done) / static_cast<double>(total_), seconds_);
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_ && shown_ >= 0) std::fprintf(stderr, "\r%*s\r", 80, "");
  }

 private:
  std::string label_;
  std::uint64_t total_;
  double seconds_;
  bool enabled_;
  int shown_ = -1;
};

fuzzy::RuleBase empty_like(const fuzzy::RuleBase& model) {
  return fuzzy::RuleBase(model.inputs(), model.output_name(), model.null_policy());
}

// A model with no rules and the compensator's number of inputs, for runs that never use one.
fuzzy::RuleBase placeholder(const control::CompensationLaw& law) {
  std::vector<fuzzy::Partition> inputs;
  for (std::size_t j = 0; j < law.input_count(); ++j) {
    inputs.push_back(fuzzy::Partition::uniform("x" + std::to_string(j), 0.0, 1.0, 2));
  }
  return fuzzy::RuleBase(std::move(inputs), "u");
}


// ---------------------------------------------------------------- kind = "control"

rt::RuntimeConfig runtime_config(const ControlSpec& s, const ExperimentOptions& o) {
  rt::RuntimeConfig c;
  c.loop.mode = s.runtime == "single-thread" ? rt::Mode::kSingleThread
                : s.runtime == "realtime"    ? rt::Mode::kRealtime
                : s.runtime == "legacy"      ? rt::Mode::kLegacy
                                             : rt::Mode::kLockstep;
  if ((o.realtime_pacing || o.realtime_setup) && c.loop.mode == rt::Mode::kLockstep) c.loop.mode = rt::Mode::kRealtime;
  if (o.realtime_setup) c.threads = rt::ThreadPlacement::two_core();
  c.loop.period_ns = static_cast<std::int64_t>(std::llround(s.period_us * 1e3));
  const double ticks_per_s = 1e6 / s.period_us;
  c.loop.ticks = static_cast<std::uint64_t>(std::llround(s.seconds * ticks_per_s));
  c.schedule.batch_ticks = s.batch;
  c.schedule.activation_lag_ticks = s.lag;
  c.schedule.learn = s.controller != "p-only" && s.learning != "off";
  c.schedule.learn_from_tick = static_cast<std::uint64_t>(std::llround(s.learn_from_s * ticks_per_s));
  return c;
}

control::CompensationConfig law_config(const ControlSpec& s, double stroke_m) {
  control::CompensationConfig c;
  c.topology = s.controller == "direct"   ? control::Topology::kDirect
               : s.controller == "p-only" ? control::Topology::kPOnly
                                          : control::Topology::kIndirect;
  c.load_pressure_input = s.load_pressure_input;
  const double ticks_per_s = 1e6 / s.period_us;
  c.compensate_from_tick = static_cast<std::uint64_t>(std::llround(s.compensate_from_s * ticks_per_s));
  c.learning_rule = s.learning == "feedback-error" ? control::LearningRule::kFeedbackError
                                                   : control::LearningRule::kMeasuredRelation;
  c.learning.forgetting = s.forgetting;
  c.feedback_error_rate = s.feedback_error_rate;
  // A learnt rule beyond these is nonsense and is refused: twice the motor's speed limit for
  // h*, twice the stroke for g*.
  c.consequent_bound = c.topology == control::Topology::kDirect ? 2.0 * stroke_m : 2.0 * c.regulator.limit_rad_s;
  return c;
}

training::ModelKind model_kind(const ControlSpec& s) {
  if (s.controller == "direct") return training::ModelKind::kInverse;
  return s.load_pressure_input ? training::ModelKind::kCompensatorWithPressure : training::ModelKind::kCompensator;
}

std::string describe_controller(const ControlSpec& s) {
  if (s.controller == "p-only") return "P regulator alone";
  std::string d = s.controller == "direct" ? "direct compensation g*(y_ref, omega, v)"
                                           : (s.load_pressure_input ? "indirect compensation h*(y_ref, v, y, P_l)"
                                                                    : "indirect compensation h*(y_ref, v, y)");
  if (s.learning == "off") return d + ", no learning";
  return d + ", " + (s.learning == "measured" ? "measured-relation" : "feedback-error") + " learning";
}

void write_telemetry(const std::filesystem::path& path, const std::vector<CompensationRecord>& records, double period_s,
                     std::uint32_t every, const plant::DeadZone& dz) {
  std::ofstream f(path);
  f << "t_s,y_ref_m,y_cmd_m,y_m,e_m,v_m_s,omega_rad_s,omega_ref_rad_s,omega_p_rad_s,omega_comp_rad_s,"
       "load_pressure_pa,null_weight,snapshot,in_dead_zone\n";
  f << std::setprecision(9);
  for (std::size_t i = 0; i < records.size(); i += every) {
    const control::CompensationSample& s = records[i].sample;
    const bool in_dz = dz.contains(s.omega_rad_s);
    f << static_cast<double>(records[i].tick) * period_s << ',' << s.y_ref_m << ',' << s.y_cmd_m << ',' << s.y_m << ','
      << s.y_ref_m - s.y_m << ',' << s.v_m_s << ',' << s.omega_rad_s << ',' << s.omega_ref_rad_s << ','
      << s.omega_p_rad_s << ',' << s.omega_comp_rad_s << ',' << s.load_pressure_pa << ',' << s.null_weight << ','
      << records[i].model_version << ',' << (in_dz ? 1 : 0) << '\n';
  }
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

json events(const ControlSpec& s, const rt::RuntimeConfig& c) {
  json e = json::array();
  if (s.controller != "p-only" && s.compensate_from_s > 0) e.push_back({{"x", s.compensate_from_s}, {"label", "compensation on"}});
  if (c.schedule.learn && s.learn_from_s > 0) e.push_back({{"x", s.learn_from_s}, {"label", "learning on"}});
  return e;
}

json control_figure(const std::string& title, const ControlSpec& s, const rt::RuntimeConfig& c,
                    const plant::DeadZone& dz, bool speed_panel) {
  json panels = json::array();
  json pos = {{"ylabel", "position [mm]"},
              {"series", {series("y_ref_m", "y_ref", 1000.0, "dashed"), series("y_m", "y", 1000.0)}}};
  if (s.controller == "direct") pos["series"].push_back(series("y_cmd_m", "y*_ref (g*)", 1000.0, "dotted"));
  panels.push_back(pos);
  panels.push_back({{"ylabel", "error y_ref - y [mm]"},
                    {"series", {series("e_m", "error", 1000.0)}},
                    {"shade", {{"column", "in_dead_zone"}, {"label", "pump in the dead-zone"}}}});
  json omega = {{"ylabel", "pump speed [rad/s]"},
                {"series", {series("omega_rad_s", "omega"), series("omega_ref_rad_s", "omega_ref", 1.0, "dotted")}},
                {"band", {{"low", dz.lower_rad_s}, {"high", dz.upper_rad_s}, {"label", "dead-zone"}}}};
  if (s.controller == "indirect") omega["series"].push_back(series("omega_comp_rad_s", "omega_comp", 1.0, "dashed"));
  panels.push_back(omega);
  if (speed_panel) panels.push_back({{"ylabel", "piston speed [mm/s]"}, {"series", {series("v_m_s", "v", 1000.0)}}});
  return {{"title", title},
          {"csv", "telemetry.csv"},
          {"png", "figure.png"},
          {"x", {{"column", "t_s"}, {"label", "time [s]"}}},
          {"panels", panels},
          {"events", events(s, c)}};
}

json to_json(const ControlMetrics& m) {
  json j = {{"rms_error_percent", m.rms_percent},
            {"rms_error_last_periods_percent", m.rms_last_percent},
            {"max_error_percent", m.max_percent},
            {"max_error_last_periods_percent", m.max_last_percent},
            {"dead_zone_fraction", m.dead_zone_fraction},
            {"omega_oscillation_rad_s", m.omega_oscillation_rad_s},
            {"saturation_fraction", m.saturation_fraction},
            {"stable", m.stable()},
            {"period_rms_error_percent", m.period_rms_percent}};
  if (m.rms_before_learning_percent > 0) {
    j["rms_error_before_learning_percent"] = m.rms_before_learning_percent;
    j["rms_error_first_period_after_percent"] = m.rms_first_period_after_percent;
  }
  j["time_to_halve_s"] = m.time_to_halve_s ? json(*m.time_to_halve_s) : json(nullptr);
  return j;
}

}  // namespace

json run_control(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o, std::ostream& out) {
  // Read and check everything before running anything.
  const PlantSpec rig = read_plant_spec(root, meta, true, true);
  const TrainingSpec training_spec = read_training(root);
  const ConfigTable control_table = root.table("control");
  const ControlSpec base = read_control(control_table, ControlSpec{});
  control_table.reject_unknown_keys();
  std::vector<ControlSpec> specs;
  ControlSpec inherited = base;  // a variant inherits the run, not its description
  inherited.label.clear();
  inherited.target.clear();
  for (const ConfigTable& v : root.tables("variant")) {
    ControlSpec s = read_control(v, inherited);
    s.name = v.name("name");
    v.reject_unknown_keys();
    specs.push_back(s);
  }
  if (specs.empty()) specs.push_back(base);
  root.reject_unknown_keys();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (specs[i].name == specs[j].name) throw ConfigError(root.source() + ": two variants are named '" + specs[i].name + "'");
    }
  }
  for (ControlSpec& s : specs) {
    // The defaults, from the comparisons in docs/results.md: indirect compensation learns the
    // measured relation (the paper's); direct compensation learns by feedback error, because
    // the measured relation (y, omega, v) -> y*_ref is the P law itself, y*_ref = y + omega / K_p,
    // and inferring it closes a positive feedback of omega (a limit cycle at the speed limit).
    if (s.learning == "default") s.learning = s.controller == "direct" ? "feedback-error" : "measured";
    if (s.controller == "direct" && s.learning == "measured") {
      out << "warning   variant '" << s.name << "': direct compensation with measured-relation learning closes a "
          << "positive feedback of omega and is expected to become unstable (docs/results.md)\n";
    }
    s.seconds *= o.time_scale;
    s.compensate_from_s *= o.time_scale;
    s.learn_from_s *= o.time_scale;
    const std::string where = root.source() + ": variant '" + s.name + "': ";
    if (s.controller != "p-only" && !training_spec.present) {
      throw ConfigError(where + "it compensates, but there is no [training] (the model and its partitions come from it)");
    }
    if (s.controller == "direct" && s.load_pressure_input) {
      throw ConfigError(where + "load_pressure_input is for indirect compensation; g*(y_ref, omega, v) has no P_l");
    }
  }
  if (training_spec.present && training_spec.runs.seconds_per_reference * o.time_scale < 0.01) {
    throw ConfigError(root.source() + ": stage.seconds scaled by " + fmt(o.time_scale) +
                      " is under 10 ms per reference: too short to train on");
  }
  Training stage(training_spec, rig.config, o.time_scale);
  // Check every runtime configuration before the first run.
  std::vector<rt::RuntimeConfig> configs;
  std::vector<control::CompensationConfig> laws;
  for (const ControlSpec& s : specs) {
    const rt::RuntimeConfig c = runtime_config(s, o);
    const control::CompensationConfig law = law_config(s, rig.config.params.stroke_m);
    const std::string where = root.source() + ": variant '" + s.name + "': ";
    const std::uint64_t needed = std::uint64_t{c.schedule.batch_ticks} + c.schedule.activation_lag_ticks;
    if (c.loop.ticks < needed) {
      throw ConfigError(where + "seconds = " + fmt(s.seconds) + " gives " + std::to_string(c.loop.ticks) +
                        " ticks, fewer than one learning batch plus its activation lag (" + std::to_string(needed) + ")");
    }
    if (law.topology != control::Topology::kPOnly && law.compensate_from_tick >= c.loop.ticks) {
      throw ConfigError(where + "compensate_from_s = " + fmt(s.compensate_from_s) +
                        " is not before the end of the run (seconds = " + fmt(s.seconds) + ")");
    }
    if (c.schedule.learn && c.schedule.learn_from_tick + needed > c.loop.ticks) {
      throw ConfigError(where + "learn_from_s = " + fmt(s.learn_from_s) +
                        " leaves less than one learning batch plus its lag before the end of the run (seconds = " +
                        fmt(s.seconds) + "): nothing would be learnt");
    }
    configs.push_back(c);
    laws.push_back(law);
  }
  if (o.check_only) return json::object();

  std::filesystem::create_directories(o.out_dir);
  out << std::fixed << std::setprecision(2);
  out << "plant     " << rig.source << ", load " << rig.config.params.load_mass_kg << " kg"
      << (rig.config.drift.enabled ? ", drifting" : "") << "\n";
  // The training stage first, once for all runs.
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (laws[i].topology != control::Topology::kPOnly) (void)stage.model(model_kind(specs[i]));
  }
  if (stage.present()) stage.describe(out);
  json result = {{"runs", json::array()}};
  std::map<double, plant::DeadZone> dead_zones;
  json comparison_error = json::array();
  json comparison_omega = json::array();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const ControlSpec& s = specs[i];
    const rt::RuntimeConfig& c = configs[i];
    const control::CompensationLaw law(laws[i]);
    const bool compensates = laws[i].topology != control::Topology::kPOnly;
    plant::ActuatorParams params = rig.config.params;
    if (!std::isnan(s.load_mass_kg)) params.load_mass_kg = s.load_mass_kg;
    if (dead_zones.count(params.load_mass_kg) == 0) dead_zones[params.load_mass_kg] = plant::measure_dead_zone(params);
    const plant::DeadZone dz = dead_zones[params.load_mass_kg];

    // The compensator's starting model (the P regulator alone gets an empty placeholder).
    fuzzy::RuleBase model = compensates ? stage.model(model_kind(s)) : placeholder(law);
    if (s.model == ModelSource::kEmpty) model = empty_like(model);
    const std::size_t nulled = s.null_fraction > 0 ? fuzzy::perturb_to_null(model, s.null_fraction, meta.seed) : 0;
    model.set_null_policy(s.null_policy == "as-zero" ? fuzzy::NullPolicy::kAsZero : fuzzy::NullPolicy::kExclude);
    law.check(model);

    plant::Actuator actuator(params, rig.config.drift, rig.config.noise);
    actuator.reset(s.reference.at(0.0));
    const double period_s = static_cast<double>(c.loop.period_ns) * 1e-9;
    SimulatedPlant sim(actuator, period_s);
    ReferenceSetpoints setpoints(s.reference, c.loop.period_ns);
    // One slot per tick, so the metrics' windows stay on the ticks even if telemetry drops
    // a sample (only real-time pacing can: the fast thread never waits for telemetry).
    std::vector<CompensationRecord> samples(c.loop.ticks);
    std::vector<std::uint8_t> received(c.loop.ticks, 0);
    std::uint64_t count = 0;
    Progress progress(meta.name + "/" + s.name, c.loop.ticks, s.seconds, o.progress);
    const CompensationResult r = rt::run(sim, setpoints, law, model, c, [&](const CompensationRecord& t) {
      if (t.tick >= samples.size()) return;
      samples[t.tick] = t;
      received[t.tick] = 1;
      progress.update(++count);
    });
    progress.finish();
    const std::uint64_t lost = c.loop.ticks - count;
    if (lost > 0) {
      for (std::size_t k = 0; k < samples.size(); ++k) {  // hold the last sample over a gap
        if (received[k] != 0) continue;
        if (k > 0) samples[k] = samples[k - 1];
        samples[k].tick = k;
      }
      out << "warning   " << s.name << ": " << lost << " of " << c.loop.ticks
          << " telemetry samples were dropped (ring overflow); the metrics hold the last sample over each gap\n";
    }

    RunWindow w;
    w.period_s = period_s;
    w.reference_period_s = s.reference.period_s();
    w.amplitude_m = s.reference.amplitude_m;
    w.learn_from_tick = std::max(c.schedule.learn_from_tick, laws[i].compensate_from_tick);
    w.learning = c.schedule.learn;
    w.last_periods = s.last_periods;
    w.dead_zone = dz;
    w.command_limit_rad_s = laws[i].regulator.limit_rad_s;
    const ControlMetrics m = compute_metrics(samples, w);

    const std::filesystem::path dir = o.out_dir / s.name;
    std::filesystem::create_directories(dir);
    write_telemetry(dir / "telemetry.csv", samples, period_s, s.telemetry_every, dz);
    if (c.schedule.learn) fuzzy::save_rule_base(r.final_model, dir / "final-model.ehlc");
    const std::string title = (meta.figures.empty() ? "" : "Fig. " + meta.figures + ": ") + meta.title +
                              (specs.size() > 1 ? " [" + s.name + "]" : "");
    write_json(dir / "figure.json", control_figure(title, s, c, dz, c.loop.mode == rt::Mode::kLegacy || !compensates));
    plot(o, dir / "figure.json");
    comparison_error.push_back({{"column", "e_m"}, {"label", s.name}, {"scale", 1000.0}, {"csv", s.name + "/telemetry.csv"}});
    comparison_omega.push_back({{"column", "omega_rad_s"}, {"label", s.name}, {"csv", s.name + "/telemetry.csv"}});

    const rt::LoopStats& st = r.stats;
    json j = to_json(m);
    j["name"] = s.name;
    j["label"] = s.label;
    j["target"] = s.target.empty() ? json(nullptr) : json(s.target);
    j["controller"] = s.controller;
    j["learning"] = c.schedule.learn ? s.learning : "off";
    j["load_pressure_input"] = s.load_pressure_input;
    j["runtime"] = rt::mode_name(c.loop.mode);
    j["reference"] = {{"shape", control::shape_name(s.reference.shape)},
                      {"amplitude_m", s.reference.amplitude_m},
                      {"frequency_hz", s.reference.frequency_hz}};
    j["seconds"] = s.seconds;
    j["compensate_from_s"] = s.compensate_from_s;
    j["learn_from_s"] = s.learn_from_s;
    j["load_mass_kg"] = params.load_mass_kg;
    j["dead_zone_rad_s"] = {dz.lower_rad_s, dz.upper_rad_s};
    j["model"] = {{"source", s.model == ModelSource::kTrained ? "trained" : "empty"},
                  {"nulled_rules", nulled},
                  {"null_policy", s.null_policy},
                  {"cells", model.cell_count()}};
    j["snapshots"] = {{"published", r.snapshots_published},
                      {"applied", st.snapshots_applied},
                      {"rejected", r.snapshots_rejected},
                      {"late", st.late_snapshots},
                      {"publish_timeouts", r.publish_timeouts}};
    j["deadline_misses"] = st.late_snapshots + st.overruns;
    j["overruns"] = st.overruns;
    j["sensor_misses"] = st.sensor_misses;
    j["telemetry_samples_lost"] = lost;
    j["command_hash"] = [&] {
      std::ostringstream h;
      h << std::hex << r.command_hash;
      return h.str();
    }();
    write_json(dir / "metrics.json", j);
    result["runs"].push_back(j);

    out << "run       " << s.name << ": " << describe_controller(s) << ", " << control::shape_name(s.reference.shape)
        << " " << s.reference.amplitude_m * 1000 << " mm at " << s.reference.frequency_hz << " Hz, " << s.seconds
        << " s, " << rt::mode_name(c.loop.mode) << " runtime"
        << (nulled > 0 ? ", " + std::to_string(nulled) + " rules nulled" : std::string()) << "\n";
    const std::size_t steady_periods = std::min<std::size_t>(s.last_periods, m.period_rms_percent.size());
    out << "          error " << m.rms_last_percent << " % RMS over "
        << (steady_periods > 0 ? "the last " + std::to_string(steady_periods) + " periods" : std::string("the run"))
        << " (whole run " << m.rms_percent << " %, max " << m.max_last_percent << " %)";
    if (c.schedule.learn && m.rms_before_learning_percent > 0) {
      const std::uint64_t comp_from = laws[i].compensate_from_tick;
      const bool together = comp_from >= c.schedule.learn_from_tick && comp_from > 0;
      const std::string start = together ? "compensation and learning" : "learning";
      std::ostringstream halve;
      halve << std::fixed << std::setprecision(1);
      if (m.time_to_halve_s) halve << "halved " << *m.time_to_halve_s << " s after " << start << " started";
      else halve << "never halved";
      out << "; " << m.rms_before_learning_percent << " % in the period before " << start << ", " << halve.str();
    } else if (c.schedule.learn) {
      out << "; learning from " << (c.schedule.learn_from_tick == 0 ? std::string("the start") : fmt(s.learn_from_s) + " s");
    }
    out << "\n          pump in the dead-zone " << 100.0 * m.dead_zone_fraction << " % of the time, omega oscillation "
        << m.omega_oscillation_rad_s << " rad/s, saturated " << 100.0 * m.saturation_fraction << " %"
        << (m.stable() ? "" : " (UNSTABLE)") << ",\n          " << st.snapshots_applied << " rule-base versions applied, "
        << st.late_snapshots + st.overruns << " deadline misses\n";
  }
  if (stage.present()) {
    stage.save(o.out_dir);
    result["training"] = stage.summary();
  }
  if (specs.size() > 1) {
    const json fig = {{"title", (meta.figures.empty() ? "" : "Fig. " + meta.figures + ": ") + meta.title},
                      {"png", "comparison.png"},
                      {"x", {{"column", "t_s"}, {"label", "time [s]"}}},
                      {"panels",
                       {{{"ylabel", "error y_ref - y [mm]"}, {"series", comparison_error}},
                        {{"ylabel", "pump speed [rad/s]"}, {"series", comparison_omega}}}}};
    write_json(o.out_dir / "comparison.json", fig);
    plot(o, o.out_dir / "comparison.json");
  }
  return result;
}



}  // namespace ehlc::io::detail
