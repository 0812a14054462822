// The control runtime: a fast thread that runs one control tick per period (read the sensors,
// infer the compensation from the active rule-base snapshot, add the P regulator, write the
// command, hand the tick's sample on), and a slow thread that learns from the samples in
// batches and publishes rule-base snapshots through a lock-free double buffer.
//
// Logical time makes it deterministic. Batch j holds ticks [jB, (j+1)B - 1]; its snapshot
// becomes active exactly at tick (j+1)B - 1 + L (L = activation_lag_ticks >= 1). Batches that
// end before learn_from_tick are not learnt (learning switched on later, as in the paper).
//
//   kSingleThread  the reference: the same tick and learning code, in one thread, in order.
//   kLockstep      two threads; at an activation tick the fast thread waits for its snapshot,
//                  so every run is bit-identical to kSingleThread, whatever the timing.
//   kRealtime      two threads, periodic wake-ups on CLOCK_MONOTONIC; the fast thread never
//                  waits: a snapshot that arrives after its activation tick is applied at the
//                  first tick after it arrives and counted as late (a deadline miss); one due
//                  within the run that never arrives is counted late too. A tick that overruns
//                  is followed by the missed ticks back to back (counted as overruns). The
//                  learner's final rule base depends on timing here; compare commands.
// Snapshots whose activation tick lies beyond the run are not learnt or published.
//   kLegacy        the paper's serial loop (§II-C): one thread, compensation and learning once
//                  per cycle of B ticks, the compensation computed from data one cycle old and
//                  extrapolated linearly, c_n + (c_n - c_{n-1}); the P regulator still runs
//                  every tick. Compensation starts at the first cycle boundary after
//                  compensate_from_tick (up to B - 1 ticks later), as a serial loop would.
//
// The controllers (RuntimeConfig::controller; compensate = false leaves the P regulator alone):
//   kIndirect  indirect compensation (eqs. 6-7, Fig. 21): omega_ref = K_p (y_ref - y) + omega_comp,
//              omega_comp = h*(y_ref, v, y), or h*(y_ref, v, y, P_l) with load_pressure_input.
//   kDirect    direct compensation (eq. 5, Fig. 15): the inverse model in series with the
//              P-regulated actuator, y*_ref = g*(y_ref, omega, v), omega_ref = K_p (y*_ref - y).
// The learning rules (RuntimeConfig::learning_rule):
//   kMeasuredRelation  the paper's: learn the measured relation from each tick's data, for h*
//                      (y_ref, v, y) -> omega (Fig. 22), for g* (y, omega, v) -> y*_ref, the
//                      position command that was given (Fig. 9).
//   kFeedbackError     feedback-error learning [4]: the regulator's output is the model's error;
//                      h* moves along omega_p, g* along y_ref - y (engine::feedback_error_update).
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>

#include "ehlc/engine/online_learner.h"
#include "ehlc/engine/p_regulator.h"
#include "ehlc/engine/plant_experiments.h"
#include "ehlc/engine/rule_base.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/plant_io.h"
#include "ehlc/rt/realtime_setup.h"

namespace ehlc::rt {

enum class Mode : std::uint8_t { kSingleThread, kLockstep, kRealtime, kLegacy };
const char* mode_name(Mode m) noexcept;

enum class Controller : std::uint8_t { kIndirect, kDirect };
const char* controller_name(Controller c) noexcept;

enum class LearningRule : std::uint8_t { kMeasuredRelation, kFeedbackError };
const char* learning_rule_name(LearningRule r) noexcept;

/// One tick's sample, handed to the learner and to telemetry.
struct TickSample {
  std::uint64_t tick;
  double y_ref_m;
  double y_cmd_m;           ///< the P regulator's position input: y*_ref (direct), else y_ref
  double y_m;
  double v_m_s;
  double omega_rad_s;
  double load_pressure_pa;
  double omega_p_rad_s;     ///< the P regulator's part
  double omega_comp_rad_s;  ///< the compensator's part
  double omega_ref_rad_s;   ///< the command written
  double null_weight;       ///< share of the compensation resting on null rules
  std::uint64_t snapshot_version;
};

struct RuntimeConfig {
  Mode mode = Mode::kLockstep;
  std::uint64_t ticks = 10000;
  std::int64_t period_ns = 1'000'000;  ///< 1 ms; 100 us (10 kHz) works too
  std::uint32_t batch_ticks = 200;     ///< B
  std::uint32_t activation_lag_ticks = 200;  ///< L
  Controller controller = Controller::kIndirect;
  bool load_pressure_input = false;    ///< kIndirect: h* takes P_l as a fourth input
  bool compensate = true;              ///< false: the P regulator alone
  std::uint64_t compensate_from_tick = 0;  ///< the P regulator alone before this tick
  bool learn = true;
  std::uint64_t learn_from_tick = 0;
  LearningRule learning_rule = LearningRule::kMeasuredRelation;
  engine::LearningConfig learning;     ///< kMeasuredRelation
  double feedback_error_rate = 3.0e-3; ///< kFeedbackError: rate per sample
  engine::PRegulator regulator;
  double consequent_bound = 1000.0;    ///< a learnt rule beyond +-this is rejected (model units)
  std::chrono::nanoseconds injected_learner_delay{0};  ///< tests: a slow learner
  ThreadRealtimeConfig fast_thread;   ///< kRealtime: e.g. CPU 1, SCHED_FIFO 80
  ThreadRealtimeConfig slow_thread;   ///< kRealtime: e.g. CPU 0
};

struct RunResult {
  explicit RunResult(engine::RuleBase rules) : final_rules(std::move(rules)) {}
  std::uint64_t command_hash = 0;  ///< FNV-1a over every tick's command bits
  LoopStats stats;
  std::uint64_t snapshots_published = 0;
  std::uint64_t snapshots_rejected = 0;
  std::uint64_t publish_timeouts = 0;
  std::uint64_t learner_ring_overflows = 0;
  std::uint64_t telemetry_ring_overflows = 0;
  engine::RuleBase final_rules;  ///< the learner's rule base at the end
  RealtimeReport realtime;
};

/// The 2-core layout: the fast thread alone on CPU 1 at SCHED_FIFO 80 with locked memory,
/// the learner and I/O on CPU 0 with normal scheduling (used by kRealtime only).
void use_two_core_layout(RuntimeConfig& config) noexcept;

/// Called on the slow side with every sample (telemetry, recording); may be empty.
using SampleSink = std::function<void(const TickSample&)>;

/// The compensator's inputs for a tick, in the model's order (see the header comment); the
/// count is 3, or 4 with load_pressure_input. Real-time safe.
std::size_t compensator_inputs(const RuntimeConfig& c, double y_ref_m, const engine::SensorSample& s,
                               std::array<double, 4>& x) noexcept;

/// How many inputs the compensator of `config` takes.
std::size_t compensator_input_count(const RuntimeConfig& config) noexcept;

/// Throws std::invalid_argument for an invalid configuration (zero batch, lag 0, a model
/// with the wrong number of inputs, ...).
void validate(const RuntimeConfig& config, const engine::RuleBase& initial);

/// Runs `config.ticks` ticks against `plant` with the reference `reference` and the
/// compensator starting from `initial`.
RunResult run(PlantIo& plant, const engine::Reference& reference, const engine::RuleBase& initial,
              const RuntimeConfig& config, const SampleSink& sink = {});

}  // namespace ehlc::rt
