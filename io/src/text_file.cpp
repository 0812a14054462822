// read_text_file: one reader for every configuration file, with the error naming the file;
// the atomic writes: a temporary beside the file, renamed over it.
#include "ehlc/io/text_file.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "ehlc/io/config.h"

namespace ehlc::io {

std::string read_text_file(const std::filesystem::path& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw ConfigError("cannot open " + what + " " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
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
