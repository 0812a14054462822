#include "ehlc/training/datasets.h"

#include <cmath>
#include <stdexcept>

#include "ehlc/numeric/random.h"

namespace ehlc::training {

using fuzzy::SampleMatrix;
namespace {

constexpr double kSpeedGain = 3.8e-4;  // k_v, m/s per rad/s
constexpr double kDeadZoneExtend = 16.0;
constexpr double kDeadZoneRetract = 8.0;
constexpr double kSpeedScale = 0.002;  // v_0, m/s
constexpr double kPositionGain = 200.0;

}  // namespace

std::string_view dataset_name(Dataset d) noexcept { return d == Dataset::kSmooth3 ? "smooth3" : "pump-inverse"; }

std::array<std::string_view, 3> dataset_inputs(Dataset d) noexcept {
  if (d == Dataset::kSmooth3) return {"a", "b", "c"};
  return {"y_ref", "v", "y"};
}

std::array<DatasetRange, 3> dataset_ranges(Dataset d) noexcept {
  if (d == Dataset::kSmooth3) return {{{-1.0, 1.0}, {-1.0, 1.0}, {-1.0, 1.0}}};
  return {{{0.0, 0.25}, {-0.05, 0.05}, {0.0, 0.25}}};
}

std::string_view dataset_output(Dataset d) noexcept { return d == Dataset::kSmooth3 ? "u" : "omega"; }

double dataset_value(Dataset d, double a, double b, double c, double load_factor) noexcept {
  if (d == Dataset::kSmooth3) return std::sin(1.5 * a) + 0.5 * b * b - 0.3 * a * c + 0.2 * c;
  const double v = b;
  const double edge = (v >= 0.0 ? kDeadZoneExtend : kDeadZoneRetract) * load_factor;
  return load_factor * v / kSpeedGain + edge * std::tanh(v / kSpeedScale) + kPositionGain * (a - c);
}

GeneratedData generate(const DatasetSpec& spec) {
  if (spec.samples == 0) throw std::invalid_argument("a data set needs at least one sample");
  if (!(spec.noise_std >= 0.0) || !std::isfinite(spec.noise_std)) {
    throw std::invalid_argument("noise standard deviation must be finite and >= 0");
  }
  if (!(spec.load_factor > 0.0) || !std::isfinite(spec.load_factor)) {
    throw std::invalid_argument("load factor must be finite and > 0");
  }
  numeric::Random rng(spec.seed);
  const auto ranges = dataset_ranges(spec.function);
  GeneratedData g{SampleMatrix(static_cast<Eigen::Index>(spec.samples), 3),
                  Eigen::VectorXd(static_cast<Eigen::Index>(spec.samples))};
  for (Eigen::Index m = 0; m < g.inputs.rows(); ++m) {
    for (Eigen::Index j = 0; j < 3; ++j) {
      const DatasetRange r = ranges[static_cast<std::size_t>(j)];
      g.inputs(m, j) = rng.uniform(r.min, r.max);
    }
    const double noise = spec.noise_std > 0.0 ? spec.noise_std * rng.normal() : 0.0;
    g.outputs[m] =
        dataset_value(spec.function, g.inputs(m, 0), g.inputs(m, 1), g.inputs(m, 2), spec.load_factor) + noise;
  }
  return g;
}

}  // namespace ehlc::training
