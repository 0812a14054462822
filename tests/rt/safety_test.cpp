// The axis's safe stop (rt/safety.h) judged by what the load does: the vertical rig with +60 kg
// at mid-stroke, the P regulator with indirect compensation learning from an empty compensator,
// the rig's safety settings (io::safety_for). Each way a run ends (its last tick, a stop request,
// every watchdog's trip, a plant that is gone) is injected by a test plant, law or setpoint
// source around the real ones; then
//   (a) the events and the StopReport name the cause, and the axis ends faulted after a trip,
//       disabled otherwise;
//   (b) the command reaches the hold (kHold or kBrake) within the stop's configured time, stays
//       there, finite and within the command limit, and ends at kBrake 0;
//   (c) the valve, left on the last command, holds the load within 1 mm for 10 s of plant time;
//   (d) io::exit_code says 0, 3 or 4.
// And the faults the runtime absorbs without stopping the axis: a learner or an observer that
// throws, a stalled learner, a stalled fast thread (skipped, never caught up); and a thread
// that cannot start, before any command.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <new>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "ehlc/control/compensation.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/rt/runtime.h"

namespace ehlc::rt::safety_test {
namespace {

using control::Command;
using control::CommandMode;
using control::CompensationConfig;
using control::CompensationLaw;
using fuzzy::RuleBase;
using Record = io::CompensationRecord;
using Result = io::CompensationResult;
using Kind = AxisEvent::Kind;

constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();
constexpr std::int64_t kPeriodNs = 1'000'000;
constexpr double kPeriodS = 1e-3;
constexpr double kMid = 0.125;
constexpr control::Reference kSine{control::Reference::Shape::kSine, kMid, 0.05, 0.1};
constexpr double kHoldLimitM = 1e-3;  // (c): what the valve may let the load move in 10 s

plant::ActuatorParams loaded_rig() {
  plant::ActuatorParams p;
  p.load_mass_kg = 60;
  return p;
}

const SafetyConfig& rig_safety() {
  static const SafetyConfig s = io::safety_for(loaded_rig());
  return s;
}

std::uint64_t ticks_of(double seconds) { return static_cast<std::uint64_t>(std::ceil(seconds / kPeriodS - 1e-9)); }

using io::default_compensator;

// ---------------------------------------------------------------- what the test plant injects

// Each fault from a tick on (kNever: not at all).
struct Faults {
  enum class Frame : std::uint8_t { kNone, kNaN, kInf, kAbsurd, kPastTheEnd };
  Frame frame = Frame::kNone;         // frames of NaN, +Inf, y = 5 m and v = 100 m/s, or y at the sensor's top
  std::uint64_t frame_from = kNever;  //   from this tick
  std::uint64_t frame_ticks = 0;      //   for this many (kNever: for ever)
  std::uint64_t stale_from = kNever;  // no frame from this tick on (read_from_rt false)
  std::uint64_t gone_from = kNever;   // ended_from_rt from this tick on
  std::uint64_t held_from = kNever;   // frames say the drive holds by itself (kDriveHeld) from this tick on
  std::uint64_t busy_from = kNever;   // write_from_rt busy-waits `busy` from this tick on
  std::chrono::nanoseconds busy{0};
  std::uint64_t stall_at = kNever;  // write_from_rt sleeps `stall` once, at the first tick run from this one
  std::chrono::nanoseconds stall{0};
  std::uint64_t request_stop_at = kNever;  // write_from_rt requests a stop at this tick
  AxisControl* control = nullptr;          //   through this
};

// One command as the plant received it, with the piston as it was when the tick read its frame.
struct Written {
  std::uint64_t tick = 0;
  Command command;
  double y_m = 0.0;
  double v_m_s = 0.0;
};

void busy_wait(std::chrono::nanoseconds d) noexcept {
  const auto until = std::chrono::steady_clock::now() + d;
  while (std::chrono::steady_clock::now() < until) {
  }
}

// The simulated rig behind a plant that injects Faults and logs every command it is given, in
// storage sized before the run (the fast thread never allocates for it).
class FaultPlant final : public PlantIo {
 public:
  FaultPlant(io::SimulatedPlant& sim, const Faults& faults, std::size_t capacity)
      : sim_(sim), f_(faults), log_(capacity) {}

  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    last_read_ = tick;
    ++reads_;
    if (tick >= f_.stale_from) return false;
    (void)sim_.read_from_rt(tick, out);
    if (tick >= f_.frame_from && tick - f_.frame_from < f_.frame_ticks) corrupt(out);
    if (tick >= f_.held_from) out.drive |= control::kDriveHeld;
    return true;
  }

  void write_from_rt(std::uint64_t tick, const Command& command) noexcept override {
    const plant::Actuator::State& x = sim_.actuator().state();
    if (count_ < log_.size()) log_[count_] = {tick, command, x[plant::Actuator::kX], x[plant::Actuator::kV]};
    ++count_;
    max_y_ = std::max(max_y_, x[plant::Actuator::kX]);
    sim_.write_from_rt(tick, command);
    if (tick == f_.request_stop_at && f_.control != nullptr) f_.control->request_stop();
    if (tick >= f_.busy_from) busy_wait(f_.busy);
    if (tick >= f_.stall_at && stalled_at_ == kNever) {
      stalled_at_ = tick;
      std::this_thread::sleep_for(f_.stall);
    }
  }

  [[nodiscard]] bool ended_from_rt() const noexcept override { return reads_ > 0 && last_read_ >= f_.gone_from; }

  // After the run, on the test's thread.
  [[nodiscard]] std::span<const Written> writes() const {
    return {log_.data(), std::min<std::size_t>(count_, log_.size())};
  }
  [[nodiscard]] std::size_t write_count() const { return count_; }
  [[nodiscard]] std::uint64_t stalled_at() const { return stalled_at_; }
  [[nodiscard]] double max_y_m() const { return std::max(max_y_, sim_.actuator().state()[plant::Actuator::kX]); }

 private:
  void corrupt(control::SensorFrame& out) const noexcept {
    switch (f_.frame) {
      case Faults::Frame::kNaN:
        out.y_m = out.v_m_s = out.omega_rad_s = out.load_pressure_pa = std::numeric_limits<double>::quiet_NaN();
        break;
      case Faults::Frame::kInf:
        out.y_m = out.v_m_s = out.omega_rad_s = out.load_pressure_pa = std::numeric_limits<double>::infinity();
        break;
      case Faults::Frame::kAbsurd:
        out.y_m = 5.0;
        out.v_m_s = 100.0;
        break;
      case Faults::Frame::kPastTheEnd: out.y_m = rig_safety().sensor_position_max_m; break;  // valid, beyond the stroke
      case Faults::Frame::kNone: break;
    }
  }

  io::SimulatedPlant& sim_;
  Faults f_;
  std::vector<Written> log_;
  std::size_t count_ = 0;
  std::uint64_t last_read_ = 0;
  std::uint64_t reads_ = 0;
  std::uint64_t stalled_at_ = kNever;
  double max_y_ = -1.0;
};

// The rig's sine, or a fixed position (position only), with NaN positions for a while.
class TestSetpoints final : public SetpointSource {
 public:
  explicit TestSetpoints(std::optional<double> fixed_y_m = std::nullopt, std::uint64_t nan_from = kNever,
                         std::uint64_t nan_ticks = 0)
      : sine_(kSine, kPeriodNs), fixed_(fixed_y_m), nan_from_(nan_from), nan_ticks_(nan_ticks) {}
  control::Setpoint setpoint_from_rt(std::uint64_t tick) noexcept override {
    control::Setpoint sp = fixed_ ? control::Setpoint{*fixed_, 0.0, 0.0, false, false} : sine_.setpoint_from_rt(tick);
    if (tick >= nan_from_ && tick - nan_from_ < nan_ticks_) sp.y_m = std::numeric_limits<double>::quiet_NaN();
    return sp;
  }

 private:
  io::ReferenceSetpoints sine_;
  std::optional<double> fixed_;
  std::uint64_t nan_from_, nan_ticks_;
};

// ---------------------------------------------------------------- what the test law injects

// The paper's controller (CompensationLaw, default configuration) with faults: a NaN command at
// one tick; a learner that throws at its n-th batch; a runaway, +omega_max from a tick on while
// the axis runs (it tracks the stop's ramp and holds like the real law).
struct FaultyLaw {
  using Model = CompensationLaw::Model;
  using Sample = CompensationLaw::Sample;
  enum class Throw : std::uint8_t { kNone, kRuntimeError, kBadAlloc };

