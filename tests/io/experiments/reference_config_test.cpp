// The references users send, in the scenario format: each kind read from its keys into the run
// (metrics.json's "reference"), and each refusal naming the file and the key: a missing or
// unknown key, a move too long for its cycle, a range beyond the stroke, a speed beyond the
// actuator's, a kind where only the paper's waves are allowed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "ehlc/io/base/config.h"
#include "ehlc/io/experiments/experiment.h"
#include "ehlc/io/files/plant_config.h"

namespace ehlc::io::reference_config_test {

using nlohmann::json;

const std::string kRun = R"([scenario]
name = "refs"
kind = "control"
[control]
controller = "p-only"
seconds = 2.0
)";

// Runs (or with check_only only checks) a scenario; the error's text, or "accepted".
std::string outcome(const std::string& text, bool check_only = true, json* result = nullptr) {
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("ehlc-reference-config-" + std::to_string(::getpid()));
  try {
    const toml::table doc = ConfigTable::parse(text, "s.toml");
    const ConfigTable root(doc, "s.toml", "");
    const ScenarioMeta meta = read_meta(root, std::filesystem::temp_directory_path());
    ExperimentOptions o;
    o.check_only = check_only;
    o.progress = false;
    o.plots = false;
    o.out_dir = out;
    std::ostringstream log;
    json j = run_experiment(root, meta, o, log);
    if (result != nullptr) *result = j;
  } catch (const ConfigError& e) {
    std::filesystem::remove_all(out);
    return e.what();
  }
  std::filesystem::remove_all(out);
  return "accepted";
}

std::string with_reference(const std::string& reference) { return kRun + "reference = " + reference + "\n"; }

TEST(ReferenceConfig, EachKindIsReadFromItsKeysAndRuns) {
  const std::string text = kRun +
                           "[[variant]]\nname = \"step\"\n"
                           "reference = { shape = \"step\", centre_m = 0.1, target_m = 0.12, rate_limit_m_s = 0.02, "
                           "frequency_hz = 0.5 }\n"
                           "[[variant]]\nname = \"trapezoid\"\n"
                           "reference = { shape = \"trapezoid\", target_m = 0.15, max_velocity_m_s = 0.03, "
                           "max_acceleration_m_s2 = 0.2, frequency_hz = 0.5 }\n"
                           "[[variant]]\nname = \"s-curve\"\n"
                           "reference = { shape = \"s-curve\", centre_m = 0.15, target_m = 0.13, max_velocity_m_s = "
                           "0.03, max_acceleration_m_s2 = 0.2, max_jerk_m_s3 = 5.0, frequency_hz = 0.5 }\n"
                           "[[variant]]\nname = \"multi-sine\"\n"
                           "reference = { shape = \"multi-sine\", amplitudes_m = [0.005, 0.002], frequencies_hz = "
                           "[0.5, 1.5] }\n"
                           "[[variant]]\nname = \"chirp\"\n"
                           "reference = { shape = \"chirp\", amplitude_m = 0.005, start_frequency_hz = 0.2, "
                           "end_frequency_hz = 1.0, sweep_s = 1.0 }\n";
  json j;
  ASSERT_EQ(outcome(text, false, &j), "accepted");
  ASSERT_EQ(j["runs"].size(), 5U);
  const json& step = j["runs"][0]["reference"];
  EXPECT_EQ(step["shape"], "step");
  EXPECT_EQ(step["target_m"], 0.12);
  EXPECT_EQ(step["max_velocity_m_s"], 0.02);
  EXPECT_NEAR(step["move_s"].get<double>(), 1.0, 1e-12);
  const json& trapezoid = j["runs"][1]["reference"];
  EXPECT_EQ(trapezoid["centre_m"], 0.125);  // the default centre is where it starts
  EXPECT_EQ(trapezoid["max_acceleration_m_s2"], 0.2);
  EXPECT_EQ(trapezoid["max_jerk_m_s3"], 0.0);
  EXPECT_EQ(j["runs"][2]["reference"]["max_jerk_m_s3"], 5.0);
  EXPECT_EQ(j["runs"][3]["reference"]["frequencies_hz"], json::array({0.5, 1.5}));
  EXPECT_EQ(j["runs"][4]["reference"]["end_frequency_hz"], 1.0);
}

