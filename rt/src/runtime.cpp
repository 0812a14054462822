#include "ehlc/rt/runtime.h"

#include <time.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <deque>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "ehlc/rt/control_tick.h"
#include "ehlc/rt/snapshot_buffer.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::rt {
namespace {

constexpr std::size_t kRingCapacity = 16384;  // 1.6 s of samples at 10 kHz
using SampleRing = SpscRing<TickSample, kRingCapacity>;

struct Snapshot {
  engine::RuleBase rules;
  std::uint64_t version = 0;
  std::uint64_t activation_tick = 0;
};

std::int64_t now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t deadline) noexcept {
  timespec ts{};
  ts.tv_sec = deadline / 1'000'000'000;
  ts.tv_nsec = deadline % 1'000'000'000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

void hash_command(std::uint64_t& h, double command) noexcept {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &command, sizeof bits);
  for (int i = 0; i < 8; ++i) {
    h ^= (bits >> (8 * i)) & 0xffU;
    h *= 0x100000001b3ULL;
  }
}

// The slow side's learning step: learn a batch on the private rule base, validate the result,
// keep the last good one.
class BatchLearner {
 public:
  BatchLearner(const engine::RuleBase& initial, const RuntimeConfig& c)
      : config_(c), rules_(initial), last_good_(initial), learner_(c.learning) {}

  /// True when the batch was learnt and the result accepted; false: rejected, reverted.
  bool learn(const std::vector<TickSample>& batch) {
    for (const TickSample& s : batch) learn_one(s);
    for (const engine::Rule& r : rules_.rules()) {
      if (!r.is_null() && !(std::abs(r.consequent) <= config_.consequent_bound)) {
        rules_ = last_good_;
        return false;
      }
    }
    last_good_ = rules_;
    ++version_;
    return true;
  }
  [[nodiscard]] const engine::RuleBase& rules() const noexcept { return rules_; }
  [[nodiscard]] std::uint64_t version() const noexcept { return version_; }

 private:
  void learn_one(const TickSample& s) {
    const engine::SensorSample sensors{s.y_m, s.v_m_s, s.omega_rad_s, s.load_pressure_pa};
    std::array<double, 4> x{};
    const bool direct = config_.controller == Controller::kDirect;
    if (config_.learning_rule == LearningRule::kFeedbackError) {
      // The regulator's output is the model's error at the inputs it was inferred from.
      const std::size_t n = compensator_inputs(config_, s.y_ref_m, sensors, x);
      const double delta = direct ? s.y_ref_m - s.y_m : s.omega_p_rad_s;
      (void)engine::feedback_error_update(rules_, std::span<const double>(x.data(), n), delta,
                                          config_.feedback_error_rate);
      return;
    }
    if (direct) {
      // g*: the position command that took the actuator to (y, omega, v) (Fig. 9).
      x = {s.y_m, s.omega_rad_s, s.v_m_s, 0.0};
      (void)learner_.update(rules_, std::span<const double>(x.data(), 3), s.y_cmd_m);
      return;
    }
    // h*: the pump speed measured with (y_ref, v, y [, P_l]) (Fig. 22).
    const std::size_t n = compensator_inputs(config_, s.y_ref_m, sensors, x);
    (void)learner_.update(rules_, std::span<const double>(x.data(), n), s.omega_rad_s);
  }

  const RuntimeConfig& config_;
  engine::RuleBase rules_;
  engine::RuleBase last_good_;
  engine::OnlineLearner learner_;
  std::uint64_t version_ = 0;
};

bool learnt_batch(const RuntimeConfig& c, std::uint64_t batch_end) noexcept {
  return c.learn && batch_end >= c.learn_from_tick;
}