  CompensationLaw inner{CompensationConfig{}};
  std::uint64_t nan_at = kNever;
  Throw throws = Throw::kNone;
  int throw_at_batch = 0;
  std::uint64_t runaway_from = kNever;
  const AxisControl* axis = nullptr;  // the runaway's view of the axis (set the tick before)
  mutable std::atomic<int> batches{0};

  [[nodiscard]] control::Feedforward feedforward_from_rt(const control::TickInput& in, const Model& m) const noexcept {
    return inner.feedforward_from_rt(in, m);
  }
  void command_from_rt(const control::TickInput& in, const control::Feedforward& ff,
                       control::LawStep<Sample>& step) const noexcept {
    inner.command_from_rt(in, ff, step);
    if (in.tick == nan_at) step.command.omega_ref_rad_s = std::numeric_limits<double>::quiet_NaN();
    if (in.tick >= runaway_from && axis != nullptr && axis->state() == AxisState::kRunning) {
      step.command = {inner.config().regulator.limit_rad_s, CommandMode::kRun};
      step.sample.omega_ref_rad_s = step.command.omega_ref_rad_s;
    }
  }
  [[nodiscard]] Command hold_from_rt(const control::TickInput& in, const Model& m) const noexcept {
    return inner.hold_from_rt(in, m);
  }
  [[nodiscard]] bool frame_valid_from_rt(const control::SensorFrame& f) const noexcept {
    return inner.frame_valid_from_rt(f);
  }
  void restamp_from_rt(const control::TickInput& in, const control::LawStep<Sample>& held,
                       control::LawStep<Sample>& out) const noexcept {
    inner.restamp_from_rt(in, held, out);
  }
  bool learn(std::span<const Sample> batch, Model& model) const {
    const int n = ++batches;
    if (n == throw_at_batch && throws == Throw::kBadAlloc) throw std::bad_alloc();
    if (n == throw_at_batch && throws == Throw::kRuntimeError) throw std::runtime_error("the test's learner gave up");
    return inner.learn(batch, model);
  }
  void check(const Model& model) const { inner.check(model); }
};
static_assert(control::ControlLaw<FaultyLaw>);

// ---------------------------------------------------------------- the rig and a run on it

RuntimeConfig config(Mode mode, std::uint64_t ticks) {
  RuntimeConfig c;
  c.loop.mode = mode;
  c.loop.ticks = ticks;
  c.safety = rig_safety();
  // This 2-core VM overruns 1 ms ticks now and then, in runs when the other core is busy: only
  // the overrun test itself trips on them.
  if (mode == Mode::kRealtime) c.safety.overruns_trip = 1'000'000;
  return c;
}

// The loaded rig at rest at mid-stroke, where kSine starts, behind the test plant.
struct Rig {
  explicit Rig(const Faults& faults = {}, std::size_t capacity = 20000) : plant(local.plant, faults, capacity) {}
  io::LocalRig local{loaded_rig(), kSine, kPeriodNs};
  plant::Actuator& actuator = local.actuator;
  io::SimulatedPlant& sim = local.plant;
  FaultPlant plant;

