// Running a figure script of io/plots/ with Debian's Python (/usr/bin/python3 and
// python3-matplotlib, installed by setup.sh), not whatever python3 comes first on PATH.
#pragma once

#include <filesystem>

namespace ehlc::io {

/// Runs `/usr/bin/python3 script argument`; throws std::runtime_error naming the command when
/// it fails.
void run_plot_script(const std::filesystem::path& script, const std::filesystem::path& argument);

}  // namespace ehlc::io