// ---- kSingleThread: the reference execution ----
RunResult run_single(PlantIo& plant, const engine::Reference& ref, const engine::RuleBase& initial,
                     const RuntimeConfig& c, const SampleSink& sink) {
  RunResult result(initial);
  ControlTick fast(c, plant, ref);
  BatchLearner learner(initial, c);
  engine::RuleBase active = initial;
  std::uint64_t active_version = 0;
  std::deque<Snapshot> pending;
  std::vector<TickSample> batch;
  batch.reserve(c.batch_ticks);
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (std::uint64_t t = 0; t < c.ticks; ++t) {
    while (!pending.empty() && pending.front().activation_tick == t) {
      active = pending.front().rules;
      active_version = pending.front().version;
      pending.pop_front();
      ++result.stats.snapshots_applied;
    }
    const std::int64_t start = now_ns();
    fast.read_from_rt(t, result.stats);
    const TickSample s = fast.write_from_rt(t, fast.compensation_from_rt(active), active_version);
    result.stats.compute.record(now_ns() - start);
    hash_command(hash, s.omega_ref_rad_s);
    if (sink) sink(s);
    batch.push_back(s);
    if ((t + 1) % c.batch_ticks == 0) {
      if (learnt_batch(c, t) && t + c.activation_lag_ticks < c.ticks) {  // not past the end
        if (!learner.learn(batch)) ++result.snapshots_rejected;
        pending.push_back({learner.rules(), learner.version(), t + c.activation_lag_ticks});
        ++result.snapshots_published;
      }
      batch.clear();
    }
  }
  result.stats.ticks = c.ticks;
  result.command_hash = hash;
  result.final_rules = learner.rules();
  return result;
}

// ---- kLegacy: the paper's serial loop with extrapolation ----
RunResult run_legacy(PlantIo& plant, const engine::Reference& ref, const engine::RuleBase& initial,
                     const RuntimeConfig& c, const SampleSink& sink) {
  RunResult result(initial);
  ControlTick fast(c, plant, ref);
  BatchLearner learner(initial, c);
  std::vector<TickSample> batch;
  batch.reserve(c.batch_ticks);
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  double c_prev = 0.0;
  double c_cur = 0.0;
  engine::Inference applied;  // the extrapolated compensation held over the cycle
  TickSample cycle_start{};   // the data the next compensation is computed from (one cycle old)
  bool have_cycle_start = false;
  bool had_comp = false;
  for (std::uint64_t t = 0; t < c.ticks; ++t) {
    const std::int64_t start = now_ns();
    fast.read_from_rt(t, result.stats);
    if (t % c.batch_ticks == 0) {
      // One serial cycle: learn from the last cycle, then compute the compensation from the
      // sample read at the previous cycle's start, and extrapolate it over the delay.
      if (!batch.empty() && learnt_batch(c, t - 1)) {
        if (!learner.learn(batch)) ++result.snapshots_rejected;
        ++result.snapshots_published;
        ++result.stats.snapshots_applied;
      }
      batch.clear();
      applied = engine::Inference{};
      if (have_cycle_start && fast.compensating()) {
        const engine::SensorSample past{cycle_start.y_m, cycle_start.v_m_s, cycle_start.omega_rad_s,
                                        cycle_start.load_pressure_pa};
        std::array<double, 4> x{};
        const std::size_t n = compensator_inputs(c, cycle_start.y_ref_m, past, x);
        const engine::Inference inf = learner.rules().infer(std::span<const double>(x.data(), n));
        if (inf.defined) {
          c_prev = had_comp ? c_cur : inf.value;  // no extrapolation from nothing
          c_cur = inf.value;
          had_comp = true;
          applied = {c_cur + (c_cur - c_prev), inf.null_weight, true};
        } else {
          had_comp = false;
          applied.null_weight = inf.null_weight;
        }
      }
    }
    const TickSample s = fast.write_from_rt(t, applied, learner.version());
    if (t % c.batch_ticks == 0) {
      cycle_start = s;
      have_cycle_start = true;
    }
    result.stats.compute.record(now_ns() - start);
    hash_command(hash, s.omega_ref_rad_s);
    if (sink) sink(s);
    batch.push_back(s);
  }
  result.stats.ticks = c.ticks;
  result.command_hash = hash;
  result.final_rules = learner.rules();
  return result;
}