  // (c): the actuator on the last command written (the valve left as it was) for `seconds` of
  // plant time; how far the piston got from where the run left it, at most.
  double hold_after_run_m(double seconds = 10.0) {
    const Command last = plant.writes().empty() ? Command{0.0, CommandMode::kBrake} : plant.writes().back().command;
    const double y0 = actuator.state()[plant::Actuator::kX];
    double moved = 0.0;
    for (std::uint64_t i = 0; i < ticks_of(seconds); ++i) {
      sim.write_from_rt(i, last);
      moved = std::max(moved, std::abs(actuator.state()[plant::Actuator::kX] - y0));
    }
    return moved;
  }
};

struct Outcome {
  Result result;
  std::vector<Record> records;
  std::vector<AxisEvent> observed;       // through RunObservers::events
  std::vector<IntervalStats> intervals;  // through RunObservers::stats
};

// Observers that throw (case 13): the record sink at its n-th record, the events observer at its first event.
// Also a stats observer that is slow once: it sleeps at its first interval.
struct Throwing {
  std::uint64_t record = kNever;
  bool event = false;
  std::chrono::milliseconds stats_stall{0};
};

Outcome run_on(Rig& rig, const FaultyLaw& law, const RuntimeConfig& c, SetpointSource* setpoints = nullptr,
               AxisControl* control = nullptr, const Throwing& throwing = {}) {
  TestSetpoints sine;
  std::vector<Record> records;
  records.reserve(c.loop.ticks + 2000);
  std::vector<AxisEvent> observed;
  std::vector<IntervalStats> intervals;
  intervals.reserve(c.loop.ticks / 100 + 10);
  RunObservers<control::CompensationSample, RuleBase> observers;
  observers.records = [&](const Record& r) {
    if (records.size() + 1 == throwing.record) throw std::runtime_error("the test's record sink is full");
    records.push_back(r);
  };
  observers.events = [&](const AxisEvent& e) {
    if (throwing.event) throw std::logic_error("the test's events observer fails");
    observed.push_back(e);
  };
  observers.stats = [&](const IntervalStats& s) {
    if (intervals.empty()) std::this_thread::sleep_for(throwing.stats_stall);
    intervals.push_back(s);
  };
  Result r =
      run(rig.plant, setpoints != nullptr ? *setpoints : sine, law, default_compensator(), c, observers, control);
  return {std::move(r), std::move(records), std::move(observed), std::move(intervals)};
}

// The live statistics of a run with intervals of `every` ticks: an interval ends at the tick
// after which the run's ticks gone by (run, or skipped after it) reach or pass a multiple of
// `every`, and at the run's end; the records say where that is. Together they cover every tick
// run, and the last one counts every tick skipped. An interval the stats ring dropped (the
// telemetry thread 16 intervals late: a stalled machine) is counted in stats_dropped, and the
// ones observed are the others, in order.
void expect_intervals(const Outcome& o, std::uint64_t ticks, std::uint64_t every) {
  std::vector<std::uint64_t> ends;
  for (std::size_t i = 0; i < o.records.size() && o.records[i].tick < ticks; ++i) {
    const std::uint64_t t = o.records[i].tick;
    const std::uint64_t skipped = i + 1 < o.records.size() ? o.records[i + 1].skipped_before : 0;
    const std::uint64_t gone = std::min(t + 1 + skipped, ticks);
    if (gone / every > t / every || gone == ticks) ends.push_back(gone);
  }
  std::vector<std::uint64_t> observed;
  std::uint64_t run = 0;
  for (const IntervalStats& s : o.intervals) {
    observed.push_back(s.ticks);
    run += s.interval_ticks;
  }
  const std::uint64_t dropped = o.result.stats_dropped;
  if (dropped == 0) {
    EXPECT_EQ(observed, ends);
    EXPECT_EQ(run, o.result.stats.wake_latency.count());
  } else {
    std::printf("  %llu of %zu intervals dropped by the stats ring: the telemetry thread was 16 late\n",
                static_cast<unsigned long long>(dropped), ends.size());
    EXPECT_EQ(observed.size() + dropped, ends.size());
    EXPECT_TRUE(std::includes(ends.begin(), ends.end(), observed.begin(), observed.end()))
        << "an interval observed that the records do not end";
    EXPECT_LT(run, o.result.stats.wake_latency.count());
  }
  ASSERT_FALSE(o.intervals.empty());
  if (dropped == 0 || o.intervals.back().ticks == ticks) {
    EXPECT_EQ(o.intervals.back().ticks, ticks);
    EXPECT_EQ(o.intervals.back().skipped_ticks, o.result.stats.skipped_ticks);
  }
}

// ---------------------------------------------------------------- the four judgements

struct Expected {
  StopCause cause = StopCause::kDone;
  std::uint64_t stop_tick = kNever;  // when the case knows it to the tick
};

const Written* write_at(std::span<const Written> writes, std::uint64_t tick) {
  const auto it = std::lower_bound(writes.begin(), writes.end(), tick,
                                   [](const Written& w, std::uint64_t t) { return w.tick < t; });
  return it != writes.end() && it->tick == tick ? &*it : nullptr;
}

// The first tick run at or after `tick` (kRealtime may skip it).
std::uint64_t first_run_from(const Rig& rig, std::uint64_t tick) {
  for (const Written& w : rig.plant.writes()) {
    if (w.tick >= tick) return w.tick;
  }
  return kNever;
}

// The soft limit trips at the first tick whose stop from the frame's speed, at the stop's
// deceleration, would end beyond the limit: not a tick late.
void expect_soft_limit_in_time(const Rig& rig, const StopReport& r) {
  const SafetyConfig& s = rig_safety();
  auto stop_at = [&](const Written& w) { return w.y_m + w.v_m_s * std::abs(w.v_m_s) / (2 * s.stop_deceleration_m_s2); };
  const Written* at = write_at(rig.plant.writes(), r.stop_tick);
  const Written* before = write_at(rig.plant.writes(), r.stop_tick - 1);
  ASSERT_NE(at, nullptr);
  ASSERT_NE(before, nullptr);
  EXPECT_GT(stop_at(*at), s.position_max_m);
  EXPECT_LE(stop_at(*before), s.position_max_m);
}

std::size_t count_events(const Outcome& o, Kind kind) {
  return static_cast<std::size_t>(std::count_if(o.result.events.begin(), o.result.events.end(),
                                                [&](const AxisEvent& e) { return e.kind == kind; }));
}

// (a) to (d) for a run that ended as `e` says; prints the case's figures.
void expect_safe_stop(const std::string& name, Rig& rig, const Outcome& o, const Expected& e) {
  SCOPED_TRACE(name);
  const StopReport& r = o.result.stop;
  const SafetyConfig& s = rig_safety();
  const bool fault = is_fault(e.cause);
  const bool gone = e.cause == StopCause::kPlantGone;
  const bool controlled = !goes_to_valve(e.cause);

  // (a) The events and the report name the cause.
  EXPECT_EQ(r.cause, e.cause) << stop_cause_name(r.cause);
  EXPECT_EQ(r.final_state, fault ? AxisState::kFaulted : AxisState::kDisabled) << axis_state_name(r.final_state);
  if (e.stop_tick != kNever) {
    EXPECT_EQ(r.stop_tick, e.stop_tick);
  }
  EXPECT_EQ(o.result.events_dropped, 0U);
  const AxisState first = gone ? AxisState::kFaulted : (controlled ? AxisState::kStopping : AxisState::kBraking);
  const auto begins = std::find_if(o.result.events.begin(), o.result.events.end(), [&](const AxisEvent& ev) {
    return ev.kind == Kind::kState && ev.from == AxisState::kRunning;
  });
  ASSERT_NE(begins, o.result.events.end()) << "no event of the axis leaving running";
  EXPECT_EQ(begins->tick, r.stop_tick);
  EXPECT_EQ(begins->to, first) << axis_state_name(begins->to);
  EXPECT_EQ(begins->cause, e.cause) << stop_cause_name(begins->cause);
  const auto ends = std::find_if(o.result.events.rbegin(), o.result.events.rend(),
                                 [](const AxisEvent& ev) { return ev.kind == Kind::kState; });
  EXPECT_EQ(ends->to, r.final_state);
  EXPECT_EQ(ends->cause, e.cause);
  const auto trip = std::find_if(o.result.events.begin(), o.result.events.end(),
                                 [](const AxisEvent& ev) { return ev.kind == Kind::kTrip; });
  if (fault && !gone) {
    ASSERT_NE(trip, o.result.events.end()) << "no trip event";
    EXPECT_EQ(trip->cause, e.cause) << stop_cause_name(trip->cause);
    EXPECT_EQ(trip->tick, r.stop_tick);
    EXPECT_EQ(count_events(o, Kind::kTrip), 1U) << "once, however long the condition lasts";
  } else {
    EXPECT_EQ(trip, o.result.events.end()) << "a trip: " << stop_cause_name(trip->cause);
  }
  if (o.result.telemetry_error.empty()) {
    ASSERT_EQ(o.observed.size(), o.result.events.size()) << "the events observer saw every event";
  }

  // (b) The command reached the hold in the configured time, stayed there and ended at kBrake 0.
  const std::span<const Written> writes = rig.plant.writes();
  ASSERT_EQ(writes.size(), rig.plant.write_count());
  ASSERT_FALSE(writes.empty());
  for (const Written& w : writes) {
    ASSERT_TRUE(std::isfinite(w.command.omega_ref_rad_s)) << "tick " << w.tick;
    ASSERT_LE(std::abs(w.command.omega_ref_rad_s), s.command_limit_rad_s) << "tick " << w.tick;
    if (w.tick < r.stop_tick) {
      ASSERT_EQ(w.command.mode, CommandMode::kRun) << "tick " << w.tick;
    }
    if (w.tick >= r.hold_tick) {
      ASSERT_NE(w.command.mode, CommandMode::kRun) << "tick " << w.tick;
    }
    if (w.tick >= r.brake_tick) {
      ASSERT_EQ(w.command.mode, CommandMode::kBrake) << "tick " << w.tick;
    }
    if (!controlled && w.tick >= r.brake_tick) {
      ASSERT_EQ(w.command.omega_ref_rad_s, 0.0) << "tick " << w.tick;
    }
  }
  EXPECT_EQ(writes.back().tick, r.last_tick);
  EXPECT_EQ(writes.back().command.mode, CommandMode::kBrake);
  EXPECT_EQ(writes.back().command.omega_ref_rad_s, 0.0);
  const std::uint64_t hold_ticks = ticks_of(s.hold_s);
  const std::uint64_t brake_ticks = ticks_of(s.brake_engage_s);
  const std::uint64_t slack = r.skipped_ticks;  // a stage may end at the first tick run after its time
  std::uint64_t ramp_bound = 0;
  double v0 = 0.0;  // the piston's speed at the stop
  if (controlled) {
    // The ramp from the frame's speed at the stop to standstill, at the stop's deceleration,
    // in ticks run (one step per tick run), and a tick each side. The frame in use when a stop
    // begins is that of the last tick run before it, which in real time may be several ticks
    // earlier (the ticks between skipped after an overrun), or the stop tick's own.
    const auto before = std::lower_bound(writes.begin(), writes.end(), r.stop_tick,
                                         [](const Written& w, std::uint64_t t) { return w.tick < t; });
    if (before != writes.begin()) v0 = std::abs(std::prev(before)->v_m_s);
    if (const Written* w = write_at(writes, r.stop_tick)) v0 = std::max(v0, std::abs(w->v_m_s));
    ramp_bound = static_cast<std::uint64_t>(std::ceil(v0 / (s.stop_deceleration_m_s2 * kPeriodS))) + 2;
    const auto ramp_ticks = static_cast<std::uint64_t>(std::count_if(
        writes.begin(), writes.end(), [&](const Written& w) { return w.tick > r.stop_tick && w.tick <= r.hold_tick; }));
    EXPECT_GE(r.hold_tick, r.stop_tick);
    EXPECT_LE(ramp_ticks, ramp_bound) << "from " << v0 << " m/s";
    EXPECT_GE(r.brake_tick - r.hold_tick, hold_ticks);
    EXPECT_LE(r.brake_tick - r.hold_tick, hold_ticks + slack);
  } else {
    const std::uint64_t at = gone ? r.stop_tick + 1 : r.stop_tick;  // plant gone: one last command after it
    EXPECT_EQ(r.hold_tick, at);
    EXPECT_EQ(r.brake_tick, at);
  }
  if (controlled) {
    // While the valve seats the hold's speed is kept (not zero: the load would sink), then 0.
    const Written* last_hold = write_at(writes, r.brake_tick - 1);
    const Written* first_brake = write_at(writes, r.brake_tick);
    ASSERT_NE(first_brake, nullptr);
    if (last_hold != nullptr && last_hold->command.mode == CommandMode::kHold) {
      EXPECT_NEAR(first_brake->command.omega_ref_rad_s, last_hold->command.omega_ref_rad_s, 1.0);
    }
  }
  EXPECT_GE(r.last_tick - r.brake_tick, gone ? 0 : brake_ticks);
  EXPECT_LE(r.last_tick - r.brake_tick, (gone ? 0 : brake_ticks) + slack);

  // (c) The valve holds the load.
  const Written* at_stop = write_at(writes, r.stop_tick);
  const Written* at_brake = write_at(writes, r.brake_tick);
  ASSERT_NE(at_stop, nullptr);
  ASSERT_NE(at_brake, nullptr);
  const double y_end = rig.actuator.state()[plant::Actuator::kX];
  const double stop_moved = y_end - at_stop->y_m;
  const double seating = y_end - at_brake->y_m;  // while the valve seats
  if (controlled) {
    // The piston follows the ramp (the law tracks it with its velocity, law.h): its travel is
    // the ramp's, v0^2 / 2a, and what the actuator's lag adds, which nothing compensates (the
    // motor and the oil: about 40 ms here; 60 ms allowed), and 0.3 mm of the hold and the
    // valve; in real time each skipped tick holds a command a period longer.
    const double ramp_m = v0 * v0 / (2.0 * s.stop_deceleration_m_s2);
    const double held_s = static_cast<double>(r.skipped_ticks) * kPeriodS;
    EXPECT_LE(std::abs(stop_moved), ramp_m + v0 * (0.060 + held_s) + 0.3e-3)
        << "the ramp " << ramp_m * 1e3 << " mm from " << v0 << " m/s";
  }
  const double held = rig.hold_after_run_m(10.0);
  EXPECT_LE(held, kHoldLimitM);
  EXPECT_TRUE(rig.actuator.holding_valve_closed());

  // (d) The exit code.
  EXPECT_EQ(io::exit_code(r), fault ? io::kExitTripped : (e.cause == StopCause::kRequested ? io::kExitStopped : 0));

  std::printf(
      "  %-36s %-19s stop at tick %5llu, hold +%3llu (bound %3llu), valve +%3llu, last +%3llu; %zu trip; "
      "piston %+.3f mm in the stop (%+.3f mm on the valve), %.4f mm in 10 s after; exit %d\n",
      name.c_str(), stop_cause_name(r.cause), static_cast<unsigned long long>(r.stop_tick),
      static_cast<unsigned long long>(r.hold_tick - r.stop_tick), static_cast<unsigned long long>(ramp_bound),
      static_cast<unsigned long long>(r.brake_tick - r.stop_tick),
      static_cast<unsigned long long>(r.last_tick - r.stop_tick), count_events(o, Kind::kTrip), 1000 * stop_moved,
      1000 * seating, 1000 * held, io::exit_code(r));
}

// ---------------------------------------------------------------- 1. done

TEST(AxisSafety, TheRunsLastTickStopsTheAxisAndTheValveHoldsTheLoad) {
  constexpr std::uint64_t kTicks = 1500;
  std::vector<Written> streams[2];
  int i = 0;
  for (const Mode mode : {Mode::kSingleThread, Mode::kLockstep}) {
    Rig rig;
    const FaultyLaw law;
    const Outcome o = run_on(rig, law, config(mode, kTicks));
    expect_safe_stop(std::string("done, ") + mode_name(mode), rig, o, {StopCause::kDone, kTicks});
    EXPECT_FALSE(o.result.ended_early);
    EXPECT_EQ(o.result.stats.ticks, kTicks);
    EXPECT_EQ(o.result.stop.tail_ticks, o.result.stop.last_tick + 1 - kTicks);
    EXPECT_EQ(rig.plant.write_count(), kTicks + o.result.stop.tail_ticks);
    EXPECT_EQ(o.records.size(), rig.plant.write_count());
    streams[i++].assign(rig.plant.writes().begin(), rig.plant.writes().end());
  }
  ASSERT_EQ(streams[0].size(), streams[1].size());
  for (std::size_t k = 0; k < streams[0].size(); ++k) {
    ASSERT_EQ(streams[0][k].command.omega_ref_rad_s, streams[1][k].command.omega_ref_rad_s) << "write " << k;
    ASSERT_EQ(streams[0][k].command.mode, streams[1][k].command.mode) << "write " << k;
  }
}

// ---------------------------------------------------------------- 2. a stop request

TEST(AxisSafety, AStopRequestedAtATickStopsTheAxisAtTheNext) {
  AxisControl control;
  Faults f;
  f.request_stop_at = 700;
  f.control = &control;
  Rig rig(f);
  const FaultyLaw law;
  const Outcome o = run_on(rig, law, config(Mode::kLockstep, 1500), nullptr, &control);
  expect_safe_stop("requested at tick 700, lockstep", rig, o, {StopCause::kRequested, 701});
  EXPECT_TRUE(o.result.ended_early);
  EXPECT_EQ(control.state(), AxisState::kDisabled);
}

// At standstill (the setpoint fixed at mid-stroke; the compensator has learnt the pump speed
// that holds the load there), the stop holds the load where it stood: the hold's speed is not
// zero (the leakage under the load), and it is kept while the valve seats.
TEST(AxisSafety, AStopAtStandstillHoldsTheLoadWhereItStood) {
  AxisControl control;
  Faults f;
  f.request_stop_at = 2500;
  f.control = &control;
  Rig rig(f);
  const FaultyLaw law;
  TestSetpoints still(kMid);
  const Outcome o = run_on(rig, law, config(Mode::kLockstep, 3000), &still, &control);
  expect_safe_stop("requested at standstill, lockstep", rig, o, {StopCause::kRequested, 2501});
  const StopReport& r = o.result.stop;
  const Written* at_stop = write_at(rig.plant.writes(), r.stop_tick);
  const Written* at_brake = write_at(rig.plant.writes(), r.brake_tick);
  ASSERT_NE(at_stop, nullptr);
  ASSERT_NE(at_brake, nullptr);
  EXPECT_LT(std::abs(at_stop->v_m_s), 1e-3);
  EXPECT_GT(at_brake->command.omega_ref_rad_s, 5.0) << "the hold speed against the leakage, kept on the valve";
  std::printf("    hold speed %.2f rad/s; the piston moved %+.3f mm from the stop to the valve's end\n",
              at_brake->command.omega_ref_rad_s, 1000 * (rig.plant.writes().back().y_m - at_stop->y_m));
  EXPECT_LT(std::abs(rig.plant.writes().back().y_m - at_stop->y_m), 0.2e-3);
}

TEST(AxisSafety, AStopRequestedFromAnotherThreadStopsARealTimeRun) {
  AxisControl control;
  Rig rig;
  const FaultyLaw law;
  // Half a second after the axis is seen running (the threads may take a while to start on a
  // busy VM), from a thread of its own.
  std::thread requester([&] {
    for (int ms = 0; ms < 5000 && control.state() != AxisState::kRunning; ++ms) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    control.request_stop();
  });
  const Outcome o = run_on(rig, law, config(Mode::kRealtime, 3000), nullptr, &control);
  requester.join();
  expect_safe_stop("requested from a thread, realtime", rig, o, {StopCause::kRequested});
  EXPECT_TRUE(o.result.ended_early);
  EXPECT_GT(o.result.stop.stop_tick, 100U);
  EXPECT_LT(o.result.stop.stop_tick, 3000U);
}

// ---------------------------------------------------------------- 3. sensor frames refused

const char* frame_name(Faults::Frame f) {
  switch (f) {
    case Faults::Frame::kNaN: return "NaN";
    case Faults::Frame::kInf: return "+Inf";
    case Faults::Frame::kAbsurd: return "absurd";
    case Faults::Frame::kPastTheEnd: return "past the end";
    case Faults::Frame::kNone: break;
  }
  return "none";
}

TEST(AxisSafety, RefusedFramesAreHeldOnceAndTripStraightToTheValveInARow) {
  constexpr std::uint64_t kTicks = 1500;
  constexpr std::uint64_t kFrom = 600;
  const std::uint64_t k = rig_safety().invalid_frames_trip;
  for (const Faults::Frame kind : {Faults::Frame::kNaN, Faults::Frame::kInf, Faults::Frame::kAbsurd}) {
    for (const std::uint64_t ticks : {std::uint64_t{1}, k, kNever}) {
      Faults f;
      f.frame = kind;
      f.frame_from = kFrom;
      f.frame_ticks = ticks;
      Rig rig(f);
      const FaultyLaw law;
      const Outcome o = run_on(rig, law, config(Mode::kLockstep, kTicks));
      const std::string name = std::string(frame_name(kind)) + " frames x " +
                               (ticks == kNever ? std::string("for ever") : std::to_string(ticks));
      const auto refused = std::find_if(o.result.events.begin(), o.result.events.end(),
                                        [](const AxisEvent& ev) { return ev.kind == Kind::kFrameRefused; });
      ASSERT_NE(refused, o.result.events.end()) << name;
      EXPECT_EQ(refused->tick, kFrom) << name;
      EXPECT_EQ(count_events(o, Kind::kFrameRefused), 1U) << name << ": the first of a run only";
      for (const Record& rec : o.records) {
        if (rec.tick >= kFrom && rec.tick < o.result.stop.stop_tick) {
          // held: the law saw the last valid frame, a position near where the piston was
          ASSERT_TRUE(std::isfinite(rec.sample.y_m) && std::abs(rec.sample.y_m - kMid) < 0.06) << name;
        }
      }
      if (ticks == 1) {
        expect_safe_stop(name, rig, o, {StopCause::kDone, kTicks});
        EXPECT_EQ(o.result.stop.frames_refused, 1U);
      } else {
        expect_safe_stop(name, rig, o, {StopCause::kSensorInvalid, kFrom + k - 1});
        EXPECT_GE(o.result.stop.frames_refused, k);
      }
    }
  }
}

// A sensor lost while the axis is already stopping (or braking): straight to the valve at zero
// speed, whatever the first cause was (there is nothing valid to hold with); a done stop that
// meets it ends faulted, and the report says why.
TEST(AxisSafety, ASensorLostDuringAStopSendsItToTheValveAtZeroSpeed) {
  const std::uint64_t k = rig_safety().invalid_frames_trip;
  // The run's stop without the fault: where its stages begin.
  StopReport done;
  {
    Rig rig;
    const FaultyLaw law;
    done = run_on(rig, law, config(Mode::kLockstep, 1500)).result.stop;
  }
  struct Case {
    const char* name;
    std::uint64_t nan_setpoints_from;  // a setpoint trip first
    std::uint64_t frames_from;
    StopCause first;  // the cause of the stop the loss meets
    StopCause cause;  // the report's in the end
  };
  for (const Case& c :
       {Case{"while stopping (setpoint trip)", 700, 715, StopCause::kSetpointInvalid, StopCause::kSetpointInvalid},
        Case{"while stopping (done)", kNever, 1505, StopCause::kDone, StopCause::kSensorInvalid},
        Case{"while braking (done)", kNever, done.brake_tick + 5, StopCause::kDone, StopCause::kSensorInvalid}}) {
    SCOPED_TRACE(c.name);
    Faults f;
    f.frame = Faults::Frame::kNaN;
    f.frame_from = c.frames_from;
    f.frame_ticks = kNever;
    Rig rig(f);
    const FaultyLaw law;
    TestSetpoints setpoints(std::nullopt, c.nan_setpoints_from, rig_safety().invalid_setpoints_trip);
    const Outcome o = run_on(rig, law, config(Mode::kLockstep, 1500), &setpoints);
    const StopReport& r = o.result.stop;
    const std::uint64_t trip_tick = c.frames_from + k - 1;
    EXPECT_EQ(r.cause, c.cause) << stop_cause_name(r.cause);
    EXPECT_EQ(r.final_state, AxisState::kFaulted);
    EXPECT_EQ(io::exit_code(r), io::kExitTripped);
    EXPECT_LT(r.stop_tick, trip_tick);
    const auto trip = std::find_if(o.result.events.begin(), o.result.events.end(), [](const AxisEvent& e) {
      return e.kind == Kind::kTrip && e.cause == StopCause::kSensorInvalid;
    });
    ASSERT_NE(trip, o.result.events.end());
    EXPECT_EQ(trip->tick, trip_tick);
    EXPECT_EQ(count_events(o, Kind::kTrip), c.first == StopCause::kDone ? 1U : 2U);
    std::uint64_t zero_from = kNever;
    for (const Written& w : rig.plant.writes()) {
      ASSERT_TRUE(std::isfinite(w.command.omega_ref_rad_s));
      if (w.tick < trip_tick) continue;
      ASSERT_EQ(w.command.mode, CommandMode::kBrake) << "tick " << w.tick;
      ASSERT_EQ(w.command.omega_ref_rad_s, 0.0) << "tick " << w.tick;
      zero_from = std::min(zero_from, w.tick);
    }
    EXPECT_EQ(zero_from, trip_tick);
    EXPECT_EQ(r.last_tick, c.first == StopCause::kDone && c.frames_from > done.brake_tick
                               ? done.last_tick
                               : trip_tick + ticks_of(rig_safety().brake_engage_s));
    const double held = rig.hold_after_run_m(10.0);
    EXPECT_LE(held, kHoldLimitM);
    std::printf(
        "  sensor lost %-30s trip at %llu, stop (%s) at %llu, valve at zero from %llu, last at %llu; "
        "%.4f mm in 10 s after\n",
        c.name, static_cast<unsigned long long>(trip_tick), stop_cause_name(c.first),
        static_cast<unsigned long long>(r.stop_tick), static_cast<unsigned long long>(zero_from),
        static_cast<unsigned long long>(r.last_tick), 1000 * held);
  }
}

// ---------------------------------------------------------------- 4. a stale sensor

TEST(AxisSafety, AStaleSensorTripsAfterItsTimeoutStraightToTheValve) {
  constexpr std::uint64_t kFrom = 500;
  Faults f;
  f.stale_from = kFrom;
  Rig rig(f);
  const FaultyLaw law;
  const Outcome o = run_on(rig, law, config(Mode::kRealtime, 1500));
  // The timeout counts the ticks run without a frame: the trip is at the one that reaches it
  // (ticks skipped after a VM overrun are not counted, so the tick number may be later).
  const std::uint64_t timeout = ticks_of(rig_safety().sensor_timeout_s);
  std::vector<std::uint64_t> stale;
  for (const Written& w : rig.plant.writes()) {
    if (w.tick >= kFrom) stale.push_back(w.tick);
  }
  ASSERT_GE(stale.size(), timeout);
  expect_safe_stop("stale from tick 500, realtime", rig, o, {StopCause::kSensorStale, stale[timeout - 1]});
  EXPECT_EQ(o.result.stats.sensor_misses, stale.size()) << "every tick run from kFrom on went without a frame";
  std::printf("    the %llu-th tick without a frame was tick %llu (%llu ticks skipped in between)\n",
              static_cast<unsigned long long>(timeout), static_cast<unsigned long long>(stale[timeout - 1]),
              static_cast<unsigned long long>(stale[timeout - 1] - kFrom + 1 - timeout));
}

// ---------------------------------------------------------------- 4b. a drive that holds by itself

TEST(AxisSafety, ADriveThatHoldsByItselfTripsStraightToTheValveInEveryMode) {
  // The plant node's command watchdog (or a drive's own fault) has closed the valve and ignores
  // commands: the controller trips at the first frame that says so, in every mode.
  constexpr std::uint64_t kFrom = 600;
  for (const Mode mode : {Mode::kSingleThread, Mode::kLockstep, Mode::kRealtime}) {
    Faults f;
    f.held_from = kFrom;
    Rig rig(f);
    const FaultyLaw law;
    const Outcome o = run_on(rig, law, config(mode, 1500));
    // Real time may skip ticks after an overrun: the trip is at the first tick run from kFrom.
    std::uint64_t first = kNever;
    for (const Written& w : rig.plant.writes()) {
      if (w.tick >= kFrom) {
        first = w.tick;
        break;
      }
    }
    ASSERT_NE(first, kNever);
    expect_safe_stop(std::string("drive held from tick 600, ") + mode_name(mode), rig, o,
                     {StopCause::kDriveHeld, first});
  }
}

// ---------------------------------------------------------------- 5. a command that is not finite

TEST(AxisSafety, ANonFiniteCommandIsNeverWrittenAndTripsStraightToTheValve) {
  for (const Mode mode : {Mode::kSingleThread, Mode::kLockstep}) {
    Rig rig;
    FaultyLaw law;
    law.nan_at = 800;
    const Outcome o = run_on(rig, law, config(mode, 1500));
    expect_safe_stop(std::string("NaN command at 800, ") + mode_name(mode), rig, o, {StopCause::kCommandInvalid, 800});
  }
}

// ---------------------------------------------------------------- 6. overruns

TEST(AxisSafety, ConsecutiveOverrunsTripAControlledStop) {
  constexpr std::uint64_t kFrom = 300;
  Faults f;
  f.busy_from = kFrom;
  f.busy = std::chrono::microseconds(1500);
  const std::uint32_t n = rig_safety().overruns_trip;
  const FaultyLaw law;
  RuntimeConfig c = config(Mode::kRealtime, 1500);
  c.safety.overruns_trip = n;
  // The product's trip at its default count: a loaded VM (ctest -j2) once overran n ticks in a
  // row of its own, at ticks 195-199, and the axis tripped there, before the test's overruns
  // began (it did what it is for). Such a run says nothing of the test's overruns: up to three.
  std::optional<Rig> rig;
  std::optional<Outcome> run;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    rig.emplace(f);
    run.emplace(run_on(*rig, law, c));
    if (run->result.stop.stop_tick + std::uint64_t{4} * n >= kFrom) break;
    std::printf("  attempt %d: the machine overran %u ticks in a row before tick %llu, the test's from %llu: again\n",
                attempt, n, static_cast<unsigned long long>(run->result.stop.stop_tick),
                static_cast<unsigned long long>(kFrom));
  }
  const Outcome& o = *run;
  // Every tick run from kFrom on overruns: the trip is at the overruns_trip-th of them at the
  // latest (earlier if the VM made the ticks just before overrun too).
  std::vector<std::uint64_t> slow;
  for (const Written& w : rig->plant.writes()) {
    if (w.tick >= kFrom) slow.push_back(w.tick);
  }
  ASSERT_GE(slow.size(), n);
  expect_safe_stop("busy 1.5 periods from 300, realtime", *rig, o, {StopCause::kOverruns});
  EXPECT_GE(o.result.stop.stop_tick + std::uint64_t{4} * n, kFrom);
  EXPECT_LE(o.result.stop.stop_tick, slow[n - 1]);
  const auto trip = std::find_if(o.result.events.begin(), o.result.events.end(),
                                 [](const AxisEvent& e) { return e.kind == Kind::kTrip; });
  ASSERT_NE(trip, o.result.events.end());
  EXPECT_EQ(trip->value, static_cast<double>(n));
  EXPECT_GE(o.result.stop.skipped_ticks, n);
}

