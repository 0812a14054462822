// The limits at the edge (issue 14): what a configuration file may hold and be, checked before
// the TOML parser or anything else sees it, each refusal naming the file, the key or the line,
// the value and what is allowed.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/base/config.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/experiments/experiment.h"
#include "ehlc/io/files/model_file.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/rig/local_run.h"

namespace ehlc::io {
namespace {

std::string parse_error(const std::string& text) {
  try {
    (void)ConfigTable::parse(text, "deep.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "parsed";
}

std::string parts(std::size_t n) {
  std::string key = "a";
  for (std::size_t i = 1; i < n; ++i) key += ".a";
  return key;
}

TEST(InputLimits, ADottedKeyOf50000PartsIsRefusedBeforeTheParserSeesIt) {
  // toml++ recursed once per part: this overflowed the stack (SIGSEGV) in every command.
  EXPECT_EQ(parse_error("x = 1\n" + parts(50000) + " = 1\n"),
            "deep.toml:2: a key of 50000 parts; at most 16 are allowed");
}

TEST(InputLimits, ATableHeaderOf50000PartsIsRefusedBeforeTheParserSeesIt) {
  EXPECT_EQ(parse_error("[" + parts(50000) + "]\n"),
            "deep.toml:1: a table header of 50000 parts; at most 16 are allowed");
  EXPECT_EQ(parse_error("# c\n[[" + parts(50000) + "]]\n"),
            "deep.toml:2: a table header of 50000 parts; at most 16 are allowed");
}

TEST(InputLimits, ADottedKeyInAnInlineTableCountsToo) {
  EXPECT_EQ(parse_error("r = { b = 1, " + parts(17) + " = 2 }\n"),
            "deep.toml:1: a key of 17 parts; at most 16 are allowed");
}

TEST(InputLimits, ArraysAndInlineTablesNestedDeeperThanTheCapAreRefused) {
  EXPECT_EQ(parse_error("x = " + std::string(50000, '[') + std::string(50000, ']') + "\n"),
            "deep.toml:1: arrays and inline tables nested 50000 deep; at most 16 are allowed");
  std::string inline_tables = "x = ";
  for (int i = 0; i < 20; ++i) inline_tables += "{ a = ";
  inline_tables += "1" + std::string(20, '}') + "\n";
  EXPECT_EQ(parse_error(inline_tables), "deep.toml:1: arrays and inline tables nested 20 deep; at most 16 are allowed");
}

TEST(InputLimits, KeysAndNestingAtTheCapAndDotsOrBracketsInStringsAreAccepted) {
  std::string nested = "x = " + std::string(16, '[') + "1" + std::string(16, ']') + "\n";
  EXPECT_EQ(parse_error(parts(16) + " = 1\n[" + parts(15) + ".b]\nc = 2\n" + nested), "parsed");
  // Dots and brackets inside strings, quoted keys, comments and multi-line strings are not key
  // parts or nesting.
  const std::string dots(100, '.');
  const std::string brackets(100, '[');
  EXPECT_EQ(parse_error("\"" + dots + "\" = '" + dots + "' # " + dots + brackets +
                        "\n"
                        "s = \"\"\"\n" +
                        brackets + "\n" + dots +
                        "\n\"\"\"\n"
                        "l = '''" +
                        brackets +
                        "'''\n"
                        "e = \"\\\"" +
                        brackets +
                        "\"\n"
                        "f = [1.5, 2.5, { a = 1.5, b = \"" +
                        dots +
                        "\" }]\n"
                        "[t]\n'" +
                        dots + "'.\"" + dots + "\" = { x = [ [ 1 ], [ 2 ] ] }\n"),
            "parsed");
}

TEST(InputLimits, TheRefusalNamesTheLineAfterMultiLineStrings) {
  // Lines 1-4 a multi-line basic string with a line-ending backslash, 5-7 a literal one, 8-10 an
  // array over three lines: the key of line 11.
  EXPECT_EQ(parse_error("a = \"\"\"\none \\\ntwo\n\"\"\"\nb = '''\n\n'''\nc = [\n1,\n]\n" + parts(17) + " = 1\n"),
            "deep.toml:11: a key of 17 parts; at most 16 are allowed");
}

TEST(InputLimits, AConfigurationTextOverTheSizeCapIsRefusedBeforeParsing) {
  EXPECT_EQ(parse_error(std::string(ConfigLimits::kMaxBytes + 1, '#')),
            "deep.toml holds 1048577 bytes, more than the 1048576 allowed");
}

class InputFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("ehlc-input-limits-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static std::string read_error(const std::filesystem::path& path, std::size_t cap = kConfigFileMaxBytes) {
    try {
      (void)read_text_file(path, "scenario", cap);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "read";
  }

  std::filesystem::path dir_;
};

TEST_F(InputFiles, AFifoIsRefusedWithoutWaitingForAWriter) {
  const std::filesystem::path fifo = dir_ / "scenario.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(read_error(fifo),
            "scenario " + fifo.string() + " is not a regular file (a FIFO): only regular files are read");
}

TEST_F(InputFiles, DevZeroIsRefusedInsteadOfReadForever) {
  EXPECT_EQ(read_error("/dev/zero"),
            "scenario /dev/zero is not a regular file (a character device): only regular files are read");
  EXPECT_EQ(read_error(dir_),
            "scenario " + dir_.string() + " is not a regular file (a directory): only regular files are read");
}

TEST_F(InputFiles, AFileOverTheSizeCapIsRefusedBeforeItIsRead) {
  const std::filesystem::path big = dir_ / "big.toml";
  std::ofstream(big) << std::string(2000, '#');
  EXPECT_EQ(read_error(big, 1000), "scenario " + big.string() + " holds 2000 bytes, more than the 1000 allowed");
  EXPECT_EQ(read_error(big, 2000), "read");
  try {
    check_regular_file(big, "model", 1999);
    ADD_FAILURE() << "a file over the cap passed";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), ("model " + big.string() + " holds 2000 bytes, more than the 1999 allowed").c_str());
  }
}

std::string key_error(const std::string& text) {
  try {
    const toml::table doc = ConfigTable::parse(text, "k.toml");
    const ConfigTable root(doc, "k.toml", "");
    const ConfigTable t = root.table("t");
    if (t.has("x")) (void)t.number("x", 0.0, 10.0);
    if (t.has("xs")) (void)t.numbers("xs", 0.0, 10.0);
    if (t.has("name")) (void)t.name("name");
    if (t.has("title")) (void)t.text_or("title", "");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(InputLimits, NanAndInfinityAreRefusedForEveryNumericKey) {
  EXPECT_EQ(key_error("[t]\nx = nan\n"), "k.toml: t.x = nan is not a finite number; allowed: [0, 10]");
  EXPECT_EQ(key_error("[t]\nx = -inf\n"), "k.toml: t.x = -inf is not a finite number; allowed: [0, 10]");
  EXPECT_EQ(key_error("[t]\nxs = [1.0, +inf]\n"), "k.toml: t.xs[1] = inf is not a finite number; allowed: [0, 10]");
  EXPECT_EQ(key_error("[t]\nx = 10\nxs = [0, 2.5]\n"), "accepted");
}

TEST(InputLimits, StringsOverTheirCapAreRefusedNamingTheKeyAndLength) {
  // A 100 MB title was copied into metrics.json; a name becomes a directory.
  EXPECT_EQ(key_error("[t]\ntitle = \"" + std::string(ConfigLimits::kMaxText + 1, 'x') + "\"\n"),
            "k.toml: t.title is 4097 bytes long; at most 4096 are allowed");
  EXPECT_EQ(key_error("[t]\nname = \"" + std::string(65, 'n') + "\"\n"),
            "k.toml: t.name is 65 bytes long; at most 64 are allowed");
  EXPECT_EQ(key_error("[t]\nname = \"" + std::string(64, 'n') + "\"\ntitle = \"" +
                      std::string(ConfigLimits::kMaxText, 'x') + "\"\n"),
            "accepted");
}

}  // namespace
}  // namespace ehlc::io

namespace ehlc::io {
namespace {

// Cross-checks between files, each before anything runs: a scenario read and checked as `ehlc
// run` and `ehlc results` check it (check_only), in a folder with its plant file.
class CrossChecks : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("ehlc-cross-checks-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    std::ifstream rig(std::string(EHLC_SOURCE_DIR) + "/scenarios/plant/lab-rig.toml");
    std::ostringstream text;
    text << rig.rdbuf();
    rig_ = text.str();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The lab rig with `key = value` instead of its line for that key.
  void write_rig(const std::string& name, const std::map<std::string, std::string>& changes) const {
    std::istringstream in(rig_);
    std::ofstream out(dir_ / name);
    for (std::string line; std::getline(in, line);) {
      for (const auto& [key, value] : changes) {
        if (line.rfind(key + " = ", 0) == 0) line = key + " = " + value;
      }
      out << line << "\n";
    }
  }

  std::string check(const std::string& scenario, std::uint64_t budget = 0) const {
    try {
      const toml::table doc = ConfigTable::parse(scenario, "s.toml");
      const ConfigTable root(doc, "s.toml", "");
      const ScenarioMeta meta = read_meta(root, dir_);
      ExperimentOptions o;
      o.check_only = true;
      o.progress = false;
      o.memory_budget_bytes = budget;
      std::ostringstream out;
      (void)run_experiment(root, meta, o, out);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "accepted";
  }

  std::filesystem::path dir_;
  std::string rig_;
};

const std::string kPOnly = R"([scenario]
name = "p"
kind = "control"
[control]
controller = "p-only"
seconds = 10.0
)";

TEST_F(CrossChecks, AStabilityScenarioHoldsTheTrainingRecordsItsCasesShareToTheBudget) {
  // Fig. 27's and Fig. 31's scenarios train on different [training] tables (31 at 30 kg): each
  // needs about 97 MiB alone (its 63 MB training record, its 150 s run's records), the nominal
  // case both records together, 121 MiB.
  const std::string src = std::string(EHLC_SOURCE_DIR) + "/scenarios/";
  const std::string text = "[scenario]\nname = \"st\"\nkind = \"stability\"\n[stability]\nscenarios = [\"" + src +
                           "fig27-indirect-no-learning.toml\", \"" + src +
                           "fig31-load-240.toml\"]\nkp_scales = [2.0]\n";
  EXPECT_EQ(check(text), "accepted");
  EXPECT_EQ(check(text, std::uint64_t{130} << 20), "accepted");
  const std::string refused = check(text, std::uint64_t{110} << 20);
  EXPECT_EQ(refused.rfind("s.toml: case 'nominal': the run would need about 120.", 0), 0U) << refused;
  EXPECT_NE(refused.find("2 training records its scenarios share"), std::string::npos) << refused;
  std::string nominal = text;
  nominal.replace(nominal.find("[2.0]"), 5, "[1.0, 2.0]");
  EXPECT_EQ(check(nominal), "s.toml: stability.kp_scales: 1 is the nominal case, run anyway") << check(nominal);
}

TEST_F(CrossChecks, TheSubstepIsCheckedAtTheRunsLoadNotTheFilesOnly) {
  // 1 ms substeps resolve the resonance with 500 kg on the rig, not with the run's 0 kg.
  write_rig("heavy.toml", {{"substep_s", "1.0e-3"}, {"load_mass_kg", "500.0"}});
  EXPECT_EQ(check(kPOnly + "[plant]\nparams = \"heavy.toml\"\n"), "accepted");
  const std::string light = check(kPOnly + "[plant]\nparams = \"heavy.toml\"\nload_mass_kg = 0.0\n");
  EXPECT_EQ(light.rfind("s.toml: variant 'run': with a load of 0 kg, as run: actuator parameter substep_s is too "
                        "long for the hydraulic resonance",
                        0),
            0U)
      << light;
  const std::string variant = check(kPOnly +
                                    "[plant]\nparams = \"heavy.toml\"\n[[variant]]\nname = \"empty\"\n"
                                    "load_mass_kg = 0.0\n");
  EXPECT_NE(variant.find("variant 'empty': with a load of 0 kg, as run: actuator parameter substep_s"),
            std::string::npos)
      << variant;
}

TEST_F(CrossChecks, AReferenceBeyondTheStrokeIsRefused) {
  write_rig("short.toml", {{"stroke_m", "0.01"}});
  EXPECT_EQ(check(kPOnly + "[plant]\nparams = \"short.toml\"\n"),
            "s.toml: variant 'run': the reference 0.125 +- 0.05 m (from 0.075 to 0.175 m) leaves the plant's stroke "
            "[0, 0.01] m");
  EXPECT_EQ(check(kPOnly + "reference = { centre_m = 0.02, amplitude_m = 0.056 }\n"),
            "s.toml: variant 'run': the reference 0.02 +- 0.056 m (from -0.036 to 0.076 m) leaves the plant's stroke "
            "[0, 0.25] m");
  EXPECT_EQ(check(kPOnly + "reference = { centre_m = 0.194, amplitude_m = 0.056 }\n"), "accepted");
}

TEST_F(CrossChecks, TheMemoryARunWouldNeedIsRefusedBeforeItRunsWithTheFigure) {
  std::string text = kPOnly;
  text.replace(text.find("seconds = 10.0"), 14, "seconds = 1e6\nperiod_us = 10.0");
  const std::string huge = check(text);
  EXPECT_EQ(huge.rfind("s.toml: variant 'run': the run would need about 23935.0 GiB of memory (1e+11 ticks of records "
                       "at 257 bytes), more than the memory budget of ",
                       0),
            0U)
      << huge;
  EXPECT_NE(huge.find("(half the physical memory; --memory-budget-mb sets another)"), std::string::npos) << huge;
  // 10 s at 1 ms: 10^4 ticks, 2.5 MiB.
  EXPECT_EQ(check(kPOnly, std::uint64_t{3} << 20), "accepted");
  EXPECT_EQ(check(kPOnly, std::uint64_t{2} << 20),
            "s.toml: variant 'run': the run would need about 2.5 MiB of memory (10000 ticks of records at 257 bytes), "
            "more than the memory budget of 2.0 MiB (--memory-budget-mb)");
}

TEST_F(CrossChecks, TrainingSetsBeyondTheCapAreRefusedBeforeTheyAreBuilt) {
  std::string many = "[";
  for (int i = 1; i <= 40; ++i) many += (i > 1 ? ", " : "") + std::to_string(0.001 * i);
  many += "]";
  const std::string text = std::string(R"([scenario]
name = "t"
kind = "control"
[control]
seconds = 10.0
[training]
shapes = ["sine", "triangle"]
seconds = 1.0
amplitudes_m = )") + many +
                           "\nfrequencies_hz = " + many + "\n";
  EXPECT_EQ(check(text),
            "s.toml: training.shapes x amplitudes_m x frequencies_hz = 2 x 40 x 40 = 3200 references; at "
            "most 1000 are allowed");
}

}  // namespace
}  // namespace ehlc::io

namespace ehlc::io {
namespace {

// `ehlc control --model FILE`: the file against the compensator it is to be.
class ModelChecks : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("ehlc-model-checks-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A model with these inputs and output, every rule concluding `value`, saved as NAME.
  std::string save(const std::string& name, const std::vector<std::string>& inputs, const std::string& output,
                   double value) const {
    std::vector<fuzzy::Partition> partitions;
    for (const std::string& in : inputs) partitions.push_back(fuzzy::Partition::uniform(in, -1.0, 1.0, 3));
    fuzzy::RuleBase rb(partitions, output);
    for (fuzzy::Rule& r : rb.rules()) {
      r.consequent = value;
      r.flags = 0;
    }
    const std::filesystem::path path = dir_ / name;
    fuzzy::save_rule_base(rb, path);
    return path.string();
  }

  // What `ehlc control --model PATH --seconds 0.5` says before its first tick.
  static std::string control_error(const std::string& model) {
    LocalRunOptions o;
    o.model_path = model;
    o.runtime.loop.period_ns = 1'000'000;
    o.runtime.loop.ticks = 500;
    std::ostringstream out;
    try {
      (void)run_local(load_plant(""), o, out);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "ran";
  }

  std::filesystem::path dir_;
};

TEST_F(ModelChecks, TheInverseModelIsRefusedAsTheCompensatorNamingWhatItHoldsAndWhatIsNeeded) {
  // g.ehlc, (y, omega, v) -> y_ref, once ran as h* at 29 % error with exit 0.
  const std::string g = save("g.ehlc", {"y", "omega", "v"}, "y_ref", 0.1);
  EXPECT_EQ(control_error(g), "--model " + g +
                                  ": the model takes 3 inputs (y, omega, v) and concludes y_ref; the compensator "
                                  "h*(y_ref, v, y) needs 3 inputs (y_ref, v, y) and concludes omega");
  const std::string f = save("f.ehlc", {"y_ref", "omega", "v"}, "y", 0.1);
  EXPECT_NE(control_error(f).find("the model takes 3 inputs (y_ref, omega, v) and concludes y"), std::string::npos);
  const std::string four = save("h-pl.ehlc", {"y_ref", "v", "y", "P_l"}, "omega", 0.0);
  EXPECT_NE(control_error(four).find("the model takes 4 inputs (y_ref, v, y, P_l)"), std::string::npos);
  EXPECT_EQ(control_error(save("h.ehlc", {"y_ref", "v", "y"}, "omega", 1.0)), "ran");
}

TEST_F(ModelChecks, AnInitialModelBeyondTheConsequentBoundIsRefused) {
  // Every batch learnt from it was refused: learning never applied, and the run exited 0.
  const std::string h = save("h.ehlc", {"y_ref", "v", "y"}, "omega", 5000.0);
  EXPECT_EQ(control_error(h), "--model " + h +
                                  ": rule 0 concludes 5000, outside the compensator's bound [-1000, 1000] (every "
                                  "batch learnt from it would be refused: learning would never apply)");
}

TEST_F(ModelChecks, ThePRegulatorAloneTakesAnyModel) {
  control::CompensationConfig c;
  c.topology = control::Topology::kPOnly;
  const control::CompensationLaw law(c);
  const std::string g = save("g.ehlc", {"y", "omega", "v"}, "y_ref", 5000.0);
  EXPECT_NO_THROW(check_compensator_model(law, load_model_file(g, "model"), "--model g.ehlc"));
}

}  // namespace
}  // namespace ehlc::io
