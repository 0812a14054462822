// Fuzz target for scenario files of every kind: any text is either refused with a ConfigError
// (or an invalid_argument naming the value) or read into a configuration; nothing else may
// escape. Experiments are checked, not run (ExperimentOptions::check_only).
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "ehlc/io/base/config.h"
#include "ehlc/io/experiments/engine_demo.h"
#include "ehlc/io/experiments/experiment.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ehlc::io;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const toml::table doc = ConfigTable::parse(text, "fuzz.toml");
    const ConfigTable root(doc, "fuzz.toml", "");
    const ScenarioMeta meta = read_meta(root, ".");
    if (meta.kind == ScenarioKind::kEngineDemo) {
      (void)read_engine_demo(root, "fuzz", 1);
      root.reject_unknown_keys();
    } else {
      ExperimentOptions check;
      check.check_only = true;
      check.progress = false;
      std::ostringstream out;
      (void)run_experiment(root, meta, check, out);
    }
  } catch (const ConfigError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