// ---------------------------------------------------------------- 7. the soft position limits

TEST(AxisSafety, ASetpointBeyondTheSoftLimitIsLimitedToIt) {
  Rig rig;
  const FaultyLaw law;
  TestSetpoints beyond(0.30);  // past the stroke's end (0.25 m)
  const Outcome o = run_on(rig, law, config(Mode::kLockstep, 4000), &beyond);
  const double limit = rig_safety().position_max_m;
  for (const Record& rec : o.records) {
    if (rec.state == AxisState::kRunning) {
      ASSERT_LE(rec.sample.y_ref_m, limit) << "tick " << rec.tick;
    }
  }
  // The compensation learnt on the approach (h*(y_ref, v, y) from the measured speed) keeps the
  // piston going past the limited setpoint; once the stop from its speed would pass the limit,
  // the soft limit trips (it does here, at about 243 mm and 44 mm/s), and the stop ends past
  // the ramp's end: with this law, the controlled stop tracks the ramp's position only.
  const bool tripped = o.result.stop.cause == StopCause::kSoftLimit;
  expect_safe_stop("setpoint at 0.30 m", rig, o,
                   tripped ? Expected{StopCause::kSoftLimit} : Expected{StopCause::kDone, 4000});
  if (tripped) expect_soft_limit_in_time(rig, o.result.stop);
  std::printf("  the piston got to %.3f mm, the soft limit is at %.3f mm\n", 1000 * rig.plant.max_y_m(), 1000 * limit);
  EXPECT_LE(rig.plant.max_y_m(), limit + 2.5e-3);
  EXPECT_LT(rig.plant.max_y_m(), loaded_rig().stroke_m - 2e-3);
  EXPECT_GT(rig.plant.max_y_m(), limit - 1e-3);  // and it went there
}

