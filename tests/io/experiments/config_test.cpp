#include "ehlc/io/base/config.h"

#include <gtest/gtest.h>

#include "ehlc/io/experiments/engine_demo.h"
#include "ehlc/io/experiments/experiment.h"

namespace ehlc::io {
namespace {

std::string error_of(const std::string& text) {
  try {
    const toml::table doc = ConfigTable::parse(text, "t.toml");
    const ConfigTable root(doc, "t.toml", "");
    const ConfigTable meta = root.table("scenario");
    (void)meta.name("name");
    (void)meta.integer_or("seed", 1, 0, 100);
    meta.reject_unknown_keys();
    (void)read_engine_demo(root, "x", 1);
    root.reject_unknown_keys();
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

const std::string kGood = R"(
[scenario]
name = "demo"
seed = 3
[data]
function = "smooth3"
train_samples = 100
test_samples = 10
[model]
sets = [3, 4, 5]
[online]
load_factor = 1.2
samples = 10
)";

std::string with(const std::string& from, const std::string& to) {
  std::string s = kGood;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(Config, AcceptsAValidScenarioWithDefaults) {
  EXPECT_EQ(error_of(kGood), "accepted");
  const toml::table doc = ConfigTable::parse(kGood, "t.toml");
  const EngineDemoConfig c = read_engine_demo(ConfigTable(doc, "t.toml", ""), "demo", 3);
  EXPECT_EQ(c.sets, (std::vector<std::size_t>{3, 4, 5}));
  EXPECT_EQ(c.method, fuzzy::ExtractionMethod::kWangMendel);
  EXPECT_EQ(c.learning.forgetting, 0.95);
}

TEST(Config, NamesTheFileAndKeyOfEveryMistake) {
  EXPECT_EQ(error_of(with("seed = 3", "seed = 3\ncolour = 1")), "t.toml: unknown key 'colour' in [scenario]");
  EXPECT_EQ(error_of(with("sets = [3, 4, 5]", "sets = [3, 400, 5]")),
            "t.toml: model.sets[1] = 400 is outside [2, 255]");
  EXPECT_EQ(error_of(with("train_samples = 100\n", "")), "t.toml: data.train_samples is missing");
  EXPECT_EQ(error_of(with("load_factor = 1.2", "load_factor = \"big\"")),
            "t.toml: online.load_factor must be a number");
  EXPECT_EQ(error_of(with("function = \"smooth3\"", "function = \"cubic\"")),
            "t.toml: data.function = 'cubic' is not one of 'pump-inverse', 'smooth3'");
  EXPECT_EQ(error_of(with("sets = [3, 4, 5]", "sets = [3, 4]")),
            "t.toml: model.sets must list 3 set counts, one per input");
  EXPECT_EQ(error_of(with("name = \"demo\"", "name = \"a b\"")),
            "t.toml: scenario.name = 'a b' may contain only letters, digits, '-' and '_'");
  EXPECT_EQ(error_of(kGood + "[extra]\n"), "t.toml: unknown key 'extra' at the top level");
}

TEST(Config, ReportsSyntaxErrorsWithTheirPosition) {
  const std::string what = error_of("[scenario]\nname = \n");
  EXPECT_EQ(what.rfind("t.toml:2:", 0), 0U) << what;
}

}  // namespace
}  // namespace ehlc::io

#include <fstream>
#include <sstream>

#include "ehlc/io/files/plant_config.h"

namespace ehlc::io {
namespace {

std::string lab_rig() {
  std::ifstream in(std::string(EHLC_SOURCE_DIR) + "/scenarios/plant/lab-rig.toml");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string plant_error(const std::string& text) {
  try {
    const toml::table doc = ConfigTable::parse(text, "rig.toml");
    const ConfigTable root(doc, "rig.toml", "");
    (void)read_plant(root);
    root.reject_unknown_keys();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

std::string edit(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(PlantConfig, TheShippedRigMatchesTheSimulatorDefaults) {
  const toml::table doc = ConfigTable::parse(lab_rig(), "lab-rig.toml");
  const PlantConfig c = read_plant(ConfigTable(doc, "lab-rig.toml", ""));
  const plant::ActuatorParams d;
  EXPECT_EQ(c.params.internal_leakage_m3_s_pa, d.internal_leakage_m3_s_pa);
  EXPECT_EQ(c.params.moving_mass_kg, d.moving_mass_kg);
  EXPECT_EQ(c.params.accumulator_pa, d.accumulator_pa);
  EXPECT_EQ(c.params.stiction_n, d.stiction_n);
  EXPECT_EQ(c.params.oil_bulk_modulus_pa, d.oil_bulk_modulus_pa);
  EXPECT_EQ(c.params.displacement_m3_rad, d.displacement_m3_rad);
  EXPECT_EQ(c.params.holding_valve_engage_s, d.holding_valve_engage_s);
  EXPECT_EQ(c.params.holding_valve_release_s, d.holding_valve_release_s);
  EXPECT_EQ(c.params.holding_valve_leakage_m3_s_pa, d.holding_valve_leakage_m3_s_pa);
  // And the embedded default is that file.
  const PlantConfig embedded = load_plant("");
  EXPECT_EQ(embedded.params.viscous_n_s_m, c.params.viscous_n_s_m);
}

TEST(PlantConfig, NamesMissingUnknownOutOfRangeAndInconsistentFields) {
  const std::string rig = lab_rig();
  EXPECT_EQ(plant_error(rig), "accepted");
  EXPECT_EQ(plant_error(edit(rig, "stroke_m = 0.250", "stroke_m = 0.250\nlength_m = 1")),
            "rig.toml: unknown key 'length_m' in [cylinder]");
  EXPECT_EQ(plant_error(edit(rig, "bore_m = 0.040", "bore_m = 9.0")),
            "rig.toml: cylinder.bore_m = 9 is outside [0.005, 0.5]");
  EXPECT_EQ(plant_error(edit(rig, "stiction_n = 300.0", "")), "rig.toml: friction.stiction_n is missing");
  EXPECT_EQ(plant_error(edit(rig, "rod_m = 0.020", "rod_m = 0.045")),
            "rig.toml: actuator parameter rod_m must be > 0 and smaller than bore_m");
}

TEST(PlantConfig, ReadsTheHoldingValveAndNamesABadKey) {
  const std::string rig = lab_rig();
  const std::string valve =
      edit(edit(edit(rig, "engage_s = 0.03", "engage_s = 0.05"), "release_s = 0.03", "release_s = 0"),
           "leakage_m3_s_pa = 1.0e-16", "leakage_m3_s_pa = 2.5e-15");
  const toml::table doc = ConfigTable::parse(valve, "rig.toml");
  const PlantConfig c = read_plant(ConfigTable(doc, "rig.toml", ""));
  EXPECT_EQ(c.params.holding_valve_engage_s, 0.05);
  EXPECT_EQ(c.params.holding_valve_release_s, 0.0);  // immediate
  EXPECT_EQ(c.params.holding_valve_leakage_m3_s_pa, 2.5e-15);
  EXPECT_EQ(plant_error(edit(rig, "engage_s = 0.03", "engage_s = -0.01")),
            "rig.toml: holding_valve.engage_s = -0.01 is outside [0, 1]");
  EXPECT_EQ(plant_error(edit(rig, "leakage_m3_s_pa = 1.0e-16", "leakage_m3_s_pa = 1.0e-6")),
            "rig.toml: holding_valve.leakage_m3_s_pa = 1e-06 is outside [0, 1e-09]");
  EXPECT_EQ(plant_error(edit(rig, "release_s = 0.03", "")), "rig.toml: holding_valve.release_s is missing");
  EXPECT_EQ(plant_error(edit(rig, "release_s = 0.03", "release_s = 0.03\nopen_s = 1")),
            "rig.toml: unknown key 'open_s' in [holding_valve]");
}

}  // namespace
}  // namespace ehlc::io

namespace ehlc::io {
namespace {

// [dds]: where the DDS nodes of a scenario meet; anything else in it is refused by name.
TEST(Config, TheDdsTableGivesTheDomainAndTheAxis) {
  const auto placement = [](const std::string& text) {
    const toml::table doc = ConfigTable::parse(text, "d.toml");
    return read_dds_placement(ConfigTable(doc, "d.toml", ""));
  };
  EXPECT_FALSE(placement("").domain.has_value());
  const DdsPlacement p = placement("[dds]\ndomain = 7\nactuator = 2\n");
  EXPECT_EQ(p.domain, 7);
  EXPECT_EQ(p.actuator, 2);
  EXPECT_FALSE(placement("[dds]\nactuator = 3\n").domain.has_value());
  const auto error = [&](const std::string& text) {
    try {
      (void)placement(text);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("[dds]\ndomain = 300\n").find("dds.domain"), std::string::npos) << error("[dds]\ndomain = 300\n");
  EXPECT_NE(error("[dds]\npartition = \"x\"\n").find("'partition'"), std::string::npos);
}

}  // namespace
}  // namespace ehlc::io
