// Fuzz target for scenario files: any text is either refused with a ConfigError (or an
// invalid_argument naming the value) or read into a configuration; nothing else may escape.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "config.h"
#include "engine_demo.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ehlc::io;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const toml::table doc = ConfigTable::parse(text, "fuzz.toml");
    const ConfigTable root(doc, "fuzz.toml", "");
    const ConfigTable meta = root.table("scenario");
    (void)meta.name("name");
    (void)meta.choice("kind", {"engine-demo"});
    (void)meta.integer_or("seed", 1, 0, INT64_MAX);
    meta.reject_unknown_keys();
    (void)read_engine_demo(root, "fuzz", 1);
    root.reject_unknown_keys();
  } catch (const ConfigError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