TEST(AxisSafety, ARunawayTowardsTheEndTripsTheSoftLimitAndStopsBeforeTheEnd) {
  AxisControl control;
  Rig rig;
  FaultyLaw law;
  law.runaway_from = 100;
  law.axis = &control;
  const Outcome o = run_on(rig, law, config(Mode::kLockstep, 4000), nullptr, &control);
  expect_safe_stop("runaway from tick 100", rig, o, {StopCause::kSoftLimit});
  expect_soft_limit_in_time(rig, o.result.stop);
  const auto trip = std::find_if(o.result.events.begin(), o.result.events.end(),
                                 [](const AxisEvent& e) { return e.kind == Kind::kTrip; });
  ASSERT_NE(trip, o.result.events.end());
  const Written* at_trip = write_at(rig.plant.writes(), o.result.stop.stop_tick);
  ASSERT_NE(at_trip, nullptr);
  const double limit = rig_safety().position_max_m;
  std::printf(
      "  tripped at y = %.3f mm, v = %.1f mm/s (the stop predicted at %.3f mm); the piston got to %.3f mm; the "
      "soft limit %.3f mm, the stroke's end %.3f mm\n",
      1000 * at_trip->y_m, 1000 * at_trip->v_m_s, 1000 * trip->value, 1000 * rig.plant.max_y_m(), 1000 * limit,
      1000 * loaded_rig().stroke_m);
  EXPECT_GT(at_trip->v_m_s, 0.04);  // it was running away at speed
  EXPECT_LE(rig.plant.max_y_m(), limit + 1e-3);
  EXPECT_LT(rig.plant.max_y_m(), loaded_rig().stroke_m - 2e-3);
}

