// The paper's experiments, run from the scenario files as `ehlc run` runs them (without the
// figures), and the claims the results table makes about them. The runs are deterministic, so
// these figures are the same on every run of a build; the margins below are the tests' own.
#include "ehlc/io/experiments/experiment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace ehlc::io {
namespace {

using nlohmann::json;

const std::filesystem::path kScenarios = std::filesystem::path(EHLC_SOURCE_DIR) / "scenarios";

std::filesystem::path scratch(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("ehlc-experiment-test-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

// Options for a run without figures or progress bar, into a scratch directory.
ExperimentOptions quiet(const std::string& name) {
  ExperimentOptions o;
  o.out_dir = scratch(name);
  o.plots = false;
  o.progress = false;
  return o;
}

json run_text(const std::string& text, const std::string& name, double time_scale = 1.0) {
  const toml::table doc = ConfigTable::parse(text, name);
  const ConfigTable root(doc, name, "");
  const ScenarioMeta meta = read_meta(root, kScenarios);
  ExperimentOptions o = quiet(meta.name);
  o.time_scale = time_scale;
  std::ostringstream out;
  json j = run_experiment(root, meta, o, out);
  std::filesystem::remove_all(o.out_dir);
  return j;
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Each scenario is run once per test binary.
const json& scenario(const std::string& name) {
  static std::map<std::string, json> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, run_text(read(kScenarios / (name + ".toml")), name + ".toml")).first;
  return it->second;
}

const json& run_of(const json& scenario_result, const std::string& run) {
  for (const json& r : scenario_result["runs"]) {
    if (r["name"] == run) return r;
  }
  throw std::runtime_error("no run " + run);
}

double steady(const json& run) { return run["rms_error_last_periods_percent"].get<double>(); }

// A scenario file of the evaluation set (scenarios/eval/), its paths relative to its folder.
json run_eval(const std::string& name) {
  const std::filesystem::path file = kScenarios / "eval" / (name + ".toml");
  const std::string text = read(file);
  const toml::table doc = ConfigTable::parse(text, file.string());
  const ConfigTable root(doc, file.string(), "");
  const ScenarioMeta meta = read_meta(root, file.parent_path());
  ExperimentOptions o = quiet(meta.name);
  std::ostringstream out;
  json j = run_experiment(root, meta, o, out);
  std::filesystem::remove_all(o.out_dir);
  return j;
}

// The figure the evaluation set is held to: the steady error, a step's once it has settled.
double scored(const json& run) {
  const json& settled = run["rms_error_settled_percent"];
  return settled.is_number() ? settled.get<double>() : steady(run);
}

TEST(Experiments, LearningLowersTheSteadyStateErrorOfTheIncompleteModel) {
  const json& s = scenario("fig23-25-incomplete-sine");
  const json& learning = run_of(s, "learning");
  const json& fixed = run_of(s, "no-learning");
  std::printf("incomplete model (sine): steady error %.2f %% with learning from 20 s, %.2f %% without (%.1fx)\n",
              steady(learning), steady(fixed), steady(fixed) / steady(learning));
  EXPECT_LT(steady(learning) * 4.0, steady(fixed));
  ASSERT_TRUE(learning["time_to_halve_s"].is_number());
  EXPECT_GT(learning["model"]["nulled_rules"].get<int>(), 900);
  const json& triangle = run_of(scenario("fig26-incomplete-triangle"), "learning");
  const json& triangle_fixed = run_of(scenario("fig26-incomplete-triangle"), "no-learning");
  std::printf("incomplete model (triangle): %.2f %% with learning, %.2f %% without\n", steady(triangle),
              steady(triangle_fixed));
  EXPECT_LT(steady(triangle) * 2.0, steady(triangle_fixed));
}

TEST(Experiments, IndirectCompensationWithLearningBeatsThePRegulatorTwentyFold) {
  const double p_only = steady(run_of(scenario("fig06-16-p-only"), "run"));
  const double indirect = steady(run_of(scenario("fig28-indirect-learning"), "recency-mean"));
  std::printf("steady error: P regulator %.2f %%, indirect compensation with learning %.2f %% (%.1fx lower)\n", p_only,
              indirect, p_only / indirect);
  EXPECT_GT(p_only / indirect, 20.0);
}

TEST(Experiments, TheTargetsHold) {
  const double with = steady(run_of(scenario("fig28-indirect-learning"), "recency-mean"));
  const double without = steady(run_of(scenario("fig27-indirect-no-learning"), "run"));
  std::printf("indirect compensation: %.2f %% with learning (target 1 %%), %.2f %% without (target 3 %%)\n", with,
              without);
  EXPECT_LE(with, 1.0);
  EXPECT_LE(without, 3.0);
}

TEST(Experiments, TheRecencyMeanLearnsBetterThanFeedbackError) {
  // Why the recency mean of the measured relation is the default learning rule of indirect compensation.
  const json& s = scenario("fig28-indirect-learning");
  const double measured = steady(run_of(s, "recency-mean"));
  const double fel = steady(run_of(s, "feedback-error"));
  std::printf("indirect compensation, steady error: recency mean %.2f %%, feedback-error learning %.2f %%\n", measured,
              fel);
  EXPECT_LT(measured, fel);
}

TEST(Experiments, TheSerialCycleOscillatesMoreThanTheTwoThreadRuntime) {
  const json& s = scenario("fig19-legacy-instability");
  for (const auto& [serial, buffered] :
       {std::pair{"serial-cycle", "two-thread"}, {"direct-serial-cycle", "direct-two-thread"}}) {
    const json& a = run_of(s, serial);
    const json& b = run_of(s, buffered);
    const double ratio = a["omega_oscillation_rad_s"].get<double>() / b["omega_oscillation_rad_s"].get<double>();
    std::printf(
        "%s: omega oscillation %.2f rad/s against %.2f on the two-thread runtime (%.1fx), steady error %.1f %% against "
        "%.2f "
        "%%\n",
        serial, a["omega_oscillation_rad_s"].get<double>(), b["omega_oscillation_rad_s"].get<double>(), ratio,
        steady(a), steady(b));
    EXPECT_GT(ratio, 10.0);
    EXPECT_TRUE(a["unstable"].get<bool>());
    EXPECT_FALSE(b["unstable"].get<bool>());
  }
}

TEST(Experiments, ASineAtTheSpeedLimitThatTracksIsSaturatedNotUnstable) {
  // fig28's training and run (indirect compensation learning from 10 s) with one variant, its
  // sine 80 mm at 0.12 Hz for 80 s: 60 mm/s at its centre, where the command sits at the limit.
  std::string text = read(kScenarios / "fig28-indirect-learning.toml");
  text = text.substr(0, text.find("[[variant]]"));  // [scenario], [training], [control]
  const std::string ref = "amplitude_m = 0.05, frequency_hz = 0.1";
  text.replace(text.find(ref), ref.size(), "amplitude_m = 0.08, frequency_hz = 0.12");
  const std::string length = "seconds = 150.0";
  text.replace(text.find(length), length.size(), "seconds = 80.0");
  text += "[[variant]]\nname = \"run\"\nlearning = \"recency-mean\"\n";
  const json run = run_of(run_text(text, "at-capacity.toml"), "run");
  std::printf(
      "80 mm at 0.12 Hz: steady error %.2f %%, saturated %.1f %% (error there %.2f %%), %d command reversals "
      "against %d, unstable %d\n",
      steady(run), 100.0 * run["saturation_fraction"].get<double>(), run["rms_error_saturated_percent"].get<double>(),
      run["command_reversals"].get<int>(), run["reference_reversals"].get<int>(), run["unstable"].get<bool>() ? 1 : 0);
  EXPECT_TRUE(run["saturated"].get<bool>());
  EXPECT_FALSE(run["unstable"].get<bool>());
  EXPECT_LT(steady(run), 2.0);
}

TEST(Experiments, FiveTimesTheGainCyclesOnceThePRegulatorIsInTheSerialCycleNotAtOneKilohertz) {
  // The P regulator alone (fig06-16), at K_p and 5 K_p, every 1 ms (the project's, the paper
  // profile's) and once per 200 ms cycle (the serial cycle's other reading).
  std::string text = read(kScenarios / "fig06-16-p-only.toml");
  text +=
      "\n[[variant]]\nname = \"run-x5\"\nkp_rad_s_per_m = 25000.0\n"
      "\n[[variant]]\nname = \"paper-x5\"\nprofile = \"paper\"\nkp_rad_s_per_m = 25000.0\n"
      "\n[[variant]]\nname = \"cycle\"\nprofile = \"paper\"\nregulator = \"per-cycle\"\n"
      "\n[[variant]]\nname = \"cycle-x5\"\nprofile = \"paper\"\nregulator = \"per-cycle\"\n"
      "kp_rad_s_per_m = 25000.0\n"
      "\n[safety]\nsoft_limits = false\n";
  const json s = run_text(text, "p-only-gain.toml");
  for (const char* name : {"run", "run-x5", "paper", "paper-x5", "cycle", "cycle-x5"}) {
    const json& r = run_of(s, name);
    std::printf(
        "P alone, %s (K_p %.0f): steady %.2f %%, omega oscillation %.2f rad/s, %d command reversals against %d, "
        "saturated %.1f %%, unstable %d\n",
        name, r["kp_rad_s_per_m"].get<double>(), steady(r), r["omega_oscillation_rad_s"].get<double>(),
        r["command_reversals"].get<int>(), r["reference_reversals"].get<int>(),
        100.0 * r["saturation_fraction"].get<double>(), r["unstable"].get<bool>() ? 1 : 0);
  }
  EXPECT_EQ(run_of(s, "paper-x5")["kp_rad_s_per_m"].get<double>(), 25000.0);
  EXPECT_FALSE(run_of(s, "run")["unstable"].get<bool>());
  EXPECT_FALSE(run_of(s, "run-x5")["unstable"].get<bool>());  // the 1 kHz loop's margin holds 5x
  EXPECT_FALSE(run_of(s, "paper")["unstable"].get<bool>());
  EXPECT_FALSE(run_of(s, "paper-x5")["unstable"].get<bool>());  // the paper profile's regulator: every 1 ms
  EXPECT_EQ(run_of(s, "paper")["command_hash"], run_of(s, "run")["command_hash"]);  // P alone: the same loop
  EXPECT_FALSE(run_of(s, "cycle")["unstable"].get<bool>());
  EXPECT_TRUE(run_of(s, "cycle-x5")["unstable"].get<bool>());  // held for 200 ms, 5x cycles
}

TEST(Experiments, LoadChangesTheTrainedModelGetsWrongAreLearnt) {
  for (const char* name : {"fig31-load-240", "fig32-load-480"}) {
    const json& s = scenario(name);
    const double without = steady(run_of(s, "no-learning"));
    for (const char* learnt : {"h3", "h4-pl", "adaptation"}) {
      const json& run = run_of(s, learnt);
      std::printf("%s/%s: %.2f %% steady (without learning %.2f %%), halved after %.1f s\n", name, learnt, steady(run),
                  without, run["time_to_halve_s"].get<double>());
      EXPECT_LT(steady(run) * 4.0, without) << learnt;
      EXPECT_FALSE(run["unstable"].get<bool>()) << learnt;
    }
    // The adaptation run starts from the trained model's error at the new load.
    const json& adaptation = run_of(s, "adaptation");
    EXPECT_NEAR(adaptation["rms_error_before_learning_percent"].get<double>(), without, 0.5);
    EXPECT_LT(adaptation["time_to_halve_s"].get<double>(), 30.0);
  }
}

TEST(Experiments, ThePaperProfileRingsOnlyWhereItsCompensationIsExtrapolated) {
  // docs/paper-method.md: the serial cycle held one cycle late is stable; §II-C's balancing by
  // linear extrapolation, or the P regulator in the cycle too, makes it ring.
  const json& s = scenario("paper-departures");
  for (const char* name :
       {"1-paper", "2-two-thread", "paper-extrapolated", "paper-extrapolated-tenth", "paper-regulator-per-cycle",
        "paper-regulator-per-cycle-no-extrapolation", "off-1-paper", "off-paper-extrapolated"}) {
    const json& r = run_of(s, name);
    std::printf("%s: max %.2f %%, RMS %.2f %% steady, omega oscillation %.2f rad/s, saturated %.1f %%, unstable %d\n",
                name, r["max_error_last_periods_percent"].get<double>(), steady(r),
                r["omega_oscillation_rad_s"].get<double>(), 100.0 * r["saturation_fraction"].get<double>(),
                r["unstable"].get<bool>() ? 1 : 0);
  }
  EXPECT_FALSE(run_of(s, "1-paper")["unstable"].get<bool>());
  EXPECT_FALSE(run_of(s, "off-1-paper")["unstable"].get<bool>());
  EXPECT_TRUE(run_of(s, "paper-extrapolated")["unstable"].get<bool>());
  EXPECT_TRUE(run_of(s, "off-paper-extrapolated")["unstable"].get<bool>());
  EXPECT_TRUE(run_of(s, "paper-regulator-per-cycle")["unstable"].get<bool>());  // the reading before
  EXPECT_FALSE(run_of(s, "2-two-thread")["unstable"].get<bool>());
  EXPECT_LT(steady(run_of(s, "2-two-thread")), steady(run_of(s, "1-paper")));
  // The ladder ends in the project's default, command for command.
  EXPECT_EQ(run_of(s, "6-recency-mean")["command_hash"],
            run_of(scenario("fig28-indirect-learning"), "recency-mean")["command_hash"]);
  EXPECT_EQ(run_of(s, "8-feedback-error")["command_hash"],
            run_of(scenario("fig28-indirect-learning"), "default")["command_hash"]);
}

// The paper's pattern of stability (scenarios/paper-stability.toml): every compensating figure's
// paper-profile run stable but Fig. 19's, as run and at K_p 20 % higher (the model trained at
// the same K_p), and every one unstable with §II-C's extrapolation. The direct compensation's
// Figs. 17-18 are marginal off K_p: their flags at K_p x1.2 are printed, not asserted. Every
// case's flags (K_p x0.8 too, the noisy seeds) are pinned by the results table, which
// golden.FullCommandHashesAndResultsTable compares with docs/results.md.
TEST(Experiments, ThePaperProfileIsStableInEveryCompensatingFigureButFigureNineteen) {
  std::string text = read(kScenarios / "paper-stability.toml");
  const std::size_t from = text.find("kp_scales = ");
  text.replace(from, text.find('\n', from) - from, "kp_scales = [1.2]");
  const std::size_t seeds = text.find("seeds = ");
  text.erase(seeds, text.find('\n', seeds) - seeds);
  const std::size_t noisy = text.find("noisy_plant = ");
  text.erase(noisy, text.find('\n', noisy) - noisy);
  const json s = run_text(text, "paper-stability.toml");
  std::set<std::string> figures;
  for (const json& f : s["stability_runs"]) {
    const std::string figure = f["figure"].get<std::string>();
    figures.insert(figure);
    const bool direct = figure == "17" || figure == "18";
    for (const json& c : f["cases"]) {
      const bool unstable = c["unstable"].get<bool>();
      std::printf("Fig. %s (%s/%s) %s: max %.2f %%, RMS %.2f %%, %s, %s at %.2f of its limit\n", figure.c_str(),
                  f["scenario"].get<std::string>().c_str(), f["run"].get<std::string>().c_str(),
                  c["case"].get<std::string>().c_str(), c["max_error_last_periods_percent"].get<double>(),
                  c["rms_error_last_periods_percent"].get<double>(), unstable ? "UNSTABLE" : "stable",
                  c["margin"]["criterion"].get<std::string>().c_str(), c["margin"]["fraction"].get<double>());
      if (c["case"] == "extrapolated-1") {  // §II-C's balancing in every figure: every one rings
        EXPECT_TRUE(unstable) << "Fig. " << figure << " with the extrapolation";
        continue;
      }
      if (direct && c["case"] != "nominal") continue;
      EXPECT_EQ(unstable, figure == "19") << "Fig. " << figure << ", " << c["case"];
      EXPECT_EQ(f["paper_unstable"].get<bool>(), figure == "19");
    }
  }
  EXPECT_EQ(figures, (std::set<std::string>{"17", "18", "19", "23", "24-25", "26", "27", "28", "31", "32"}));
}

TEST(Experiments, DirectCompensationWithLearningLowersTheError) {
  const json& s = scenario("fig17-18-direct");
  const double p_only = steady(run_of(s, "p-only"));
  const double fixed = steady(run_of(s, "no-learning"));
  const double learning = steady(run_of(s, "learning"));
  std::printf("direct compensation, steady error: P alone %.2f %%, no learning %.2f %%, learning %.2f %%\n", p_only,
              fixed, learning);
  EXPECT_LT(fixed, p_only / 4.0);
  EXPECT_LT(learning, fixed);
}

TEST(Experiments, DirectCompensationLearningTheMeasuredRelationBecomesUnstable) {
  // The claim behind direct compensation's default learning rule (fig17-18's note).
  std::string text = read(kScenarios / "fig17-18-direct.toml");
  const std::string key = "learning = \"feedback-error\"";
  text.replace(text.find(key), key.size(), "learning = \"recency-mean\"");
  const json s = run_text(text, "measured.toml");
  const json& learning = run_of(s, "learning");
  const json& fixed = run_of(s, "no-learning");
  std::printf(
      "direct compensation learning the measured relation: steady error %.2f %% (without learning %.2f %%), "
      "saturated %.1f %% of the time\n",
      steady(learning), steady(fixed), 100.0 * learning["saturation_fraction"].get<double>());
  EXPECT_TRUE(learning["unstable"].get<bool>());
  EXPECT_GT(steady(learning), 4.0 * steady(fixed));
}

TEST(Experiments, TheModelExperimentsShowWhatThePaperShows) {
  const json& update = scenario("fig07-08-load-update");
  EXPECT_GT(update["rms_error_before_update_percent"].get<double>(),
            1.5 * update["rms_error_at_training_load_percent"].get<double>());  // the load matters (Fig. 7)
  EXPECT_LT(update["rms_error_after_update_percent"].get<double>(),
            0.7 * update["rms_error_before_update_percent"].get<double>());  // and the update follows it (Fig. 8)
  const json& inverse = scenario("fig10-inverse-model");
  EXPECT_GT(inverse["rms_error_in_dead_zone_percent"].get<double>(),
            1.5 * inverse["rms_error_outside_dead_zone_percent"].get<double>());  // worst at reversals (Fig. 10)
  const json& direct = scenario("fig12-14-simulated-direct");
  EXPECT_LT(direct["rms_error_compensated_percent"].get<double>(),
            0.5 * direct["rms_error_direct_model_percent"].get<double>());  // partial compensation (Fig. 14)
  EXPECT_GT(direct["rms_error_compensated_percent"].get<double>(), 0.5);
}

TEST(Experiments, TheSameScenarioGivesTheSameCommands) {
  const std::string text = read(kScenarios / "fig23-25-incomplete-sine.toml");
  const json a = run_text(text, "a.toml", 0.1);
  const json b = run_text(text, "b.toml", 0.1);
  ASSERT_EQ(a["runs"].size(), b["runs"].size());
  for (std::size_t i = 0; i < a["runs"].size(); ++i) {
    EXPECT_EQ(a["runs"][i]["command_hash"], b["runs"][i]["command_hash"]);
  }
  // Lockstep and the single-thread reference agree bit for bit, through the whole stack.
  std::string single = text;
  const std::string key = "controller = \"indirect\"";
  single.replace(single.find(key), key.size(), key + "\nruntime = \"single-thread\"");
  const json c = run_text(single, "c.toml", 0.1);
  EXPECT_EQ(a["runs"][0]["command_hash"], c["runs"][0]["command_hash"]);
}

// ---- bad input: a clear error naming the key, and nothing written

std::string error_of(const std::string& text) {
  const toml::table doc = ConfigTable::parse(text, "bad.toml");
  const ConfigTable root(doc, "bad.toml", "");
  const ScenarioMeta meta = read_meta(root, kScenarios);
  const ExperimentOptions o = quiet("bad");
  std::ostringstream out;
  try {
    (void)run_experiment(root, meta, o, out);
  } catch (const std::exception& e) {  // ConfigError, or anything else that escapes: both must write nothing
    EXPECT_FALSE(std::filesystem::exists(o.out_dir)) << "a rejected scenario wrote " << o.out_dir;
    return e.what();
  }
  std::filesystem::remove_all(o.out_dir);
  return "accepted";
}

const std::string kControl = R"(
[scenario]
name = "bad"
kind = "control"
[training]
shapes = ["sine"]
amplitudes_m = [0.05]
frequencies_hz = [0.1]
seconds = 1.0
sets = 5
[control]
controller = "indirect"
seconds = 0.5
)";

TEST(ExperimentInput, BadScenariosAreRefusedByName) {
  std::string t = kControl + "[[variant]]\nname = \"a\"\nlerning = \"off\"\n";
  EXPECT_EQ(error_of(t), "bad.toml: unknown key 'lerning' in [variant[0]]");
  t = kControl;
  t.replace(t.find("controller = \"indirect\""), 23, "controller = \"inverse\"");
  EXPECT_EQ(error_of(t), "bad.toml: control.controller = 'inverse' is not one of 'p-only', 'indirect', 'direct'");
  t = kControl;
  t.replace(t.find("amplitudes_m = [0.05]"), 21, "amplitudes_m = [0.05, -1]");
  EXPECT_EQ(error_of(t), "bad.toml: training.amplitudes_m[1] = -1 is outside [0.0001, 1]");
  t = kControl;
  t.erase(t.find("[training]"), t.find("[control]") - t.find("[training]"));
  EXPECT_EQ(error_of(t),
            "bad.toml: variant 'run': it compensates, but there is no [training] (the model and its "
            "partitions come from it)");
  t = kControl + "[[variant]]\nname = \"a\"\n[[variant]]\nname = \"a\"\n";
  EXPECT_EQ(error_of(t), "bad.toml: two variants are named 'a'");
  t = kControl + "compensate_from_s = 5.0\n";
  EXPECT_EQ(error_of(t),
            "bad.toml: variant 'run': compensate_from_s = 5 is not before the end of the run (seconds = 0.5)");
  t = kControl + "reference = { shape = \"square\" }\n";
  EXPECT_EQ(error_of(t),
            "bad.toml: control.reference.shape = 'square' is not one of 'sine', 'triangle', 'step', 'trapezoid', "
            "'s-curve', 'multi-sine', 'chirp', 'profile'");
  t = kControl;
  t.replace(t.find("seconds = 0.5"), 13, "seconds = 0.3");
  EXPECT_EQ(error_of(t),
            "bad.toml: variant 'run': seconds = 0.3 gives 300 ticks, fewer than one learning batch plus its "
            "activation lag (400)");
  EXPECT_EQ(error_of(kControl + "learn_from_s = 0.2\n"),
            "bad.toml: variant 'run': learn_from_s = 0.2 leaves less than one learning batch plus its lag before the "
            "end of the run (seconds = 0.5): nothing would be learnt");
  t = kControl;
  t.replace(t.find("controller = \"indirect\""), 23, "controller = \"direct\"\nload_pressure_input = true");
  EXPECT_EQ(error_of(t),
            "bad.toml: variant 'run': load_pressure_input is for indirect compensation; g*(y_ref, omega, v) "
            "has no P_l");
  EXPECT_EQ(
      error_of(kControl + "regulator = \"per-cycle\"\n"),
      "bad.toml: variant 'run': regulator and extrapolation_gain are the serial cycle's (runtime = \"serial-cycle\")");
  EXPECT_EQ(error_of(kControl + "profile = \"papers\"\n"),
            "bad.toml: control.profile = 'papers' is not one of 'project', 'paper'");
  EXPECT_EQ(error_of("[scenario]\nname = \"c\"\nkind = \"characteristic\"\n[plant]\ndrift = true\n"),
            "bad.toml: unknown key 'drift' in [plant]");
  EXPECT_EQ(error_of(kControl + "[plant]\nparams = \"no-such-rig.toml\"\n").rfind("cannot open", 0), 0U)
      << error_of(kControl + "[plant]\nparams = \"no-such-rig.toml\"\n");
}

TEST(ExperimentInput, ThePaperProfileSetsThePapersMethodAndARunsKeysOverrideIt) {
  std::string text = kControl;
  text.replace(text.find("seconds = 0.5"), 13, "seconds = 1.0");  // five 200 ms cycles
  text += "[[variant]]\nname = \"paper\"\nprofile = \"paper\"\n";
  text += "[[variant]]\nname = \"paper-buffered\"\nprofile = \"paper\"\nruntime = \"lockstep\"\nlag = 200\n";
  const toml::table doc = ConfigTable::parse(text, "ok.toml");
  const ConfigTable root(doc, "ok.toml", "");
  const ScenarioMeta meta = read_meta(root, kScenarios);
  const ExperimentOptions o = quiet("profile");
  std::ostringstream out;
  const json j = run_experiment(root, meta, o, out);
  const json& paper = run_of(j, "paper");
  EXPECT_EQ(paper["profile"], "paper");
  EXPECT_EQ(paper["runtime"], "serial-cycle");
  EXPECT_EQ(paper["learning"], "table-lookup");
  EXPECT_EQ(paper["conflict"], "replace");
  EXPECT_EQ(paper["samples"], "one-per-cycle");
  EXPECT_EQ(paper["serial_cycle"]["regulator"], "every-tick");  // §I-B, §III-A
  EXPECT_EQ(paper["serial_cycle"]["extrapolation_gain"], 0.0);  // §II-C's balancing is Fig. 19's alone
  EXPECT_EQ(paper["model"]["speed_sets"], "uniform");
  EXPECT_EQ(paper["model"]["interpolated"], false);
  EXPECT_EQ(paper["snapshots"]["applied"], 4U);  // one learnt sample per 200 ms cycle of 1 s
  const json& buffered = run_of(j, "paper-buffered");
  EXPECT_EQ(buffered["runtime"], "lockstep");
  EXPECT_FALSE(buffered.contains("serial_cycle"));
  EXPECT_EQ(buffered["learning"], "table-lookup");
  EXPECT_TRUE(std::filesystem::exists(o.out_dir / "h-uniform-raw.ehlc"));
  std::filesystem::remove_all(o.out_dir);
}

json run_short(const std::string& text, const std::string& name) {
  const toml::table doc = ConfigTable::parse(text, name + ".toml");
  const ConfigTable root(doc, name + ".toml", "");
  const ScenarioMeta meta = read_meta(root, kScenarios);
  const ExperimentOptions o = quiet(name);
  std::ostringstream out;
  json j = run_experiment(root, meta, o, out);
  j["files"] = json::array();
  for (const auto& e : std::filesystem::directory_iterator(o.out_dir)) {
    if (e.path().extension() == ".ehlc") j["files"].push_back(e.path().filename().string());
  }
  std::filesystem::remove_all(o.out_dir);
  return j;
}

TEST(ExperimentInput, TheTrainingStageRunsAtTheRunsKpUnlessTrainingSetsItsOwn) {
  const std::string variants =
      "[[variant]]\nname = \"nominal\"\n[[variant]]\nname = \"twice\"\nkp_rad_s_per_m = 10000.0\n"
      "[[variant]]\nname = \"twice-again\"\nkp_rad_s_per_m = 10000.0\n";
  const json one = run_short(kControl + variants, "kp-one");
  EXPECT_EQ(run_of(one, "nominal")["training_kp_rad_s_per_m"], 5000.0);
  EXPECT_EQ(run_of(one, "twice")["training_kp_rad_s_per_m"], 10000.0);
  EXPECT_EQ(run_of(one, "twice")["kp_rad_s_per_m"], 10000.0);
  // One record per K_p, each model extracted once; the model at another K_p named for it.
  EXPECT_EQ(one["files"].size(), 2U) << one["files"];
  EXPECT_NE(std::find(one["files"].begin(), one["files"].end(), "h-kp10000.ehlc"), one["files"].end()) << one["files"];
  // [training]'s own K_p: every run's model is trained at it, whatever the run's.
  std::string fixed = kControl;
  fixed.replace(fixed.find("sets = 5"), 8, "sets = 5\nkp_rad_s_per_m = 5000.0");
  const json two = run_short(fixed + variants, "kp-fixed");
  EXPECT_EQ(run_of(two, "twice")["training_kp_rad_s_per_m"], 5000.0);
  EXPECT_EQ(run_of(two, "twice")["kp_rad_s_per_m"], 10000.0);
  EXPECT_EQ(two["files"].size(), 1U) << two["files"];
  // A model trained at the run's K_p commands otherwise than one trained at 5000.
  EXPECT_NE(run_of(one, "twice")["command_hash"], run_of(two, "twice")["command_hash"]);
  EXPECT_EQ(run_of(one, "nominal")["command_hash"], run_of(two, "nominal")["command_hash"]);
  EXPECT_EQ(error_of(fixed.replace(fixed.find("kp_rad_s_per_m = 5000.0"), 23, "kp_rad_s_per_m = 0.5")),
            "bad.toml: training.kp_rad_s_per_m = 0.5 is outside [1, 1e+07]");
}

TEST(ExperimentInput, TheSensorNoiseSeedIsThePlantsAndTheSameSeedGivesTheSameRun) {
  const std::string noisy =
      std::string("[plant]\nparams = \"") + (kScenarios / "plant" / "noisy-rig.toml").string() + "\"\n";
  const std::string variants = "[[variant]]\nname = \"run\"\n";
  const json one = run_short(kControl + variants + noisy + "seed = 1\n", "seed-one");
  const json again = run_short(kControl + variants + noisy, "seed-default");  // 1 by default
  const json two = run_short(kControl + variants + noisy + "seed = 2\n", "seed-two");
  EXPECT_EQ(run_of(one, "run")["sensor_seed"], 1U);
  EXPECT_EQ(run_of(two, "run")["sensor_seed"], 2U);
  EXPECT_EQ(run_of(one, "run")["command_hash"], run_of(again, "run")["command_hash"]);
  EXPECT_NE(run_of(one, "run")["command_hash"], run_of(two, "run")["command_hash"]);
}

TEST(ExperimentInput, AShortScenarioRunsAndWritesItsFiles) {
  const toml::table doc = ConfigTable::parse(
      kControl + "[[variant]]\nname = \"p\"\ncontroller = \"p-only\"\n[[variant]]\nname = \"c\"\n", "ok.toml");
  const ConfigTable root(doc, "ok.toml", "");
  const ScenarioMeta meta = read_meta(root, kScenarios);
  const ExperimentOptions o = quiet("ok");
  std::ostringstream out;
  const json j = run_experiment(root, meta, o, out);
  for (const char* f :
       {"metrics.json", "h.ehlc", "p/telemetry.csv", "p/metrics.json", "p/figure.json", "c/telemetry.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(o.out_dir / f)) << f;
  }
  // Telemetry: a header and one row per 10 ticks (0.5 s at 1 kHz).
  std::ifstream csv(o.out_dir / "c" / "telemetry.csv");
  std::string line;
  std::size_t rows = 0;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("t_s,y_ref_m,y_cmd_m,y_m,e_m,", 0), 0U);
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 50U);
  EXPECT_EQ(j["runs"].size(), 2U);
  std::filesystem::remove_all(o.out_dir);
}

// telemetry.csv's columns by name, one vector of values each.
std::map<std::string, std::vector<double>> read_columns(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::istringstream h(line); std::getline(h, line, ',');) names.push_back(line);
  std::map<std::string, std::vector<double>> columns;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string cell;
    for (std::size_t c = 0; c < names.size() && std::getline(row, cell, ','); ++c)
      columns[names[c]].push_back(std::stod(cell));
  }
  return columns;
}

