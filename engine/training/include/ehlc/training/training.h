// The training stage of the paper's §I-B: run the actuator under the P regulator with a set of
// sine and triangle references of several amplitudes and frequencies, record every tick
// (y_ref, y, v, omega, omega_ref, P_l), and extract the fuzzy models from the record with the
// Wang-Mendel algorithm:
//
//   f*(y_ref, omega, v) -> y        the direct model (eq. 2, Figs. 7-8, 12)
//   g*(y, omega, v)     -> y_ref    the inverse model (eq. 4, Fig. 9); used as g*(y_ref, omega, v)
//   h*(y_ref, v, y)     -> omega    the compensator of indirect compensation (eq. 6, Fig. 22),
//                                   optionally h*(y_ref, v, y, P_l)
//
// Each input's partition spans the recorded range of its signal, widened by 5 % on each side.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ehlc/control/p_regulator.h"
#include "ehlc/control/reference.h"
#include "ehlc/fuzzy/extraction.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/plant/actuator.h"
#include "ehlc/training/closed_loop.h"

namespace ehlc::training {

struct TrainingSpec {
  std::vector<control::Reference> references;  ///< run one after another, each from rest at its start
  double seconds_per_reference = 40.0;
  double period_s = 1.0e-3;
  control::PRegulator regulator;
  std::uint64_t seed = 1;  ///< the sensor noise's (plant::Actuator's)
};

/// The training record: every reference's run, in order (t_s restarts at 0 for each).
/// Throws std::invalid_argument for an empty reference list or a non-positive duration.
std::vector<TraceRow> record_training(const plant::ActuatorParams& params, const plant::SensorNoise& noise,
                                      const TrainingSpec& spec);

/// Which relation a model describes.
enum class ModelKind : std::uint8_t { kDirect, kInverse, kCompensator, kCompensatorWithPressure };
const char* model_name(ModelKind kind) noexcept;  ///< "f*(y_ref, omega, v) -> y", ...

/// The model's inputs and its target from one record row.
std::size_t model_inputs(ModelKind kind, const TraceRow& row, std::array<double, 4>& x) noexcept;
double model_target(ModelKind kind, const TraceRow& row) noexcept;

struct ModelOptions {
  std::size_t sets = 15;  ///< fuzzy sets per input
  fuzzy::NullPolicy null_policy = fuzzy::NullPolicy::kExclude;
  /// Speed inputs (v, omega) get sets that crowd towards zero, centre_i = s_max * u_i |u_i| for
  /// u_i evenly spaced in [-1, 1]: the dead-zone and the reversals are resolved finely.
  /// False: evenly spaced like the other inputs.
  bool dense_speeds_near_zero = true;
};

/// Extracts one model from `rows`; partitions span the recorded ranges (+5 %), speeds
/// symmetric about zero. Null cells stay null (no completion here).
fuzzy::RuleBase extract_model(ModelKind kind, const std::vector<TraceRow>& rows, const ModelOptions& options,
                              fuzzy::ExtractionReport* report = nullptr);

/// RMS of (model - target) over the rows where the model is defined, and how many those are.
double model_rms_error(ModelKind kind, const fuzzy::RuleBase& model, const std::vector<TraceRow>& rows,
                       std::size_t* defined = nullptr);

}  // namespace ehlc::training