TEST(ReferenceConfig, AVariantChangesOneKeyOfItsKindAndMustGiveAllOfANewOne) {
  const std::string step = "{ shape = \"step\", target_m = 0.15 }";
  EXPECT_EQ(outcome(with_reference(step) + "[[variant]]\nname = \"a\"\nreference = { target_m = 0.1 }\n"), "accepted");
  EXPECT_EQ(outcome(with_reference(step) + "[[variant]]\nname = \"a\"\nreference = { shape = \"trapezoid\" }\n"),
            "s.toml: variant[0].reference.target_m is missing");
}

TEST(ReferenceConfig, MissingAndUnknownKeysAreRefusedByName) {
  EXPECT_EQ(outcome(with_reference("{ shape = \"step\" }")), "s.toml: control.reference.target_m is missing");
  EXPECT_EQ(outcome(with_reference("{ shape = \"trapezoid\", target_m = 0.15, max_velocity_m_s = 0.03 }")),
            "s.toml: control.reference.max_acceleration_m_s2 is missing");
  EXPECT_EQ(outcome(with_reference(
                "{ shape = \"trapezoid\", target_m = 0.15, max_velocity_m_s = 0.03, max_acceleration_m_s2 = 0.1, "
                "max_jerk_m_s3 = 1.0 }")),
            "s.toml: unknown key 'max_jerk_m_s3' in [control.reference]");
  EXPECT_EQ(outcome(with_reference("{ shape = \"step\", target_m = 0.15, amplitude_m = 0.05 }")),
            "s.toml: unknown key 'amplitude_m' in [control.reference]");
  EXPECT_EQ(outcome(with_reference("{ shape = \"sine\", target_m = 0.15 }")),
            "s.toml: unknown key 'target_m' in [control.reference]");
  EXPECT_EQ(outcome(with_reference("{ shape = \"chirp\", start_frequency_hz = 0.1, end_frequency_hz = 1.0 }")),
            "s.toml: control.reference.sweep_s is missing");
  EXPECT_EQ(outcome(with_reference("{ shape = \"s-curve\", target_m = 0.15, max_velocity_m_s = 0.03, "
                                   "max_acceleration_m_s2 = 0.1, max_jerk_m_s3 = -1.0 }")),
            "s.toml: control.reference.max_jerk_m_s3 = -1 is outside [1e-06, 1e+06]");
  EXPECT_EQ(outcome(with_reference("{ shape = \"square\" }")),
            "s.toml: control.reference.shape = 'square' is not one of 'sine', 'triangle', 'step', 'trapezoid', "
            "'s-curve', 'multi-sine', 'chirp', 'profile'");
}

TEST(ReferenceConfig, AMultiSineNeedsOneFrequencyPerAmplitudeAndAtMostEightSines) {
  EXPECT_EQ(outcome(with_reference("{ shape = \"multi-sine\", amplitudes_m = [0.01, 0.01], frequencies_hz = [0.1] }")),
            "s.toml: control.reference.frequencies_hz holds 1 frequencies for the 2 amplitudes of amplitudes_m");
  EXPECT_EQ(outcome(with_reference("{ shape = \"multi-sine\", amplitudes_m = [0.001, 0.001, 0.001, 0.001, 0.001, "
                                   "0.001, 0.001, 0.001, 0.001], frequencies_hz = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, "
                                   "0.1, 0.1, 0.1] }")),
            "s.toml: control.reference.amplitudes_m holds 9 sines; at most 8 are allowed");
  EXPECT_EQ(outcome(with_reference("{ shape = \"multi-sine\", amplitudes_m = [], frequencies_hz = [] }")),
            "s.toml: control.reference.amplitudes_m must be a non-empty array of numbers");
}

TEST(ReferenceConfig, AMoveThatDoesNotFitInHalfItsCycleOrGoesNowhereIsRefused) {
  EXPECT_EQ(outcome(with_reference("{ shape = \"step\", centre_m = 0.1, target_m = 0.1 }")),
            "s.toml: control.reference.target_m = 0.1 is within 0.0001 m of centre_m = 0.1, where the move starts: a "
            "move of at least 0.0001 m is needed");
  // 0.1 m at 0.01 m/s: 10 s, in a 5 s half cycle at 0.1 Hz.
  EXPECT_EQ(outcome(with_reference("{ shape = \"step\", target_m = 0.225, rate_limit_m_s = 0.01 }")),
            "s.toml: control.reference.frequency_hz = 0.1: the move takes 10 s within its limits, more than half "
            "the cycle (5 s: out in the first half, back in the second)");
  EXPECT_EQ(outcome(with_reference("{ shape = \"step\", target_m = 0.225, rate_limit_m_s = 0.01, "
                                   "frequency_hz = 0.05 }")),
            "accepted");
}

