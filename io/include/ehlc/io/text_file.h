// Reading a whole text file (a scenario, a plant file) for the configuration readers, and
// writing one whole and durably: to a temporary beside it, flushed, fsynced, renamed over it,
// the directory fsynced, so that the file's name only ever names a complete file.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>

namespace ehlc::io {

/// The file's contents; throws ConfigError "cannot open WHAT PATH" (e.g. "cannot open scenario
/// scenarios/x.toml") when it cannot be read.
std::string read_text_file(const std::filesystem::path& path, const std::string& what);

/// Writes `text` to PATH.tmp-PID, fsyncs it, renames it to `path` and fsyncs the directory, so
/// that `path` is never half-written (a full disk, a file size limit, a crash leave the old
/// file or none); throws std::runtime_error "cannot write PATH: REASON" (the temporary
/// removed) on failure.
void write_text_file_atomically(const std::filesystem::path& path, std::string_view text);

/// The same for a file written as a stream: `write` writes into memory, which is then written
/// as above. What `write` throws propagates, nothing written.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

/// The temporary name write_text_file_atomically writes `path` under: PATH.tmp-PID.
std::filesystem::path temporary_name_of(const std::filesystem::path& path);

/// fsync(2) of a file or directory that exists; throws std::runtime_error "cannot sync PATH:
/// REASON".
void sync_path(const std::filesystem::path& path);

/// Renames the complete file `tmp` (already synced) over `path` and syncs their directory;
/// throws std::runtime_error naming `path` (tmp removed) on failure.
void publish_file(const std::filesystem::path& tmp, const std::filesystem::path& path);

}  // namespace ehlc::io
