// Saved rule bases (.ehlc) for `ehlc model`: what one holds, and its conversion to fuzzylite's
// FLL.
#pragma once

#include <filesystem>
#include <iosfwd>

namespace ehlc::io {

/// Prints the file's format version, output, input partitions, and its rules: learnt,
/// interpolated and null, and the range of their consequents. Throws the loader's errors.
void describe_model_file(const std::filesystem::path& path, std::ostream& out);

/// Writes the rule base as FLL (the engine named after the file's stem) to `fll_path`, or to
/// `out` when it is empty or "-"; says on `log` what it wrote. Throws std::runtime_error naming
/// a file it cannot write.
void export_model_fll(const std::filesystem::path& path, const std::filesystem::path& fll_path, std::ostream& out,
                      std::ostream& log);

}  // namespace ehlc::io