TEST(ReferenceConfig, AReferenceBeyondTheStrokeOrTheActuatorsSpeedIsRefusedNamingItsKey) {
  EXPECT_EQ(outcome(with_reference("{ shape = \"step\", target_m = 0.3 }")),
            "s.toml: variant 'run': the reference a step from reference.centre_m = 0.125 m to reference.target_m "
            "= 0.3 m leaves the plant's stroke [0, 0.25] m");
  EXPECT_EQ(outcome(with_reference("{ shape = \"multi-sine\", amplitudes_m = [0.1, 0.05], frequencies_hz = [0.01, "
                                   "0.02] }")),
            "s.toml: variant 'run': the reference a multi-sine of 0.125 +- 0.15 m (the sum of reference.amplitudes_m; "
            "from -0.025 to 0.275 m) leaves the plant's stroke [0, 0.25] m");
  EXPECT_EQ(outcome(with_reference("{ shape = \"chirp\", centre_m = 0.2, amplitude_m = 0.06, start_frequency_hz = "
                                   "0.01, end_frequency_hz = 0.02, sweep_s = 10.0 }")),
            "s.toml: variant 'run': the reference 0.2 +- 0.06 m (from 0.14 to 0.26 m) leaves the plant's stroke [0, "
            "0.25] m");
  const std::string top = std::to_string(top_piston_speed_m_s(plant::ActuatorParams{}));
  const std::string fast = outcome(with_reference(
      "{ shape = \"trapezoid\", target_m = 0.225, max_velocity_m_s = 0.1, max_acceleration_m_s2 = 1.0 }"));
  EXPECT_EQ(fast.rfind("s.toml: variant 'run': the reference asks for 0.1 m/s (reference.max_velocity_m_s), more "
                       "than the actuator's top speed of 0.0596",
                       0),
            0U)
      << fast;
  const std::string chirp = outcome(with_reference(
      "{ shape = \"chirp\", amplitude_m = 0.02, start_frequency_hz = 0.1, end_frequency_hz = 1.0, sweep_s = 10.0 }"));
  EXPECT_NE(chirp.find("the reference asks for 0.125664 m/s (reference.amplitude_m and the higher of its "
                       "frequencies (2 pi f A))"),
            std::string::npos)
      << chirp;
  // A step without a rate limit jumps: the actuator saturates by design, and it is not refused.
  EXPECT_EQ(outcome(with_reference("{ shape = \"step\", target_m = 0.225 }")), "accepted");
  // A move too short to reach its velocity limit asks only for the speed it reaches.
  EXPECT_EQ(outcome(with_reference(
                "{ shape = \"trapezoid\", target_m = 0.127, max_velocity_m_s = 0.1, max_acceleration_m_s2 = 1.0 }")),
            "accepted");
  // The paper's waves keep the speeds they always had.
  EXPECT_EQ(outcome(with_reference("{ shape = \"sine\", amplitude_m = 0.05, frequency_hz = 1.0 }")), "accepted");
}

// A move's acceleration limit beyond what the motor can give the piston (D alpha_max into the
// cap side: 1.14 m/s^2 for the lab rig) is refused, naming the key; at the limit it is not.
TEST(ReferenceConfig, AMovesAccelerationBeyondTheActuatorsIsRefusedNamingItsKey) {
  const double top = top_piston_acceleration_m_s2(plant::ActuatorParams{});
  EXPECT_NEAR(top, 1.13985, 1e-5);
  for (const char* shape : {"trapezoid", "s-curve"}) {
    const std::string jerk = std::string(shape) == "s-curve" ? ", max_jerk_m_s3 = 50.0" : "";
    const std::string refused = outcome(with_reference("{ shape = \"" + std::string(shape) +
                                                       "\", target_m = 0.175, max_velocity_m_s = 0.03, "
                                                       "max_acceleration_m_s2 = 2.0" +
                                                       jerk + " }"));
    EXPECT_EQ(refused.rfind("s.toml: variant 'run': the reference asks for 2 m/s^2 (reference.max_acceleration_m_s2), "
                            "more than the actuator's top acceleration of 1.13985 m/s^2",
                            0),
              0U)
        << refused;
    EXPECT_EQ(outcome(with_reference("{ shape = \"" + std::string(shape) +
                                     "\", target_m = 0.175, max_velocity_m_s = 0.03, max_acceleration_m_s2 = 1.1" +
                                     jerk + " }")),
              "accepted");
  }
}

