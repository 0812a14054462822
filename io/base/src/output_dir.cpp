// OutputDir: the staging directory DIR.tmp-PID, its marker, and its exchange with DIR.
#include "ehlc/io/base/output_dir.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>  // renameat2, RENAME_EXCHANGE (glibc, _GNU_SOURCE)
#include <stdexcept>
#include <system_error>
#include <vector>

#include "ehlc/io/base/config.h"
#include "ehlc/io/base/text_file.h"

namespace ehlc::io {
namespace {

namespace fs = std::filesystem;

std::string os_error_text(int error) { return std::generic_category().message(error); }

fs::path parent_dir_of(const fs::path& dir) { return dir.has_parent_path() ? dir.parent_path() : fs::path("."); }

// DIR without a trailing separator ("out/x/" names out/x, whose staging is out/x.tmp-PID).
fs::path normalised(fs::path dir) {
  if (!dir.has_filename()) dir = dir.parent_path();
  if (dir.empty()) throw ConfigError("an output directory needs a name");
  return dir;
}

void check_replaceable(const fs::path& dir) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (!fs::exists(st)) return;
  if (!fs::is_directory(st)) {
    throw ConfigError("refusing to write the output directory " + dir.string() + ": it exists and is not a directory");
  }
  if (is_output_dir(dir) || fs::is_empty(dir)) return;
  throw ConfigError("refusing to replace " + dir.string() + ": it is not an ehlc output directory (no " +
                    kOutputMarker + " in it); remove it or choose another --out");
}

// DIR.tmp-PID of a process that is gone (a run killed): its outputs are incomplete by definition.
void remove_stale_staging(const fs::path& dir) {
  const std::string prefix = dir.filename().string() + ".tmp-";
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(parent_dir_of(dir), ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
    const auto pid = static_cast<pid_t>(std::stol(digits));
    if (pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    if (!is_output_dir(entry.path())) continue;
    std::error_code ignored;
    fs::remove_all(entry.path(), ignored);
  }
}

void sync_tree(const fs::path& root) {
  std::vector<fs::path> dirs{root};
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_symlink()) continue;
    if (entry.is_directory()) {
      dirs.push_back(entry.path());
    } else if (entry.is_regular_file()) {
      sync_path(entry.path());
    }
  }
  for (auto it = dirs.rbegin(); it != dirs.rend(); ++it) sync_path(*it);  // children's entries first
}

}  // namespace

bool is_output_dir(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / kOutputMarker, ec);
}

OutputDir::OutputDir(fs::path dir, const std::string& command) : dir_(normalised(std::move(dir))) {
  check_replaceable(dir_);
  std::error_code ec;
  fs::create_directories(parent_dir_of(dir_), ec);
  if (ec) throw std::runtime_error("cannot create " + parent_dir_of(dir_).string() + ": " + ec.message());
  remove_stale_staging(dir_);
  staging_ = temporary_name_of(dir_);
  fs::remove_all(staging_, ec);  // ours from an earlier OutputDir of this process, never committed
  if (!fs::create_directory(staging_, ec) || ec) {
    throw std::runtime_error("cannot create " + staging_.string() + ": " + (ec ? ec.message() : "it exists"));
  }
  write_text_file_atomically(staging_ / kOutputMarker,
                             "ehlc output directory, written whole by `ehlc " + command +
                                 "`; the next such command may replace it whole (docs/scenarios.md)\n");
}

OutputDir::~OutputDir() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void OutputDir::commit() {
  sync_tree(staging_);
  check_replaceable(dir_);  // again: another process may have put something there meanwhile
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(dir_, ec))) {
    if (::rename(staging_.c_str(), dir_.c_str()) != 0) {
      throw std::runtime_error("cannot write " + dir_.string() + ": renaming " + staging_.string() + ": " +
                               os_error_text(errno));
    }
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, dir_.c_str(), RENAME_EXCHANGE) == 0) {
    // DIR is the new output; the old one is now under the staging name.
  } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {  // no exchange here: move DIR aside first
    fs::path old = dir_;
    old += ".old-" + std::to_string(::getpid());
    fs::remove_all(old, ec);
    if (::rename(dir_.c_str(), old.c_str()) != 0) {
      throw std::runtime_error("cannot replace " + dir_.string() + ": " + os_error_text(errno));
    }
    if (::rename(staging_.c_str(), dir_.c_str()) != 0) {
      const int e = errno;
      (void)::rename(old.c_str(), dir_.c_str());
      throw std::runtime_error("cannot write " + dir_.string() + ": renaming " + staging_.string() + ": " +
                               os_error_text(e));
    }
    fs::remove_all(old, ec);
    committed_ = true;
    sync_path(parent_dir_of(dir_));
    return;
  } else {
    throw std::runtime_error("cannot replace " + dir_.string() + ": " + os_error_text(errno));
  }
  committed_ = true;
  sync_path(parent_dir_of(dir_));
  fs::remove_all(staging_, ec);  // the previous output, if it was exchanged
}

}  // namespace ehlc::io
