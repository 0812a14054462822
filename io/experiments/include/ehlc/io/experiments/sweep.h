// `ehlc sweep`: one controller over a grid of operating points. Each point is a control
// scenario of its own, the base scenario's training and controller with the point's plant
// (load, accumulator charge, oil temperature) and reference (sine or triangle, amplitude,
// frequency), run on the single-thread runtime (bit-identical to lockstep) three ways: the
// project's default (anticipation), the paper's compensator inputs h*(y_ref, v, y), and the
// default without learning (the learning gain is its steady error over the default's). The
// points run as `ehlc run` processes, one per core at a time. Output (written whole, as every
// ehlc output directory): sweep.csv, sweep.md, heatmap.png (not with plots off), and each
// point's run under points/.
#pragma once

#include <cstddef>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "ehlc/control/reference.h"

namespace ehlc::io {

/// The axes of the grid; every combination is a point.
struct SweepGrid {
  std::vector<double> load_kg{0.0, 40.0, 80.0};
  std::vector<double> accumulator_bar{32.0, 40.0};
  std::vector<double> temperature_c{25.0, 45.0};
  std::vector<control::Reference::Shape> references{control::Reference::Shape::kSine,
                                                    control::Reference::Shape::kTriangle};
  std::vector<double> amplitude_mm{50.0};
  std::vector<double> frequency_hz{0.1};

  [[nodiscard]] std::size_t points() const noexcept {
    return load_kg.size() * accumulator_bar.size() * temperature_c.size() * references.size() * amplitude_mm.size() *
           frequency_hz.size();
  }
};

/// At most this many points in a sweep (each is three runs and a training stage).
inline constexpr std::size_t kMaxSweepPoints = 1000;

struct SweepOptions {
  std::filesystem::path scenario;  ///< the base: a control scenario with [training] and [control]
  std::filesystem::path out_dir = "out/sweep";
  SweepGrid grid;
  unsigned jobs = 0;  ///< points at once; 0: one per core
  bool plots = true;
  std::filesystem::path plot_dir;  ///< io/plots (sweep_heatmap.py)
};

/// `[sweep]` of a TOML file (keys load_kg, accumulator_bar, temperature_c, reference,
/// amplitude_mm, frequency_hz, each an array) over `grid`; throws ConfigError naming the file
/// and key.
SweepGrid read_sweep_grid(const std::filesystem::path& file, SweepGrid grid);

/// Checks the grid (non-empty axes, finite values in range, at most kMaxSweepPoints points);
/// throws ConfigError naming the axis.
void check_sweep_grid(const SweepGrid& grid);

/// Runs the sweep; throws ConfigError for a bad base or grid (before anything runs) and
/// std::runtime_error when a point fails (naming it and its log).
void run_sweep(const SweepOptions& o, std::ostream& out);

}  // namespace ehlc::io