// settle_s leaves out the start of each half period: at least half of it is nothing to score.
TEST(ReferenceConfig, ASettlingTimeOfHalfTheReferencePeriodOrMoreIsRefused) {
  const std::string step = with_reference("{ shape = \"step\", target_m = 0.145, frequency_hz = 0.1 }");
  EXPECT_EQ(outcome(step + "settle_s = 2.0\n"), "accepted");
  EXPECT_EQ(outcome(step + "settle_s = 5.0\n"),
            "s.toml: variant 'run': settle_s = 5 s leaves nothing to score of each half reference period (5 s)");
}

// Anticipation asks h* at the reference's velocity: the P regulator alone and direct compensation
// have no h*; the run's plant off the training point is read per run.
TEST(ReferenceConfig, AnticipationIsIndirectCompensationsAndTheRunsPlantIsItsOwn) {
  EXPECT_EQ(
      outcome(kRun + "anticipation = \"reference-velocity\"\n"),
      "s.toml: variant 'run': anticipation is for indirect compensation: h* is asked at the reference's velocity");
  EXPECT_EQ(outcome(kRun + "anticipation = \"none\"\n"), "accepted");
  EXPECT_EQ(outcome(kRun + "anticipation = \"none\"\nanticipation_lead_s = 0.03\n"),
            "s.toml: variant 'run': anticipation_lead_s = 0.03 s needs anticipation = \"reference-velocity\" (it leads "
            "the reference's velocity)");
  EXPECT_EQ(
      outcome(kRun + "anticipation = \"ahead\"\n").rfind("s.toml: control.anticipation = 'ahead' is not one of", 0),
      0U);
  json j;
  ASSERT_EQ(outcome(kRun + "accumulator_pa = 32.0e5\noil_temperature_c = 45.0\ndrift = true\nload_mass_kg = 40.0\n",
                    false, &j),
            "accepted");
  const json& run = j["runs"][0];
  EXPECT_EQ(run["accumulator_pa"].get<double>(), 32.0e5);
  EXPECT_EQ(run["oil_temperature_c"].get<double>(), 45.0);
  EXPECT_TRUE(run["drift"].get<bool>());
  EXPECT_EQ(run["load_mass_kg"].get<double>(), 40.0);
  EXPECT_EQ(run["anticipation"], "none");  // the P regulator alone asks no h*
  EXPECT_EQ(outcome(kRun + "oil_temperature_c = 200.0\n").rfind("s.toml: control.oil_temperature_c = 200", 0), 0U);
}

TEST(ReferenceConfig, TrainingAndModelExperimentsTakeOnlyThePapersWaves) {
  EXPECT_EQ(outcome("[scenario]\nname = \"m\"\nkind = \"model\"\n[training]\nshapes = [\"step\"]\namplitudes_m = "
                    "[0.05]\nfrequencies_hz = [0.1]\nseconds = 1.0\n[experiment]\nname = \"inverse\"\n"),
            "s.toml: training.shapes[0] = 'step' is not one of 'sine', 'triangle'");
  EXPECT_EQ(outcome("[scenario]\nname = \"m\"\nkind = \"model\"\n[training]\nshapes = [\"sine\"]\namplitudes_m = "
                    "[0.05]\nfrequencies_hz = [0.1]\nseconds = 1.0\n[experiment]\nname = \"inverse\"\n"
                    "reference = { shape = \"chirp\" }\n"),
            "s.toml: experiment.reference.shape = 'chirp' is not one of 'sine', 'triangle'");
}

// A CSV file in the folder the scenarios above are read from; its name, as `file` gives it.
std::string write_csv(const std::string& name, const std::string& text) {
  const std::string file = "ehlc-profile-" + std::to_string(::getpid()) + "-" + name + ".csv";
  std::ofstream(std::filesystem::temp_directory_path() / file) << text;
  return file;
}

std::string profile(const std::string& file) { return "{ shape = \"profile\", file = \"" + file + "\" }"; }

