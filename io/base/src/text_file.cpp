// read_text_file: one reader for every configuration file, with the error naming the file,
// regular files only and their size capped; the durable writes: a temporary beside the file,
// written with write(2) so that every error (ENOSPC, EFBIG, EIO) is seen with its reason,
// fsynced, renamed over it, the directory fsynced.
#include "ehlc/io/base/text_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "ehlc/io/base/config.h"

namespace ehlc::io {
namespace {

std::string write_error_text(int error) { return std::generic_category().message(error); }

// Closes its descriptor (an error path; the success path closes and checks itself).
struct OwnedFd {
  int fd = -1;
  OwnedFd(const OwnedFd&) = delete;
  OwnedFd& operator=(const OwnedFd&) = delete;
  explicit OwnedFd(int f) : fd(f) {}
  ~OwnedFd() {
    if (fd >= 0) (void)::close(fd);
  }
};

void remove_quietly(const std::filesystem::path& p) {
  std::error_code ignored;
  std::filesystem::remove(p, ignored);
}

std::filesystem::path directory_of(const std::filesystem::path& path) {
  return path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
}

const char* file_kind(mode_t mode) noexcept {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// The checks of a file's kind and size, on what stat or fstat says.
void check_stat(const struct stat& st, const std::filesystem::path& path, const std::string& what,
                std::size_t max_bytes) {
  if (!S_ISREG(st.st_mode)) {
    throw ConfigError(what + " " + path.string() + " is not a regular file (" + file_kind(st.st_mode) +
                      "): only regular files are read");
  }
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes) {
    throw ConfigError(what + " " + path.string() + " holds " + std::to_string(st.st_size) + " bytes, more than the " +
                      std::to_string(max_bytes) + " allowed");
  }
}

// Closes the descriptor on every way out.
struct Descriptor {
  explicit Descriptor(int d) noexcept : fd(d) {}
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  ~Descriptor() { (void)::close(fd); }
  int fd;
};

}  // namespace

void check_regular_file(const std::filesystem::path& path, const std::string& what, std::size_t max_bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw ConfigError("cannot open " + what + " " + path.string());
  }
  check_stat(st, path, what, max_bytes);
}

std::string read_text_file(const std::filesystem::path& path, const std::string& what, std::size_t max_bytes) {
  // O_NONBLOCK: opening a FIFO does not wait for a writer, so that fstat can refuse it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw ConfigError("cannot open " + what + " " + path.string());
  const Descriptor guard(fd);
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw ConfigError("cannot open " + what + " " + path.string());
  check_stat(st, path, what, max_bytes);
  std::string text;
  text.reserve(static_cast<std::size_t>(st.st_size));
  std::array<char, 65536> buffer{};
  for (;;) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      throw ConfigError("cannot read " + what + " " + path.string() + ": " + std::generic_category().message(errno));
    }
    text.append(buffer.data(), static_cast<std::size_t>(n));
    if (text.size() > max_bytes) {  // a file that grows while it is read
      throw ConfigError(what + " " + path.string() + " holds more than the " + std::to_string(max_bytes) +
                        " bytes allowed");
    }
  }
  return text;
}

std::filesystem::path temporary_name_of(const std::filesystem::path& path) {
  std::filesystem::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid());
  return tmp;
}

void sync_path(const std::filesystem::path& path) {
  const OwnedFd f(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (f.fd < 0 || ::fsync(f.fd) != 0)
    throw std::runtime_error("cannot sync " + path.string() + ": " + write_error_text(errno));
}

void publish_file(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    remove_quietly(tmp);
    throw std::runtime_error("cannot write " + path.string() + ": renaming " + tmp.string() + ": " +
                             write_error_text(e));
  }
  sync_path(directory_of(path));  // the rename itself durable
}

void write_text_file_atomically(const std::filesystem::path& path, std::string_view text) {
  const std::filesystem::path tmp = temporary_name_of(path);
  const auto fail = [&](const char* step, int error) {
    remove_quietly(tmp);
    throw std::runtime_error("cannot write " + path.string() + ": " + step + " " + tmp.string() + ": " +
                             write_error_text(error));
  };
  {
    OwnedFd f(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (f.fd < 0) fail("creating", errno);
    std::size_t done = 0;
    while (done < text.size()) {
      const ssize_t n = ::write(f.fd, text.data() + done, text.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) fail("writing", n < 0 ? errno : ENOSPC);
      done += static_cast<std::size_t>(n);
    }
    if (::fsync(f.fd) != 0) fail("syncing", errno);
    const int fd = f.fd;
    f.fd = -1;
    if (::close(fd) != 0) fail("closing", errno);
  }
  publish_file(tmp, path);
}

void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  std::ostringstream s;
  write(s);
  write_text_file_atomically(path, s.view());
}

}  // namespace ehlc::io
