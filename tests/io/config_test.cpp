#include "config.h"

#include <gtest/gtest.h>

#include "engine_demo.h"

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
  EXPECT_EQ(c.method, engine::ExtractionMethod::kWangMendel);
  EXPECT_EQ(c.learning.forgetting, 0.95);
}

TEST(Config, NamesTheFileAndKeyOfEveryMistake) {
  EXPECT_EQ(error_of(with("seed = 3", "seed = 3\ncolour = 1")), "t.toml: unknown key 'colour' in [scenario]");
  EXPECT_EQ(error_of(with("sets = [3, 4, 5]", "sets = [3, 400, 5]")), "t.toml: model.sets[1] = 400 is outside [2, 255]");
  EXPECT_EQ(error_of(with("train_samples = 100\n", "")), "t.toml: data.train_samples is missing");
  EXPECT_EQ(error_of(with("load_factor = 1.2", "load_factor = \"big\"")), "t.toml: online.load_factor must be a number");
  EXPECT_EQ(error_of(with("function = \"smooth3\"", "function = \"cubic\"")),
            "t.toml: data.function = 'cubic' is not one of 'pump-inverse', 'smooth3'");
  EXPECT_EQ(error_of(with("sets = [3, 4, 5]", "sets = [3, 4]")), "t.toml: model.sets must list 3 set counts, one per input");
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