TEST(ReferenceConfig, AProfileIsReadFromItsCsvFileAndRuns) {
  const std::string file = write_csv("ok", "t_s,y_m\n# a comment\n0.0, 0.10\n1.0, 0.12\n2.0, 0.12\n");
  const std::string with_v = write_csv("v", "0.0,0.10,0.0\n1.0,0.12,0.02\n2.0,0.12,0.0\n");
  json j;
  ASSERT_EQ(outcome(with_reference(profile(file)) + "[[variant]]\nname = \"a\"\n[[variant]]\nname = \"v\"\n" +
                        "reference = " + profile(with_v) + "\n",
                    false, &j),
            "accepted");
  const json& r = j["runs"][0]["reference"];
  EXPECT_EQ(r["shape"], "profile");
  EXPECT_EQ(r["points"], 3);
  EXPECT_EQ(r["duration_s"], 2.0);
  EXPECT_EQ(r["highest_m"], 0.12);
  EXPECT_EQ(j["runs"][1]["reference"]["points"], 3);
  std::filesystem::remove(std::filesystem::temp_directory_path() / file);
  std::filesystem::remove(std::filesystem::temp_directory_path() / with_v);
}

// `repeat = true` runs a profile again and again; it must end as it starts, else each cycle
// would begin with a jump.
TEST(ReferenceConfig, AProfileRepeatsOnlyIfItEndsAsItStarts) {
  const std::string closed = write_csv("closed", "0.0,0.10\n1.0,0.12\n2.0,0.10\n");
  const std::string open = write_csv("open", "0.0,0.10\n1.0,0.12\n");
  const std::string repeated = "{ shape = \"profile\", repeat = true, file = \"";
  json j;
  ASSERT_EQ(outcome(with_reference(repeated + closed + "\" }"), false, &j), "accepted");
  EXPECT_TRUE(j["runs"][0]["reference"]["repeat"].get<bool>());
  EXPECT_EQ(outcome(with_reference(repeated + open + "\" }")),
            "s.toml: control.reference.repeat = true needs the profile to end as it starts: " + open +
                " starts at 0.1 m and ends at 0.12 m");
  EXPECT_EQ(outcome(with_reference("{ shape = \"sine\", repeat = true }")),
            "s.toml: unknown key 'repeat' in [control.reference]");
  for (const std::string& f : {closed, open}) std::filesystem::remove(std::filesystem::temp_directory_path() / f);
}

TEST(ReferenceConfig, ABadProfileIsRefusedNamingItsFileAndRow) {
  const auto path = [](const std::string& file) { return (std::filesystem::temp_directory_path() / file).string(); };
  const std::string back = write_csv("back", "0.0,0.1\n1.0,0.11\n0.5,0.12\n");
  EXPECT_EQ(outcome(with_reference(profile(back))), path(back) + ":3: time 0.5 s is not after the row before's 1");
  const std::string word = write_csv("word", "0.0,0.1\n1.0,fast\n");
  EXPECT_EQ(outcome(with_reference(profile(word))), path(word) + ":2: 'fast' is not a finite number");
  const std::string ragged = write_csv("ragged", "0.0,0.1\n1.0,0.11,0.0\n");
  EXPECT_EQ(outcome(with_reference(profile(ragged))), path(ragged) + ":2: 3 columns, where the first row has 2");
  const std::string one = write_csv("one", "t_s,y_m\n0.0,0.1\n");
  EXPECT_EQ(outcome(with_reference(profile(one))), path(one) + ": 1 rows; at least 2 are needed");
  const std::string wide = write_csv("wide", "0.0,0.1,0,0\n");
  EXPECT_EQ(outcome(with_reference(profile(wide))), path(wide) + ":1: 4 columns; a row is t_s, y_m[, v_m_s]");
  const std::string high = write_csv("high", "0.0,0.1\n10.0,0.3\n");
  EXPECT_EQ(outcome(with_reference(profile(high))),
            "s.toml: variant 'run': the reference of the profile in reference.file (from 0.1 to 0.3 m) leaves the "
            "plant's stroke [0, 0.25] m");
  const std::string fast = write_csv("fast", "0.0,0.1\n0.1,0.12\n");  // 0.2 m/s
  EXPECT_EQ(outcome(with_reference(profile(fast)))
                .rfind("s.toml: variant 'run': the reference asks for 0.2 m/s (the profile in reference.file)", 0),
            0U);
  EXPECT_EQ(outcome(with_reference("{ shape = \"profile\" }")), "s.toml: control.reference.file is missing");
  const std::string missing = outcome(with_reference(profile("no-such-file.csv")));
  EXPECT_NE(missing.find("no-such-file.csv"), std::string::npos) << missing;
  for (const std::string& f : {back, word, ragged, one, wide, high, fast}) std::filesystem::remove(path(f));
}

}  // namespace ehlc::io::reference_config_test
