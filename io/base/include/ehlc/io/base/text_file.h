// Reading a whole text file (a scenario, a plant file) for the configuration readers, and
// writing one whole and durably: to a temporary beside it, flushed, fsynced, renamed over it,
// the directory fsynced, so that the file's name only ever names a complete file.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>

namespace ehlc::io {

/// The most a configuration file (a scenario, a plant file) may hold: 1 MiB. The largest
/// shipped scenario is 4 kB; the cap keeps a wrong file from filling memory.
inline constexpr std::size_t kConfigFileMaxBytes = std::size_t{1} << 20;
/// The most a data file that ehlc wrote itself (a run's metrics.json, cyclictest's results)
/// may hold: 256 MiB.
inline constexpr std::size_t kDataFileMaxBytes = std::size_t{256} << 20;

/// The file's contents. Only a regular file is read (a FIFO would block, a device such as
/// /dev/zero never ends), and only up to `max_bytes`, checked before reading and while reading.
/// Throws ConfigError naming WHAT and PATH: "cannot open scenario scenarios/x.toml", "scenario
/// /dev/zero is not a regular file (a character device): only regular files are read",
/// "scenario big.toml holds 2097152 bytes, more than the 1048576 allowed".
std::string read_text_file(const std::filesystem::path& path, const std::string& what,
                           std::size_t max_bytes = kConfigFileMaxBytes);

/// Throws the ConfigError of read_text_file when `path` is not a regular file of at most
/// `max_bytes`, for readers that open the file themselves (the rule-base loader).
void check_regular_file(const std::filesystem::path& path, const std::string& what, std::size_t max_bytes);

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