// ---- kLockstep and kRealtime: two threads ----
RunResult run_threaded(PlantIo& plant, const engine::Reference& ref, const engine::RuleBase& initial,
                       const RuntimeConfig& c, const SampleSink& sink) {
  RunResult result(initial);
  const bool lockstep = c.mode == Mode::kLockstep;
  SnapshotBuffer<Snapshot> buffer(Snapshot{initial, 0, 0});
  auto learner_ring = std::make_unique<SampleRing>();
  auto telemetry_ring = std::make_unique<SampleRing>();
  std::atomic<bool> fast_done{false};  // release by the fast thread at its end, acquire by the others
  RealtimeReport fast_report;
  std::uint64_t hash = 0xcbf29ce484222325ULL;

  std::thread slow([&] {
    const RealtimeReport rep =
        lockstep ? RealtimeReport{} : apply_realtime_to_this_thread(c.slow_thread, "learner thread");
    result.realtime.applied.insert(result.realtime.applied.end(), rep.applied.begin(), rep.applied.end());
    result.realtime.not_applied.insert(result.realtime.not_applied.end(), rep.not_applied.begin(),
                                       rep.not_applied.end());
    BatchLearner learner(initial, c);
    std::vector<TickSample> batch;
    batch.reserve(c.batch_ticks);
    std::uint64_t expected = 0;
    bool broken = false;
    for (;;) {
      // Real time: once the fast loop has ended, what is left would only activate after the
      // end. Lockstep learns every batch, to end with the reference's rule base.
      // acquire: pairs with the fast thread's release store; read before the pop, so an empty
      // ring after a done flag really is the end.
      const bool done = fast_done.load(std::memory_order_acquire);
      if (!lockstep && done) break;
      const std::optional<TickSample> s = learner_ring->try_pop();
      if (!s) {
        if (done) break;
        // Lockstep runs as fast as it can; in real time the learner sleeps rather than spin,
        // leaving its core (and, on a VM, the host) quiet for the fast thread.
        if (lockstep) {
          std::this_thread::yield();
        } else {
          std::this_thread::sleep_for(std::chrono::microseconds(500));
        }
        continue;
      }
      broken = broken || s->tick != expected;  // a sample was dropped (ring overflow)
      expected = s->tick + 1;
      batch.push_back(*s);
      if ((s->tick + 1) % c.batch_ticks != 0) continue;
      if (learnt_batch(c, s->tick) && s->tick + c.activation_lag_ticks < c.ticks) {
        if (c.injected_learner_delay.count() > 0) std::this_thread::sleep_for(c.injected_learner_delay);
        if (broken || !learner.learn(batch)) ++result.snapshots_rejected;
        Snapshot* slot = nullptr;
        while ((slot = buffer.write_slot(std::chrono::milliseconds(100))) == nullptr) {
          ++result.publish_timeouts;
          if (fast_done.load(std::memory_order_acquire)) break;  // acquire: as above; the reader is gone
        }
        if (slot != nullptr) {
          slot->rules = learner.rules();
          slot->version = learner.version();
          slot->activation_tick = s->tick + c.activation_lag_ticks;
          buffer.publish();
          ++result.snapshots_published;
        }
      }
      batch.clear();
      broken = false;
    }
    result.final_rules = learner.rules();
  });

  std::thread telemetry;
  if (sink) {
    telemetry = std::thread([&] {
      for (;;) {
        const bool done = fast_done.load(std::memory_order_acquire);  // before the pop, as above
        const std::optional<TickSample> s = telemetry_ring->try_pop();
        if (s) {
          sink(*s);
          continue;
        }
        if (done) break;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    });
  }

  std::thread fast_thread([&] {
    if (!lockstep) fast_report = apply_realtime_to_this_thread(c.fast_thread, "fast thread");
    ControlTick fast(c, plant, ref);
    const std::int64_t loop_start = now_ns();
    LoopStats& stats = result.stats;
    std::int64_t deadline = now_ns() + c.period_ns;
    for (std::uint64_t t = 0; t < c.ticks; ++t) {
      std::int64_t start = 0;
      if (lockstep) {
        const bool due = t >= c.activation_lag_ticks && (t - c.activation_lag_ticks + 1) % c.batch_ticks == 0 &&
                         learnt_batch(c, t - c.activation_lag_ticks);
        if (due) {
          if (buffer.peek_from_rt() == nullptr) {
            ++stats.lockstep_waits;
            while (buffer.peek_from_rt() == nullptr) std::this_thread::yield();
          }
          // Logical time is the whole point of lockstep: a snapshot for another tick would be
          // a broken invariant, not a recoverable condition.
          if (buffer.peek_from_rt()->activation_tick != t) std::abort();
          (void)buffer.take_from_rt();
          ++stats.snapshots_applied;
        }
        start = now_ns();
      } else {
        sleep_until_ns(deadline);
        start = now_ns();
        stats.wake_latency.record(start - deadline);
        const Snapshot* next = buffer.peek_from_rt();
        if (next != nullptr && next->activation_tick <= t) {
          const std::uint64_t delay = t - next->activation_tick;
          (void)buffer.take_from_rt();
          ++stats.snapshots_applied;
          if (delay > 0) {
            ++stats.late_snapshots;
            if (delay > stats.max_snapshot_delay_ticks) stats.max_snapshot_delay_ticks = delay;
          }
        }
      }
      const Snapshot& active = buffer.current_from_rt();
      fast.read_from_rt(t, stats);
        const TickSample s = fast.write_from_rt(t, fast.compensation_from_rt(active.rules), active.version);
      if (lockstep) {
        // Lockstep is for simulation, not real time: wait rather than drop a sample.
        while (!learner_ring->try_push(s)) std::this_thread::yield();
        if (sink) {
          while (!telemetry_ring->try_push(s)) std::this_thread::yield();
        }
      } else {
        (void)learner_ring->try_push(s);
        if (sink) (void)telemetry_ring->try_push(s);
      }
      hash_command(hash, s.omega_ref_rad_s);
      const std::int64_t end = now_ns();
      stats.compute.record(end - start);
      if (!lockstep) {
        if (end > deadline + c.period_ns) ++stats.overruns;
        deadline += c.period_ns;
      }
    }
    stats.ticks = c.ticks;
    stats.loop_wall_ns = now_ns() - loop_start;
    // Snapshots due within the run that never arrived in time to be applied are late too.
    std::uint64_t due = 0;
    for (std::uint64_t end = c.batch_ticks - 1; end + c.activation_lag_ticks < c.ticks; end += c.batch_ticks) {
      due += learnt_batch(c, end) ? 1U : 0U;
    }
    if (due > stats.snapshots_applied) stats.late_snapshots += due - stats.snapshots_applied;
    // release: pairs with the acquire loads in the learner and telemetry threads, so they see
    // every sample pushed before it.
    fast_done.store(true, std::memory_order_release);
  });

  fast_thread.join();
  slow.join();
  if (telemetry.joinable()) telemetry.join();
  result.realtime.applied.insert(result.realtime.applied.end(), fast_report.applied.begin(), fast_report.applied.end());
  result.realtime.not_applied.insert(result.realtime.not_applied.end(), fast_report.not_applied.begin(),
                                     fast_report.not_applied.end());
  result.command_hash = hash;
  result.learner_ring_overflows = learner_ring->overflows();
  result.telemetry_ring_overflows = telemetry_ring->overflows();
  return result;
}

}  // namespace