// A single frame that says the piston is past the stroke's end (valid: within the sensor's range)
// trips the soft limit; the stop starts from that frame's position. It must not send the axis
// there: the stop's ramp and hold are limited to the soft limits as setpoints are. Before, the
// ramp and the hold tracked 262.5 mm, past the stroke's end, at the full 157 rad/s for 0.3 s
// (311 ticks; this loaded piston climbs slowly and got 15 mm, a lighter or nearer one would have
// reached the end stop). Found by fuzz.SensorFrames.
TEST(AxisSafety, AFramePastTheEndTripsTheSoftLimitAndTheStopStaysWithinIt) {
  Faults f;
  f.frame = Faults::Frame::kPastTheEnd;
  f.frame_from = 1500;
  f.frame_ticks = 1;
  Rig rig(f);
  const FaultyLaw law;
  TestSetpoints near_the_end(0.22);
  const Outcome o = run_on(rig, law, config(Mode::kSingleThread, 4000), &near_the_end);
  EXPECT_EQ(o.result.stop.cause, StopCause::kSoftLimit) << stop_cause_name(o.result.stop.cause);
  EXPECT_EQ(o.result.stop.stop_tick, 1500U);
  EXPECT_EQ(o.result.stop.final_state, AxisState::kFaulted);
  const SafetyConfig& s = rig_safety();
  std::size_t beyond = 0;  // ticks whose setpoint, the stop's included, is beyond the soft limits
  for (const Record& rec : o.records) {
    const bool tracking = rec.state != AxisState::kDisabled && rec.state != AxisState::kFaulted;
    if (tracking && (rec.sample.y_ref_m > s.position_max_m || rec.sample.y_ref_m < s.position_min_m)) {
      if (beyond++ == 0)
        ADD_FAILURE() << "tick " << rec.tick << ", " << axis_state_name(rec.state) << ": y_ref " << rec.sample.y_ref_m;
    }
  }
  EXPECT_EQ(beyond, 0U);
  std::printf("  one frame at %.1f mm: the piston got to %.3f mm (the soft limit %.1f mm, the stroke's end %.1f mm)\n",
              1000 * s.sensor_position_max_m, 1000 * rig.plant.max_y_m(), 1000 * s.position_max_m,
              1000 * loaded_rig().stroke_m);
  EXPECT_LE(rig.plant.max_y_m(), s.position_max_m + 1e-3);
  EXPECT_LT(rig.plant.max_y_m(), loaded_rig().stroke_m - 2e-3);
  EXPECT_LE(rig.hold_after_run_m(10.0), kHoldLimitM);
}

// ---------------------------------------------------------------- 8. setpoints refused

TEST(AxisSafety, ANonFiniteSetpointIsHeldOnceAndTripsAControlledStopInARow) {
  constexpr std::uint64_t kFrom = 700;
  const std::uint64_t k = rig_safety().invalid_setpoints_trip;
  for (const std::uint64_t ticks : {std::uint64_t{1}, k}) {
    Rig rig;
    const FaultyLaw law;
    TestSetpoints nan(std::nullopt, kFrom, ticks);
    const Outcome o = run_on(rig, law, config(Mode::kLockstep, 1500), &nan);
    EXPECT_EQ(count_events(o, Kind::kSetpointRefused), 1U);
    EXPECT_EQ(o.result.stop.setpoints_refused, ticks);
    if (ticks == 1) {
      expect_safe_stop("NaN setpoint x 1", rig, o, {StopCause::kDone, 1500});
    } else {
      expect_safe_stop("NaN setpoints x " + std::to_string(k), rig, o, {StopCause::kSetpointInvalid, kFrom + k - 1});
    }
  }
}

// ---------------------------------------------------------------- 9. the plant gone

