// An output directory written whole or not at all. A command writes into DIR.tmp-PID (the
// staging directory, marked as an ehlc output from the start); commit() syncs every file in it
// and puts it in DIR's place, so that DIR only ever holds one command's complete output: a run
// killed, out of disk or failing leaves the previous complete DIR (or none), never a mix.
//
// A DIR that exists must be an ehlc output (it holds the marker file `.ehlc-output`) or empty:
// anything else is refused before anything is written, so that `--out ~/data` cannot replace a
// directory of someone's files.
#pragma once

#include <filesystem>
#include <string>

namespace ehlc::io {

/// The marker file of every ehlc output directory.
inline constexpr const char* kOutputMarker = ".ehlc-output";

class OutputDir {
 public:
  /// Checks that `dir` may be replaced (absent, empty, or holding the marker; else throws
  /// ConfigError naming it), removes stale staging directories of DIR left by processes that
  /// no longer run, and creates DIR.tmp-PID with the marker, which names `command`.
  OutputDir(std::filesystem::path dir, const std::string& command);
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  OutputDir(OutputDir&&) = delete;
  OutputDir& operator=(OutputDir&&) = delete;
  /// Not committed: the staging directory is removed, DIR left as it was.
  ~OutputDir();

  /// Where the command writes: DIR.tmp-PID until commit().
  [[nodiscard]] const std::filesystem::path& staging() const noexcept { return staging_; }
  /// DIR, what messages name.
  [[nodiscard]] const std::filesystem::path& final_path() const noexcept { return dir_; }

  /// fsyncs every file and directory under the staging directory, replaces DIR with it (an
  /// atomic exchange where the file system has one, else DIR moved aside first) and syncs the
  /// parent directory; throws std::runtime_error naming DIR on failure (DIR then as before).
  void commit();

 private:
  std::filesystem::path dir_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

/// Whether `dir` is an ehlc output directory (holds the marker).
[[nodiscard]] bool is_output_dir(const std::filesystem::path& dir);

}  // namespace ehlc::io