const char* mode_name(Mode m) noexcept {
  switch (m) {
    case Mode::kSingleThread: return "single-thread";
    case Mode::kLockstep: return "lockstep";
    case Mode::kRealtime: return "realtime";
    case Mode::kLegacy: return "legacy";
  }
  return "?";
}

void use_two_core_layout(RuntimeConfig& c) noexcept {
  c.fast_thread = {.enabled = true, .fifo = true, .priority = 80, .cpu = 1, .lock_memory = true};
  c.slow_thread = {.enabled = true, .fifo = false, .priority = 0, .cpu = 0, .lock_memory = false};
}

const char* controller_name(Controller c) noexcept {
  return c == Controller::kDirect ? "direct" : "indirect";
}

const char* learning_rule_name(LearningRule r) noexcept {
  return r == LearningRule::kFeedbackError ? "feedback-error" : "measured-relation";
}

std::size_t compensator_input_count(const RuntimeConfig& c) noexcept {
  return c.controller == Controller::kIndirect && c.load_pressure_input ? 4 : 3;
}

std::size_t compensator_inputs(const RuntimeConfig& c, double y_ref_m, const engine::SensorSample& s,
                               std::array<double, 4>& x) noexcept {
  if (c.controller == Controller::kDirect) {
    x = {y_ref_m, s.omega_rad_s, s.v_m_s, 0.0};  // g*(y_ref, omega, v), eq. 5
    return 3;
  }
  x = {y_ref_m, s.v_m_s, s.y_m, s.load_pressure_pa};  // h*(y_ref, v, y [, P_l]), eq. 6
  return c.load_pressure_input ? 4 : 3;
}

