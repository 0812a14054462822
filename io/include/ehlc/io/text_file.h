// Reading a whole text file (a scenario, a plant file) for the configuration readers.
#pragma once

#include <filesystem>
#include <string>

namespace ehlc::io {

/// The file's contents; throws ConfigError "cannot open WHAT PATH" (e.g. "cannot open scenario
/// scenarios/x.toml") when it cannot be read.
std::string read_text_file(const std::filesystem::path& path, const std::string& what);

}  // namespace ehlc::io
