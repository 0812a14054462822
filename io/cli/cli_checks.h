// The checks of numeric command-line options (CLI11), one definition for `ehlc` and the bench
// programs: CLI::Range lets NaN through (every comparison with it is false), so these refuse
// every value that is not a finite number in its range. Header-only, for the programs that
// parse with CLI11 (only io/cli and the bench programs link it).
#pragma once

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

namespace ehlc::io {

/// A finite number in [min, max]; anything else is refused by CLI11 (exit 105 and up) as
/// "--seconds: 'nan' is not a finite number in [0.001, 1e+06]".
class FiniteRange : public CLI::Validator {
 public:
  FiniteRange(double min, double max) : CLI::Validator(describe(min, max)) {
    func_ = [min, max](std::string& input) -> std::string {
      const char* begin = input.c_str();
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(begin, &end);
      const bool parsed = end != begin && *end == '\0';
      if (!parsed || !std::isfinite(v) || !(v >= min && v <= max)) {
        return "'" + input + "' is not a finite number in " + interval(min, max);
      }
      return {};
    };
  }

 private:
  static std::string interval(double min, double max) {
    std::ostringstream s;
    s << "[" << min << ", " << max << "]";
    return s.str();
  }
  static std::string describe(double min, double max) { return "FINITE in " + interval(min, max); }
};

}  // namespace ehlc::io
