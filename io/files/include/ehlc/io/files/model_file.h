// Saved rule bases (.ehlc) for `ehlc model`: what one holds, and its conversion to fuzzylite's
// FLL.
#pragma once

#include <cstddef>
#include <filesystem>
#include <iosfwd>
#include <string>

#include "ehlc/control/compensation.h"
#include "ehlc/fuzzy/rule_base.h"

namespace ehlc::io {

/// The most a rule-base file may hold: 512 MiB (a grid of fuzzy::kMaxCells rules is 256 MiB).
inline constexpr std::size_t kModelFileMaxBytes = std::size_t{512} << 20;

/// A saved rule base, read only from a regular file of at most kModelFileMaxBytes (a FIFO would
/// block the loader, /dev/zero never end); throws ConfigError naming `what` and the file, or
/// the loader's errors.
fuzzy::RuleBase load_model_file(const std::filesystem::path& path, const std::string& what);

/// Checks a rule base given as the compensator of `law` (`ehlc control --model`) against it:
/// the number and names of its inputs and its output (h*(y_ref, v, y) -> omega, h* with P_l,
/// g*(y, omega, v) -> y_ref, as the training stage names them: g.ehlc is not h*), and every
/// rule within the law's consequent bound (beyond it every learnt batch would be refused, and
/// learning never happen). Throws ConfigError naming `what`, what the model holds and what the
/// compensator takes. The P regulator alone takes any model (it never uses it).
void check_compensator_model(const control::CompensationLaw& law, const fuzzy::RuleBase& model,
                             const std::string& what);

/// Prints the file's format version, output, input partitions, and its rules: learnt,
/// interpolated and null, and the range of their consequents. Throws the loader's errors.
void describe_model_file(const std::filesystem::path& path, std::ostream& out);

/// Writes the rule base as FLL (the engine named after the file's stem) to `fll_path`, or to
/// `out` when it is empty or "-"; says on `log` what it wrote. Throws std::runtime_error naming
/// a file it cannot write.
void export_model_fll(const std::filesystem::path& path, const std::filesystem::path& fll_path, std::ostream& out,
                      std::ostream& log);

}  // namespace ehlc::io