TEST(AxisSafety, APlantThatIsGoneGetsOneLastCommandTheValveAtZero) {
  for (const Mode mode : {Mode::kSingleThread, Mode::kLockstep}) {
    Faults f;
    f.gone_from = 900;
    Rig rig(f);
    const FaultyLaw law;
    const Outcome o = run_on(rig, law, config(mode, 1500));
    expect_safe_stop(std::string("plant gone at 900, ") + mode_name(mode), rig, o, {StopCause::kPlantGone, 900});
    EXPECT_EQ(rig.plant.write_count(), 902U);
  }
}

// ---------------------------------------------------------------- 10. a stalled fast thread

TEST(AxisSafety, AStalledFastThreadSkipsToTheNextDeadlineWithoutCatchingUp) {
  constexpr std::uint64_t kTicks = 1500;
  constexpr std::uint64_t kAt = 500;
  Faults f;
  f.stall_at = kAt;
  f.stall = std::chrono::milliseconds(50);
  Rig rig(f);
  const FaultyLaw law;
  RuntimeConfig c = config(Mode::kRealtime, kTicks);
  c.loop.stats_every_ticks = 20;  // the stall skips past two of them
  const Outcome o = run_on(rig, law, c);
  expect_intervals(o, kTicks, 20);
  expect_safe_stop("a 50 ms stall at 500, realtime", rig, o, {StopCause::kDone, first_run_from(rig, kTicks)});
  const Result& r = o.result;
  // Every tick of the run is either run (one command each) or skipped, and so is every tick of
  // the stop after it: no burst of commands makes up for the skipped ones.
  EXPECT_EQ(rig.plant.write_count(), kTicks - r.stats.skipped_ticks + r.stop.tail_ticks);
  EXPECT_EQ(rig.plant.write_count(), r.stats.wake_latency.count() + r.stop.tail_ticks);
  EXPECT_EQ(rig.plant.write_count() + r.stop.skipped_ticks, r.stop.last_tick + 1);
  EXPECT_GE(r.stats.skipped_ticks, 45U);
  const std::span<const Written> writes = rig.plant.writes();
  const std::uint64_t at = rig.plant.stalled_at();  // kAt, unless the VM made the loop skip it
  const Written* stalled = write_at(writes, at);
  ASSERT_NE(stalled, nullptr);
  const Written& next = *(stalled + 1);
  const std::uint64_t gap = next.tick - at - 1;
  const std::uint64_t spanned = r.stop.last_tick + 1;
  EXPECT_GE(gap, 45U);
  std::printf("  %llu ticks skipped after the stall (%llu in the run); %zu commands for %llu ticks\n",
              static_cast<unsigned long long>(gap), static_cast<unsigned long long>(r.stats.skipped_ticks),
              rig.plant.write_count(), static_cast<unsigned long long>(spanned));
  // Marked: the record after the gap, and an event.
  const auto after =
      std::find_if(o.records.begin(), o.records.end(), [&](const Record& rec) { return rec.tick == next.tick; });
  ASSERT_NE(after, o.records.end());
  EXPECT_EQ(after->skipped_before, gap);
  const auto event = std::find_if(o.result.events.begin(), o.result.events.end(),
                                  [&](const AxisEvent& e) { return e.kind == Kind::kTicksSkipped && e.tick == at; });
  ASSERT_NE(event, o.result.events.end());
  EXPECT_EQ(event->value, static_cast<double>(gap));
  // Every record says what was skipped before it, and the plant got one command per record.
  std::uint64_t expected = 0;
  for (const Record& rec : o.records) {
    EXPECT_EQ(rec.tick, expected + rec.skipped_before);
    expected = rec.tick + 1;
  }
  EXPECT_EQ(o.records.size(), rig.plant.write_count());
}

// A slow machine overruns thousands of times an hour: the result keeps the first
// kOverrunEventsKept overrun events and counts the rest, every other event (a trip after them)
// is kept, the observer sees them all, and the list never reallocates (it grew a soak's heap).
TEST(AxisSafety, AResultKeepsTheFirstOverrunEventsCountsTheRestAndNeverGrows) {
  RunResult<int> result(0);
  ASSERT_GE(result.events.capacity(), kEventsReserved);
  const AxisEvent* const storage = result.events.data();
  detail::EventRing ring;
  struct Observers {
    std::function<void(const AxisEvent&)> events;
  } observers;
  std::uint64_t observed = 0;
  observers.events = [&observed](const AxisEvent&) { ++observed; };
  detail::ObserverFault fault;
  constexpr std::uint64_t kOverruns = 3 * kOverrunEventsKept;
  for (std::uint64_t t = 0; t < kOverruns; ++t) {
    ASSERT_TRUE(ring.try_push({t, Kind::kTicksSkipped, AxisState::kRunning, AxisState::kRunning, {}, 2.0}));
    if (t % 32 == 31) (void)detail::drain_events(ring, result, observers, fault);
  }
  ASSERT_TRUE(
      ring.try_push({kOverruns, Kind::kTrip, AxisState::kRunning, AxisState::kStopping, StopCause::kOverruns, 10.0}));
  ASSERT_TRUE(detail::drain_events(ring, result, observers, fault));
  EXPECT_EQ(result.overrun_events, kOverruns);
  EXPECT_EQ(observed, kOverruns + 1);
  ASSERT_EQ(result.events.size(), kOverrunEventsKept + 1);
  for (std::size_t i = 0; i < kOverrunEventsKept; ++i) EXPECT_EQ(result.events[i].tick, i);
  EXPECT_EQ(result.events.back().kind, Kind::kTrip);
  EXPECT_EQ(result.events.data(), storage);
}

// A stall across the run's last tick, longer than the stop's whole tail: the loop skips past
// the tail's bound, and the stop still runs to the valve.
TEST(AxisSafety, AStallAcrossTheRunsEndStillEndsOnTheValve) {
  constexpr std::uint64_t kTicks = 500;
  Faults f;
  f.stall_at = kTicks - 10;
  f.stall = std::chrono::milliseconds(1200);
  Rig rig(f);
  const FaultyLaw law;
  RuntimeConfig c = config(Mode::kRealtime, kTicks);
  c.loop.stats_every_ticks = 100;
  const Outcome o = run_on(rig, law, c);
  expect_intervals(o, kTicks, 100);
  EXPECT_GT(o.result.stop.stop_tick, kTicks + 1000) << "the stall skipped past the tail's bound";
  expect_safe_stop("1.2 s stall at the last tick, realtime", rig, o, {StopCause::kDone, first_run_from(rig, kTicks)});
  // The run's ticks after the stall were skipped, and they count among its ticks as a skip in
  // its middle does (they did not: a run that skipped its last two read 1998 ticks of 2000).
  const Result& r = o.result;
  EXPECT_FALSE(r.ended_early);
  EXPECT_EQ(r.stats.ticks, kTicks);
  EXPECT_GE(r.stats.skipped_ticks, kTicks - 1 - rig.plant.stalled_at());
  EXPECT_EQ(r.stats.wake_latency.count() + r.stats.skipped_ticks, kTicks);
}

// A stats observer 60 intervals late: the stats ring drops the intervals it has no room for and
// counts them, and the loop never waits for it (no overrun beyond the machine's, no tick lost).
TEST(AxisSafety, ALateStatsObserverLosesIntervalsCountedAndTheLoopNeverWaits) {
  constexpr std::uint64_t kTicks = 1000;
  Rig rig;
  const FaultyLaw law;
  RuntimeConfig c = config(Mode::kRealtime, kTicks);
  c.loop.stats_every_ticks = 5;
  Throwing slow;
  slow.stats_stall = std::chrono::milliseconds(300);
  const Outcome o = run_on(rig, law, c, nullptr, nullptr, slow);
  const Result& r = o.result;
  std::printf("  %llu intervals dropped, %zu observed; %llu ticks skipped\n",
              static_cast<unsigned long long>(r.stats_dropped), o.intervals.size(),
              static_cast<unsigned long long>(r.stats.skipped_ticks));
  EXPECT_GE(r.stats_dropped, 30U) << "300 ms is 60 intervals, the ring holds 16";
  expect_intervals(o, kTicks, 5);
  EXPECT_EQ(r.stats.wake_latency.count() + r.stats.skipped_ticks, kTicks);
  EXPECT_EQ(o.records.size(), rig.plant.write_count());
}

// ---------------------------------------------------------------- 11. the learner

