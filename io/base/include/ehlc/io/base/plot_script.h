// Running a figure script of io/plots/ with Debian's Python (/usr/bin/python3 and
// python3-matplotlib, installed by setup.sh), not whatever python3 comes first on PATH.
#pragma once

#include <cstddef>
#include <filesystem>
#include <ostream>

namespace ehlc::io {

/// Runs `/usr/bin/python3 script argument`; throws std::runtime_error naming the command when
/// it fails.
void run_plot_script(const std::filesystem::path& script, const std::filesystem::path& argument);

/// `ehlc plot DIR`: draws DIR/<run>/figure.png from each DIR/<run>/figure.json, in name order,
/// with plot_dir/experiment_figure.py, each named on `out`. Returns how many; throws
/// std::runtime_error when DIR holds none.
std::size_t plot_run_figures(const std::filesystem::path& dir, const std::filesystem::path& plot_dir,
                             std::ostream& out);

}  // namespace ehlc::io
