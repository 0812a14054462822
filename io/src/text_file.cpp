// read_text_file: one reader for every configuration file, with the error naming the file,
// regular files only and their size capped; the atomic writes: a temporary beside the file,
// renamed over it.
#include "ehlc/io/text_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "ehlc/io/config.h"

namespace ehlc::io {
namespace {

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

void write_text_file_atomically(const std::filesystem::path& path, const std::string& text) {
  write_file_atomically(path, [&text](std::ostream& f) { f << text; });
}

void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  const auto remove_tmp = [&tmp] {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
  };
  try {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    write(f);
    f.flush();
    if (!f) throw std::runtime_error("cannot write " + path.string());
  } catch (...) {
    remove_tmp();
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    remove_tmp();
    throw std::runtime_error("cannot write " + path.string() + ": " + ec.message());
  }
}

}  // namespace ehlc::io