TEST(AxisSafety, ALearnerThatThrowsFreezesTheCompensationAndTheRunGoesOn) {
  for (const FaultyLaw::Throw kind : {FaultyLaw::Throw::kRuntimeError, FaultyLaw::Throw::kBadAlloc}) {
    for (const Mode mode : {Mode::kSingleThread, Mode::kLockstep, Mode::kRealtime}) {
      Rig rig;
      FaultyLaw law;
      law.throws = kind;
      law.throw_at_batch = 3;
      RuntimeConfig c = config(mode, 1000);
      if (mode == Mode::kRealtime) {
        // A batch with a tick skipped after an overrun is not learnt, and this VM skips ticks
        // (tens a second when the other core is busy): short batches, so that three are learnt.
        c.schedule.batch_ticks = 20;
        c.schedule.activation_lag_ticks = 20;
      }
      const Outcome o = run_on(rig, law, c);
      const std::string name = std::string(kind == FaultyLaw::Throw::kBadAlloc ? "bad_alloc" : "runtime_error") +
                               " at batch 3, " + mode_name(mode);
      expect_safe_stop(name, rig, o, {StopCause::kDone, first_run_from(rig, 1000)});
      const Result& r = o.result;
      EXPECT_NE(r.learner_error.find(kind == FaultyLaw::Throw::kBadAlloc ? "bad_alloc" : "the test's learner gave up"),
                std::string::npos)
          << r.learner_error;
      EXPECT_TRUE(r.stop.learner_degraded);
      const auto degraded = std::find_if(r.events.begin(), r.events.end(),
                                         [](const AxisEvent& e) { return e.kind == Kind::kLearnerDegraded; });
      ASSERT_NE(degraded, r.events.end());
      EXPECT_EQ(degraded->value, 1.0);
      EXPECT_EQ(law.batches.load(), 3) << "learning stopped at the batch that threw";
      // Two batches learnt, and nothing published after the one that threw. In real time a
      // batch broken by skipped ticks is published unlearnt (the last good model again), and a
      // snapshot still on its way when the fast thread sees the failure is not applied.
      EXPECT_EQ(r.snapshots_published - r.snapshots_rejected, 2U);
      if (mode == Mode::kRealtime) {
        EXPECT_LE(r.stats.snapshots_applied, r.snapshots_published);
      } else {
        EXPECT_EQ(r.stats.snapshots_applied, 2U);
      }
      // Frozen: the model the fast thread ran with did not change after the event.
      std::uint64_t version = 0;
      std::uint64_t frozen_on = kNever;
      for (const Record& rec : o.records) {
        version = std::max(version, rec.model_version);
        if (rec.tick < degraded->tick) continue;
        if (frozen_on == kNever) frozen_on = rec.model_version;
        ASSERT_EQ(rec.model_version, frozen_on) << "tick " << rec.tick;
      }
      EXPECT_LE(version, 2U);
      if (mode != Mode::kRealtime) {
        EXPECT_EQ(version, 2U);
      }
      std::printf("    degraded at tick %llu, %llu snapshots applied: %s\n",
                  static_cast<unsigned long long>(degraded->tick),
                  static_cast<unsigned long long>(r.stats.snapshots_applied), r.learner_error.c_str());
    }
  }
}

TEST(AxisSafety, AStalledLearnerFreezesTheCompensationInRealTime) {
  Rig rig;
  const FaultyLaw law;
  RuntimeConfig c = config(Mode::kRealtime, 1200);
  c.safety.learner_stall_s = 0.3;
  c.test.learner_delay = std::chrono::milliseconds(600);
  const Outcome o = run_on(rig, law, c);
  expect_safe_stop("learner 0.6 s late, stall at 0.3 s", rig, o, {StopCause::kDone, first_run_from(rig, 1200)});
  const Result& r = o.result;
  EXPECT_TRUE(r.learner_error.empty()) << r.learner_error;
  EXPECT_TRUE(r.stop.learner_degraded);
  const auto degraded = std::find_if(r.events.begin(), r.events.end(),
                                     [](const AxisEvent& e) { return e.kind == Kind::kLearnerDegraded; });
  ASSERT_NE(degraded, r.events.end());
  EXPECT_EQ(degraded->value, 2.0);
  // The first snapshot was due at 399 (batch 0..199, lag 200); the stall counts from then.
  EXPECT_GE(degraded->tick, 399U + 300U);
  // The first is published about 0.8 s in: after the stall is seen (0.7 s), unless a loaded
  // machine held the fast thread back (under TSan with a build beside it, it was applied).
  EXPECT_LE(r.stats.snapshots_applied, 1U);
  std::printf("    degraded (stalled) at tick %llu\n", static_cast<unsigned long long>(degraded->tick));
}

// ---------------------------------------------------------------- 12. a thread that cannot start

TEST(AxisSafety, AThreadThatCannotStartFailsTheRunBeforeAnyCommand) {
  struct Case {
    ThreadRole role;
    const char* name;
  };
  for (const Mode mode : {Mode::kLockstep, Mode::kRealtime}) {
    for (const Case& k : {Case{ThreadRole::kLearner, "learner"}, Case{ThreadRole::kTelemetry, "telemetry"},
                          Case{ThreadRole::kFast, "fast"}}) {
      SCOPED_TRACE(std::string(k.name) + ", " + mode_name(mode));
      Rig rig;
      const FaultyLaw law;
      RuntimeConfig c = config(mode, 1000);
      c.test.fail_thread = k.role;
      try {
        (void)run_on(rig, law, c);
        ADD_FAILURE() << "the run did not throw";
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(std::string("the ") + k.name + " thread"), std::string::npos) << e.what();
      }
      EXPECT_EQ(rig.plant.write_count(), 0U);
    }
  }
}

// A required real-time setting the kernel refuses (ThreadPlacement::require, `--require-rt`):
// here a CPU that does not exist, refused with or without privileges. The run throws before
// tick 0 and names it; without `require` the same refusal is only reported.
TEST(AxisSafety, ARefusedRequiredRealtimeSettingFailsTheRunBeforeAnyCommand) {
  for (const bool require : {true, false}) {
    SCOPED_TRACE(require ? "required" : "not required");
    Rig rig;
    const FaultyLaw law;
    RuntimeConfig c = config(Mode::kRealtime, 200);
    c.threads.fast = {.enabled = true, .fifo = false, .priority = 0, .cpu = 1000, .lock_memory = false};
    c.threads.require = require;
    try {
      const Outcome o = run_on(rig, law, c);
      EXPECT_FALSE(require) << "the run did not throw";
      EXPECT_GT(rig.plant.write_count(), 0U);
      EXPECT_NE(o.result.realtime.summary().find("NOT applied: fast thread: CPU affinity 1000"), std::string::npos)
          << o.result.realtime.summary();
    } catch (const RealtimeRefused& e) {
      EXPECT_TRUE(require) << e.what();
      EXPECT_NE(std::string(e.what()).find("CPU affinity 1000"), std::string::npos) << e.what();
      EXPECT_EQ(rig.plant.write_count(), 0U);
    }
  }
}

// ---------------------------------------------------------------- 13. an observer that throws

TEST(AxisSafety, AnObserverThatThrowsIsDroppedAndTheRunGoesOn) {
  for (const Mode mode : {Mode::kSingleThread, Mode::kLockstep, Mode::kRealtime}) {
    for (const bool records : {true, false}) {
      Rig rig;
      const FaultyLaw law;
      Throwing throwing;
      if (records) {
        throwing.record = 100;
      } else {
        throwing.event = true;
      }
      const Outcome o = run_on(rig, law, config(mode, 1000), nullptr, nullptr, throwing);
      const std::string name = std::string(records ? "record sink" : "events observer") + " throws, " + mode_name(mode);
      expect_safe_stop(name, rig, o, {StopCause::kDone, first_run_from(rig, 1000)});
      EXPECT_NE(o.result.telemetry_error.find(records ? "record sink is full" : "events observer fails"),
                std::string::npos)
          << o.result.telemetry_error;
      if (records) {  // not called again, and the events observer goes on
        EXPECT_EQ(o.records.size(), 99U);
        EXPECT_EQ(o.observed.size(), o.result.events.size());
      } else {  // the events observer not called again, and the record sink goes on
        EXPECT_TRUE(o.observed.empty());
        EXPECT_GE(o.records.size() + o.result.telemetry_ring_overflows, 1000U);
      }
      std::printf("    the observers saw %zu records and %zu of the %zu events\n", o.records.size(), o.observed.size(),
                  o.result.events.size());
    }
  }
}

}  // namespace
}  // namespace ehlc::rt::safety_test