// The speed the compensator was asked at is in telemetry.csv: the reference's velocity with
// anticipation (here a central difference of y_ref, rows 10 ms apart), the measured v with the
// paper's inputs.
TEST(ExperimentInput, TelemetryShowsTheSpeedTheCompensatorWasAskedAt) {
  const toml::table doc = ConfigTable::parse(kControl +
                                                 "[[variant]]\nname = \"ahead\"\n"
                                                 "[[variant]]\nname = \"paper\"\nanticipation = \"none\"\n",
                                             "asked.toml");
  const ConfigTable root(doc, "asked.toml", "");
  const ExperimentOptions o = quiet("asked");
  std::ostringstream out;
  (void)run_experiment(root, read_meta(root, kScenarios), o, out);
  auto ahead = read_columns(o.out_dir / "ahead" / "telemetry.csv");
  const std::vector<double>& y_ref = ahead["y_ref_m"];
  const std::vector<double>& asked = ahead["v_asked_m_s"];
  ASSERT_EQ(asked.size(), 50U);
  double largest = 0.0;
  for (std::size_t i = 1; i + 1 < asked.size(); ++i) {
    const double v_ref = (y_ref[i + 1] - y_ref[i - 1]) / 0.02;
    EXPECT_NEAR(asked[i], v_ref, 1e-6) << "row " << i;
    largest = std::max(largest, std::fabs(asked[i] - ahead["v_m_s"][i]));
  }
  EXPECT_GT(largest, 1e-3);  // the reference's velocity, not the piston's
  auto paper = read_columns(o.out_dir / "paper" / "telemetry.csv");
  EXPECT_EQ(paper["v_asked_m_s"], paper["v_m_s"]);
  std::filesystem::remove_all(o.out_dir);
}

}  // namespace
}  // namespace ehlc::io

