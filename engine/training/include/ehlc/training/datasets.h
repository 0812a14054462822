// Generated data sets for training and checking fuzzy models without an actuator.
//
// kSmooth3: u = sin(1.5 a) + 0.5 b^2 - 0.3 a c + 0.2 c on [-1, 1]^3, a smooth benchmark.
//
// kPumpInverse: a static inverse model of a pump-driven actuator, shaped like the paper's
// compensator h*(y_ref, v, y) (eq. 6): the pump speed that produces piston speed v, plus a
// proportional correction of the position error,
//
//     omega = v / k_v + d(v) + K_p (y_ref - y)
//     d(v)  = omega_dz+ tanh(v / v_0)  for v >= 0,   omega_dz- tanh(v / v_0)  for v < 0
//
// with k_v = 3.8e-4 m/s per rad/s (3 cc/rev = 4.8e-7 m^3/rad on a 40 mm bore), dead-zone edges
// omega_dz+ = 16 rad/s (about 150 rpm, extending) and omega_dz- = 8 rad/s (about 80 rpm,
// retracting), v_0 = 2 mm/s and K_p = 200 rad/s per m. Inputs: y_ref, y in [0, 0.25] m,
// v in [-0.05, 0.05] m/s. `load_factor` scales the dead-zone and the gain 1/k_v, standing in
// for a heavier load (used to show relearning).
// It needs no simulator: the engine demo and the engine's tests and benchmarks use it where a
// smooth, known inverse is wanted (the training stage, training.h, records the simulator).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "ehlc/fuzzy/extraction.h"

namespace ehlc::training {

enum class Dataset : std::uint8_t { kSmooth3, kPumpInverse };

struct DatasetSpec {
  Dataset function = Dataset::kPumpInverse;
  std::size_t samples = 20000;
  double noise_std = 0.0;    ///< Gaussian noise added to the output, in its unit
  double load_factor = 1.0;  ///< kPumpInverse only
  std::uint64_t seed = 1;
};

struct DatasetRange {
  double min;
  double max;
};

struct GeneratedData {
  fuzzy::SampleMatrix inputs;
  Eigen::VectorXd outputs;
};

std::string_view dataset_name(Dataset d) noexcept;
/// Input names and ranges of a data set (3 inputs for both).
std::array<std::string_view, 3> dataset_inputs(Dataset d) noexcept;
std::array<DatasetRange, 3> dataset_ranges(Dataset d) noexcept;
std::string_view dataset_output(Dataset d) noexcept;

/// The noise-free function value.
double dataset_value(Dataset d, double a, double b, double c, double load_factor = 1.0) noexcept;

/// `samples` points uniform over the data set's ranges, labelled with the function plus noise.
GeneratedData generate(const DatasetSpec& spec);

}  // namespace ehlc::training
