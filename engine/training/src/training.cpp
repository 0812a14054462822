#include "ehlc/training/training.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ehlc::training {

using namespace ehlc::fuzzy;
using control::Reference;
using plant::Actuator;
using plant::ActuatorDrift;
using plant::ActuatorParams;
using plant::SensorNoise;

std::vector<TraceRow> record_training(const ActuatorParams& params, const SensorNoise& noise,
                                      const TrainingSpec& spec) {
  if (spec.references.empty()) throw std::invalid_argument("training: no references");
  if (!(spec.seconds_per_reference > 0.0) || !(spec.period_s > 0.0)) {
    throw std::invalid_argument("training: the duration per reference and the period must be > 0");
  }
  std::vector<TraceRow> rows;
  // Each run's rows straight into the record, reserved once: no run copied, no record grown.
  rows.reserve(spec.references.size() * p_sine_rows(spec.seconds_per_reference, spec.period_s));
  for (const Reference& ref : spec.references) {
    Actuator plant(params, ActuatorDrift{}, noise, spec.seed);
    append_p_sine(plant, spec.regulator, ref, spec.seconds_per_reference, spec.period_s, rows);
  }
  return rows;
}

const char* model_name(ModelKind kind) noexcept {
  switch (kind) {
    case ModelKind::kDirect: return "f*(y_ref, omega, v) -> y";
    case ModelKind::kInverse: return "g*(y, omega, v) -> y_ref";
    case ModelKind::kCompensator: return "h*(y_ref, v, y) -> omega";
    case ModelKind::kCompensatorWithPressure: return "h*(y_ref, v, y, P_l) -> omega";
  }
  return "?";
}

std::size_t model_inputs(ModelKind kind, const TraceRow& r, std::array<double, 4>& x) noexcept {
  switch (kind) {
    case ModelKind::kDirect: x = {r.y_ref_m, r.omega_rad_s, r.v_m_s, 0.0}; return 3;
    case ModelKind::kInverse: x = {r.y_m, r.omega_rad_s, r.v_m_s, 0.0}; return 3;
    case ModelKind::kCompensator: x = {r.y_ref_m, r.v_m_s, r.y_m, 0.0}; return 3;
    case ModelKind::kCompensatorWithPressure: x = {r.y_ref_m, r.v_m_s, r.y_m, r.load_pressure_pa}; return 4;
  }
  return 0;
}

double model_target(ModelKind kind, const TraceRow& r) noexcept {
  switch (kind) {
    case ModelKind::kDirect: return r.y_m;
    case ModelKind::kInverse: return r.y_ref_m;
    case ModelKind::kCompensator:
    case ModelKind::kCompensatorWithPressure: return r.omega_rad_s;
  }
  return 0.0;
}

namespace {

constexpr const char* kInputNames[4][4] = {
    {"y_ref", "omega", "v", ""}, {"y", "omega", "v", ""}, {"y_ref", "v", "y", ""}, {"y_ref", "v", "y", "P_l"}};
constexpr const char* kOutputNames[4] = {"y", "y_ref", "omega", "omega"};

}  // namespace

RuleBase extract_model(ModelKind kind, const std::vector<TraceRow>& rows, const ModelOptions& options,
                       ExtractionReport* report) {
  const std::size_t sets = options.sets;
  if (rows.empty()) throw std::invalid_argument("extract_model: no training data");
  std::array<double, 4> x{};
  const std::size_t n = model_inputs(kind, rows.front(), x);
  std::array<double, 4> lo{};
  std::array<double, 4> hi{};
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  SampleMatrix inputs(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(n));
  Eigen::VectorXd outputs(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    (void)model_inputs(kind, rows[i], x);
    for (std::size_t j = 0; j < n; ++j) {
      inputs(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = x[j];
      lo[j] = std::min(lo[j], x[j]);
      hi[j] = std::max(hi[j], x[j]);
    }
    outputs[static_cast<Eigen::Index>(i)] = model_target(kind, rows[i]);
  }
  std::vector<Partition> partitions;
  const auto k = static_cast<std::size_t>(kind);
  for (std::size_t j = 0; j < n; ++j) {
    const std::string name = kInputNames[k][j];
    if (name == "v" || name == "omega") {
      // Symmetric about zero, so that zero speed is a set's centre (odd set counts).
      const double s_max = 1.05 * std::max({std::abs(lo[j]), std::abs(hi[j]), 1e-9});
      if (!options.dense_speeds_near_zero) {
        partitions.push_back(Partition::uniform(name, -s_max, s_max, sets));
        continue;
      }
      std::vector<double> centres(sets);
      for (std::size_t i = 0; i < sets; ++i) {
        const double u = -1.0 + 2.0 * static_cast<double>(i) / static_cast<double>(sets - 1);
        centres[i] = s_max * u * std::abs(u);
      }
      partitions.push_back(Partition::from_centres(name, std::move(centres)));
      continue;
    }
    double span = hi[j] - lo[j];
    if (!(span > 0.0)) span = std::max(1e-9, std::abs(hi[j]) * 1e-3);
    partitions.push_back(Partition::uniform(name, lo[j] - 0.05 * span, hi[j] + 0.05 * span, sets));
  }
  RuleBase rb(std::move(partitions), kOutputNames[k], options.null_policy);
  const ExtractionReport r = extract(rb, inputs, outputs, {ExtractionMethod::kWangMendel, Assignment::kAllActive});
  if (report != nullptr) *report = r;
  return rb;
}

double model_rms_error(ModelKind kind, const RuleBase& model, const std::vector<TraceRow>& rows, std::size_t* defined) {
  double sum = 0.0;
  std::size_t count = 0;
  std::array<double, 4> x{};
  for (const TraceRow& r : rows) {
    const std::size_t n = model_inputs(kind, r, x);
    const Inference inf = model.infer(std::span<const double>(x.data(), n));
    if (!inf.defined) continue;
    const double e = inf.value - model_target(kind, r);
    sum += e * e;
    ++count;
  }
  if (defined != nullptr) *defined = count;
  return count > 0 ? std::sqrt(sum / static_cast<double>(count)) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace ehlc::training