namespace ehlc::io {
namespace {

// The evaluation set (issue 15): with learning from the start and the project's default
// (anticipation, h* asked at the reference's velocity, learnt by feedback error there), every
// reference of it but the chirp within 2 % of its amplitude, move or range in steady state (a
// step's settled), at the training point and at +40 kg, 32 bar, oil +20 K, drifting, 30 % null
// rules; and never unstable. With the paper's h*(y_ref, v, y) (and the recency mean) the
// corners cost it: a triangle, a trapezoid, an S-curve, a multi-sine, a profile above 2 %, a
// step cycling through its limits.
TEST(Experiments, TheEvaluationSetTracksWithinTwoPercentAtAndOffTheTrainingPointWithTheDefault) {
  for (const char* name : {"sine", "triangle", "trapezoid", "s-curve", "step", "multi-sine", "profile"}) {
    const json s = run_eval(name);
    for (const char* where : {"training-point", "off-training"}) {
      const json& ahead = run_of(s, where);
      const json& paper = run_of(s, std::string(where) + "-no-anticipation");
      std::printf("  %-10s %-14s the default %5.2f %%, the paper's inputs %6.2f %%%s\n", name, where, scored(ahead),
                  scored(paper), paper["unstable"].get<bool>() ? " (unstable)" : "");
      EXPECT_EQ(ahead["anticipation"], "reference-velocity");
      EXPECT_EQ(ahead["learning"], "feedback-error");
      EXPECT_EQ(paper["anticipation"], "none");
      EXPECT_EQ(paper["learning"], "recency-mean");
      EXPECT_EQ(ahead["target"], "eval");
      EXPECT_LE(scored(ahead), 2.0) << name << " " << where;
      EXPECT_FALSE(ahead["unstable"].get<bool>()) << name << " " << where;
      // A sine has no corner: the paper's inputs hold it too (0.94 % at the training point).
      if (std::string(name) != "sine") {
        EXPECT_GT(scored(paper), 2.0) << name << " " << where;
      }
    }
    // The off-training point is the plant the issue names, and the training stage did not meet it.
    const json& off = run_of(s, "off-training");
    EXPECT_EQ(off["load_mass_kg"].get<double>(), 40.0);
    EXPECT_EQ(off["accumulator_pa"].get<double>(), 32.0e5);
    EXPECT_EQ(off["oil_temperature_c"].get<double>(), 45.0);
    EXPECT_TRUE(off["drift"].get<bool>());
    EXPECT_FALSE(run_of(s, "training-point")["drift"].get<bool>());
  }
}

// The chirp to 1 Hz, reported without being held to 2 % (its steady state is above 0.5 Hz):
// it runs, finite and stable with the default, and better than with the paper's inputs.
TEST(Experiments, TheChirpOfTheSetRunsAndIsReported) {
  const json s = run_eval("chirp");
  for (const char* where : {"training-point", "off-training", "training-point-no-anticipation"}) {
    const json& r = run_of(s, where);
    std::printf("  chirp %-30s %6.2f %%%s\n", where, scored(r), r["unstable"].get<bool>() ? " (unstable)" : "");
    EXPECT_TRUE(std::isfinite(scored(r)));
    EXPECT_TRUE(r["target"].is_null());
  }
  EXPECT_FALSE(run_of(s, "training-point")["unstable"].get<bool>());
  EXPECT_LT(scored(run_of(s, "training-point")), scored(run_of(s, "training-point-no-anticipation")));
}

}  // namespace
}  // namespace ehlc::io