void validate(const RuntimeConfig& c, const engine::RuleBase& initial) {
  const std::size_t inputs = compensator_input_count(c);
  if (initial.input_count() != inputs) {
    const char* model = c.controller == Controller::kDirect ? "g*(y_ref, omega, v)"
                        : c.load_pressure_input            ? "h*(y_ref, v, y, P_l)"
                                                           : "h*(y_ref, v, y)";
    throw std::invalid_argument(std::string("the compensator ") + model + " needs " + std::to_string(inputs) +
                                " inputs; the model has " + std::to_string(initial.input_count()));
  }
  if (!(c.feedback_error_rate > 0) || !std::isfinite(c.feedback_error_rate)) {
    throw std::invalid_argument("feedback_error_rate must be > 0");
  }
  if (c.period_ns < 10'000 || c.period_ns > 1'000'000'000) {
    throw std::invalid_argument("period_ns must be in [10 us, 1 s]");
  }
  if (c.batch_ticks == 0) throw std::invalid_argument("batch_ticks must be >= 1");
  if (c.activation_lag_ticks == 0) throw std::invalid_argument("activation_lag_ticks must be >= 1");
  if (c.batch_ticks + c.activation_lag_ticks > kRingCapacity / 2) {
    throw std::invalid_argument("batch_ticks + activation_lag_ticks must be at most " +
                                std::to_string(kRingCapacity / 2) + " (the sample ring's half capacity)");
  }
  if (!(c.consequent_bound > 0)) throw std::invalid_argument("consequent_bound must be > 0");
  (void)engine::OnlineLearner(c.learning);  // validates the learning configuration
}

RunResult run(PlantIo& plant, const engine::Reference& reference, const engine::RuleBase& initial,
              const RuntimeConfig& config, const SampleSink& sink) {
  validate(config, initial);
  switch (config.mode) {
    case Mode::kSingleThread: return run_single(plant, reference, initial, config, sink);
    case Mode::kLegacy: return run_legacy(plant, reference, initial, config, sink);
    case Mode::kLockstep:
    case Mode::kRealtime: return run_threaded(plant, reference, initial, config, sink);
  }
  throw std::invalid_argument("unknown runtime mode");
}

}  // namespace ehlc::rt
