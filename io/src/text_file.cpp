// read_text_file: one reader for every configuration file, with the error naming the file.
#include "ehlc/io/text_file.h"

#include <fstream>
#include <sstream>

#include "ehlc/io/config.h"

namespace ehlc::io {

std::string read_text_file(const std::filesystem::path& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw ConfigError("cannot open " + what + " " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace ehlc::io
