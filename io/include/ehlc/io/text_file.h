// Reading a whole text file (a scenario, a plant file) for the configuration readers, and
// writing one whole.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace ehlc::io {

/// The file's contents; throws ConfigError "cannot open WHAT PATH" (e.g. "cannot open scenario
/// scenarios/x.toml") when it cannot be read.
std::string read_text_file(const std::filesystem::path& path, const std::string& what);

/// Writes `text` to PATH.tmp and renames it to `path`, so that `path` is never half-written;
/// throws std::runtime_error "cannot write PATH" (the temporary removed) on failure.
void write_text_file_atomically(const std::filesystem::path& path, const std::string& text);

/// The same for a file written as a stream: `write` writes PATH.tmp, which is then renamed.
/// What `write` throws propagates, the temporary removed.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

}  // namespace ehlc::io
