// Fuzzing the plant boundary: sensor frames from a seeded generator (or from libFuzzer's bytes)
// that mix the simulated rig's own frames with hostile ones (NaN, +-Inf, huge, denormal,
// negative, at and just beyond the sensor ranges, signals flagged missing, frames that never
// come, sequence numbers repeated or out of order, plant clocks that jump) are served through
// rt::PlantIo to the real control tick and learner: rt::run in Mode::kSingleThread (one thread,
// so a failure reproduces from its seed) with CompensationLaw learning, the project's and the
// paper's rules, indirect and direct compensation and the P regulator alone.
//
// Checked at every tick, against docs/runtime.md rather than against the supervisor's code:
//   - the command written is finite, within SafetyConfig::command_limit_rad_s, the one the
//     tick's record carries, and of the kind its state commands (running and stopping kRun,
//     enabling and holding kHold, braking kBrake, disabled and faulted kBrake 0); from a trip
//     that goes to the valve on, kBrake 0; states change only along the diagram's arrows;
//   - a frame is used only when it is valid (every signal the law needs flagged and finite,
//     every flagged position and speed within the sensor ranges); otherwise the last valid one
//     is held (the tick's sample shows the frame in use, bit for bit);
//   - the trips, each at its tick, and no others: "sensor invalid" at the invalid_frames_trip-th
//     refused frame since the last valid one (before the first valid frame every tick without one
//     counts), "drive held" at the first frame that says so, "soft position limit" at the first
//     running tick whose stop from the frame in use would end beyond the soft limits; never
//     "command not finite" (the law computes nothing non-finite from frames it accepts);
//   - the stop: its cause and tick, faulted after a trip, the refused frames counted;
//   - every published snapshot (RunObservers::snapshots) and the final model: every consequent
//     finite, every learnt one within the law's consequent_bound.
// The first failure is kept with the run's seed and the tick, which is all a reproduction needs.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "ehlc/control/compensation.h"
#include "ehlc/control/reference.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/numeric/random.h"
#include "ehlc/rt/runtime.h"

namespace ehlc::fuzz {

// ---------------------------------------------------------------- where the choices come from

/// The generator's decisions: a seeded generator, or a fuzzer's bytes (all zeros once they run
/// out, and zero always means "the rig's own frame", so a short input is mostly valid frames).
class Choices {
 public:
  explicit Choices(std::uint64_t seed) noexcept : rng_(seed) {}
  explicit Choices(std::span<const std::uint8_t> bytes) noexcept : rng_(0), bytes_(bytes), from_bytes_(true) {}

  /// Uniform in [0, n), n > 0 (from bytes: the next one or two bytes, modulo n).
  std::uint64_t below(std::uint64_t n) noexcept {
    if (!from_bytes_) return rng_.below(n);
    std::uint64_t v = take();
    if (n > 256) v = (v << 8U) | take();
    return v % n;
  }
  /// True with probability about num / den.
  bool chance(std::uint64_t num, std::uint64_t den) noexcept { return below(den) < num; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept {
    if (!from_bytes_) return rng_.uniform(lo, hi);
    return lo + (hi - lo) * static_cast<double>(below(1U << 16U)) / 65536.0;
  }

 private:
  std::uint64_t take() noexcept { return at_ < bytes_.size() ? bytes_[at_++] : 0U; }
  numeric::Random rng_;
  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = 0;
  bool from_bytes_ = false;
};

// ---------------------------------------------------------------- one run's set-up

/// The laws a run may drive, each with learning on.
enum class LawKind : std::uint8_t {
  kIndirectRecency,        ///< the project's default: h*(y_ref, v, y) by a recency-weighted mean
  kIndirectTableLookup,    ///< the paper's: Wang's table look-up online
  kIndirectFeedbackError,  ///< h* by feedback error
  kIndirectLoadPressure,   ///< h*(y_ref, v, y, P_l): P_l is needed too
  kDirectFeedbackError,    ///< the project's direct compensation, g*(y_ref, omega, v)
  kDirectRecency,          ///< g* learning the measured relation
  kPOnly,                  ///< the P regulator alone (needs only y; learns anyway)
};
inline constexpr int kLawKinds = 7;

inline const char* law_kind_name(LawKind k) noexcept {
  switch (k) {
    case LawKind::kIndirectRecency: return "indirect/recency-mean";
    case LawKind::kIndirectTableLookup: return "indirect/table-lookup";
    case LawKind::kIndirectFeedbackError: return "indirect/feedback-error";
    case LawKind::kIndirectLoadPressure: return "indirect+P_l/recency-mean";
    case LawKind::kDirectFeedbackError: return "direct/feedback-error";
    case LawKind::kDirectRecency: return "direct/recency-mean";
    case LawKind::kPOnly: return "p-only";
  }
  return "?";
}

/// The longest run of a libFuzzer input (and of a crash file replayed).
inline constexpr std::uint64_t kFuzzerMaxTicks = 3000;

/// What a run is: drawn first from its choices.
struct RunSetup {
  LawKind law = LawKind::kIndirectRecency;
  bool tight_bound = false;            ///< a consequent bound the hostile frames can exceed (batches refused)
  double load_kg = 0.0;                ///< on the rig
  double start_y_m = 0.125;            ///< the piston at tick 0
  double amplitude_m = 0.05;           ///< the sine's, about mid-stroke (beyond the soft limits: setpoints limited)
  double frequency_hz = 0.5;           ///<
  std::uint64_t ticks = 4000;          ///< the run's length (the stop's tail comes after it)
  std::uint32_t batch = 200;           ///< learning batch B
  std::uint32_t lag = 200;             ///< activation lag L
  std::uint32_t hostile = 100;         ///< per 10 000 ticks, frames that are not the rig's own
  std::uint32_t burst_max = 1;         ///< a hostile episode lasts 1 .. burst_max ticks
  std::uint32_t held_per_million = 0;  ///< frames that say the drive holds the load
};

inline RunSetup draw_setup(Choices& c, std::uint64_t max_ticks) {
  RunSetup s;
  s.law = static_cast<LawKind>(c.below(kLawKinds));
  s.tight_bound = c.chance(1, 4);
  s.load_kg = c.chance(1, 2) ? 60.0 : 0.0;
  s.start_y_m = 0.125 + c.uniform(-0.01, 0.01);  // near the sine's start
  // Setpoints the rig can follow (at most 0.08 m/s, a quarter of its top speed); beyond the
  // soft limits sometimes, where they are limited to them.
  s.amplitude_m = c.uniform(0.0, 0.13);
  s.frequency_hz = c.uniform(0.02, std::max(0.05, 0.08 / (2.0 * 3.14159 * (s.amplitude_m + 1e-3))));
  s.ticks = max_ticks / 2 + c.below(max_ticks / 2 + 1);
  constexpr std::uint32_t kBatches[] = {200, 50, 100, 20};
  constexpr std::uint32_t kLags[] = {200, 1, 50, 400};
  s.batch = kBatches[c.below(4)];
  s.lag = kLags[c.below(4)];
  // Mostly few: a frame beyond the soft limits (a lie within the sensor range) ends the run.
  constexpr std::uint32_t kHostile[] = {0, 3, 10, 30, 100, 300, 1000, 9000};
  s.hostile = kHostile[c.below(8)];
  constexpr std::uint32_t kBursts[] = {1, 3, 4, 5, 8};
  s.burst_max = kBursts[c.below(5)];
  s.held_per_million = c.chance(1, 8) ? 200 : 0;
  return s;
}

inline control::CompensationConfig law_config(const RunSetup& s) {
  control::CompensationConfig c;
  switch (s.law) {
    case LawKind::kIndirectRecency: break;
    case LawKind::kIndirectTableLookup: c.learning_rule = control::LearningRule::kTableLookup; break;
    case LawKind::kIndirectFeedbackError: c.learning_rule = control::LearningRule::kFeedbackError; break;
    case LawKind::kIndirectLoadPressure: c.load_pressure_input = true; break;
    case LawKind::kDirectFeedbackError:
      c.topology = control::Topology::kDirect;
      c.learning_rule = control::LearningRule::kFeedbackError;
      break;
    case LawKind::kDirectRecency: c.topology = control::Topology::kDirect; break;
    case LawKind::kPOnly: c.topology = control::Topology::kPOnly; break;
  }
  const bool direct = c.topology == control::Topology::kDirect;
  // h* concludes a pump speed (rad/s), g* a position (m): a bound the rig's own frames keep
  // within, and hostile ones, at the sensor ranges' edges, do not.
  if (s.tight_bound) c.consequent_bound = direct ? 0.2 : 120.0;
  return c;
}

/// The empty model the law learns everything into.
inline fuzzy::RuleBase empty_model(const RunSetup& s) {
  using fuzzy::Partition;
  if (s.law == LawKind::kDirectFeedbackError || s.law == LawKind::kDirectRecency) {
    return fuzzy::RuleBase({Partition::uniform("y_ref", 0.0, 0.25, 11), Partition::uniform("omega", -160.0, 160.0, 11),
                            Partition::uniform("v", -0.05, 0.05, 11)},
                           "y_cmd");
  }
  std::vector<Partition> in = {Partition::uniform("y_ref", 0.0, 0.25, 15), Partition::uniform("v", -0.05, 0.05, 15),
                               Partition::uniform("y", 0.0, 0.25, 15)};
  if (s.law == LawKind::kIndirectLoadPressure) in.push_back(Partition::uniform("P_l", -4.0e6, 4.0e6, 5));
  return fuzzy::RuleBase(std::move(in), "omega");
}

// ---------------------------------------------------------------- the frames

/// One tick's frame as served, and what docs/runtime.md says of it.
struct Served {
  std::uint64_t tick = 0;
  bool fresh = false;       ///< read_from_rt returned true
  bool valid = false;       ///< docs: the law's signals flagged and finite, flagged ones in range
  bool drive_held = false;  ///< the frame says the drive holds the load
  bool hostile = false;     ///< not the rig's own frame as measured
  control::SensorFrame frame;
};

/// The law's needed signals (CompensationLaw::frame_valid_from_rt's documentation).
inline std::uint32_t needed_signals(const control::CompensationConfig& c) noexcept {
  std::uint32_t n = control::kSignalPosition;
  if (c.topology != control::Topology::kPOnly) n |= control::kSignalVelocity | control::kSignalMotorSpeed;
  if (c.topology == control::Topology::kIndirect && c.load_pressure_input) n |= control::kSignalLoadPressure;
  return n;
}

/// docs/runtime.md's "sensor invalid": a signal the law needs missing or not finite, or a flagged
/// position or speed out of the sensor ranges. Written out here, not taken from the supervisor.
inline bool documented_valid(const control::SensorFrame& f, std::uint32_t needed, const rt::SafetyConfig& s) noexcept {
  if ((f.valid & needed) != needed) return false;
  const double values[] = {f.y_m, f.v_m_s, f.omega_rad_s, f.load_pressure_pa, f.accumulator_pa, f.temperature_c};
  for (std::uint32_t bit = 0; bit < 6; ++bit) {
    if ((needed & (1U << bit)) != 0 && !std::isfinite(values[bit])) return false;
  }
  const bool y_in = f.y_m >= s.sensor_position_min_m && f.y_m <= s.sensor_position_max_m;
  const bool v_in = std::abs(f.v_m_s) <= s.sensor_speed_max_m_s;
  const bool w_in = std::abs(f.omega_rad_s) <= s.sensor_motor_speed_max_rad_s;
  if ((f.valid & control::kSignalPosition) != 0 && !y_in) return false;
  if ((f.valid & control::kSignalVelocity) != 0 && !v_in) return false;
  if ((f.valid & control::kSignalMotorSpeed) != 0 && !w_in) return false;
  return true;
}

/// The simulated rig behind a plant that serves hostile frames now and then, and keeps the
/// tick's frame and command for the checks (single-threaded: read after each tick).
class FuzzPlant final : public rt::PlantIo {
 public:
  FuzzPlant(io::SimulatedPlant& sim, Choices& choices, const RunSetup& setup, const rt::SafetyConfig& safety,
            std::uint32_t needed) noexcept
      : sim_(sim), c_(choices), setup_(setup), s_(safety), needed_(needed) {}

  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    served_ = {};
    served_.tick = tick;
    (void)sim_.read_from_rt(tick, out);
    if (burst_left_ == 0 && setup_.hostile > 0 && c_.below(10000) < setup_.hostile) {
      burst_left_ = 1 + static_cast<std::uint32_t>(c_.below(setup_.burst_max));
    }
    bool fresh = true;
    if (burst_left_ > 0) {
      --burst_left_;
      served_.hostile = true;
      fresh = corrupt(out);
    }
    if (c_.chance(1, 16)) scramble_sequence(out);  // rt looks at neither: valid frames too
    if (setup_.held_per_million > 0 && c_.below(1'000'000) < setup_.held_per_million) {
      out.drive |= control::kDriveHeld;
    }
    served_.fresh = fresh;
    served_.frame = out;
    served_.valid = fresh && documented_valid(out, needed_, s_);
    served_.drive_held = fresh && (out.drive & control::kDriveHeld) != 0;
    last_sequence_ = out.sequence;
    ++frames_;
    return fresh;
  }

  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override {
    written_tick_ = tick;
    written_ = command;
    ++commands_;
    // The rig gets what it can take: a command checked below, so a bad one is reported, not simulated.
    control::Command safe = command;
    if (!std::isfinite(safe.omega_ref_rad_s)) safe = {0.0, control::CommandMode::kBrake};
    sim_.write_from_rt(tick, safe);
  }

  [[nodiscard]] const Served& served() const noexcept { return served_; }
  [[nodiscard]] std::uint64_t written_tick() const noexcept { return written_tick_; }
  [[nodiscard]] const control::Command& written() const noexcept { return written_; }
  [[nodiscard]] std::uint64_t frames() const noexcept { return frames_; }
  [[nodiscard]] std::uint64_t commands() const noexcept { return commands_; }

 private:
  // A hostile value for a signal whose range is [lo, hi].
  double hostile_value(double measured, double lo, double hi) noexcept {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    switch (c_.below(16)) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return -std::numeric_limits<double>::quiet_NaN();
      case 2: return kInf;
      case 3: return -kInf;
      case 4: return std::numeric_limits<double>::max();
      case 5: return -1e300;
      case 6: return std::numeric_limits<double>::denorm_min();
      case 7: return -std::numeric_limits<double>::denorm_min() * 3.0;
      case 8: return -std::abs(measured) - 1e-3;                   // negative
      case 9: return hi;                                           // at the range's edge: valid
      case 10: return lo;                                          //
      case 11: return std::nextafter(hi, kInf);                    // just beyond it
      case 12: return std::nextafter(lo, -kInf);                   //
      case 13: return c_.uniform(lo, hi);                          // a lie within the range
      case 14: return measured * (1.0 + c_.uniform(-1e-9, 1e-9));  // nearly the truth
      default: return 0.0;
    }
  }

  // Corrupts the rig's frame; false: no frame at all this tick.
  bool corrupt(control::SensorFrame& f) noexcept {
    const std::uint64_t kind = c_.below(8);
    if (kind == 0) return false;  // missing
    if (kind == 1) {              // flags: a signal, all, or unknown bits
      switch (c_.below(4)) {
        case 0: f.valid &= ~(1U << c_.below(6)); break;
        case 1: f.valid = 0; break;
        case 2: f.valid = 0xffffffffU; break;
        default: f.valid &= ~(1U << c_.below(3)); break;
      }
      if (c_.chance(1, 2)) return true;  // flags alone, values as measured
    }
    const double y_lo = s_.sensor_position_min_m, y_hi = s_.sensor_position_max_m;
    const double v_hi = s_.sensor_speed_max_m_s, w_hi = s_.sensor_motor_speed_max_rad_s;
    const std::uint64_t n = 1 + c_.below(3);
    for (std::uint64_t i = 0; i < n; ++i) {
      switch (c_.below(6)) {
        case 0: f.y_m = hostile_value(f.y_m, y_lo, y_hi); break;
        case 1: f.v_m_s = hostile_value(f.v_m_s, -v_hi, v_hi); break;
        case 2: f.omega_rad_s = hostile_value(f.omega_rad_s, -w_hi, w_hi); break;
        case 3: f.load_pressure_pa = hostile_value(f.load_pressure_pa, -1e8, 1e8); break;
        case 4: f.accumulator_pa = hostile_value(f.accumulator_pa, 0.0, 1e8); break;
        default: f.temperature_c = hostile_value(f.temperature_c, -40.0, 150.0); break;
      }
    }
    if (c_.chance(1, 8)) f.drive |= 0xfffffffeU;  // drive bits rt does not know: not "held"
    return true;
  }

  // Repeated, out of order, wrapped sequence numbers and a plant clock that jumps.
  void scramble_sequence(control::SensorFrame& f) noexcept {
    switch (c_.below(5)) {
      case 0: f.sequence = last_sequence_; break;                                             // repeated
      case 1: f.sequence = last_sequence_ > 7 ? last_sequence_ - 1 - c_.below(7) : 0; break;  // back
      case 2: f.sequence = std::numeric_limits<std::uint64_t>::max() - c_.below(2); break;
      case 3: f.plant_time_ns = std::numeric_limits<std::int64_t>::min(); break;
      default: f.plant_time_ns = -f.plant_time_ns; break;
    }
  }

  io::SimulatedPlant& sim_;
  Choices& c_;
  const RunSetup& setup_;
  const rt::SafetyConfig& s_;
  std::uint32_t needed_;
  std::uint32_t burst_left_ = 0;
  std::uint64_t last_sequence_ = 0;
  Served served_;
  std::uint64_t written_tick_ = std::numeric_limits<std::uint64_t>::max();
  control::Command written_;
  std::uint64_t frames_ = 0;
  std::uint64_t commands_ = 0;
};

// ---------------------------------------------------------------- the figures

struct Figures {
  std::uint64_t runs = 0;
  std::uint64_t frames = 0;               ///< served (read_from_rt calls), the stop's tail included
  std::uint64_t frames_hostile = 0;       ///< not the rig's own
  std::uint64_t frames_missing = 0;       ///< read_from_rt false
  std::uint64_t frames_refused = 0;       ///< fresh but invalid, as documented (and as counted)
  std::uint64_t hostile_valid = 0;        ///< hostile but valid (in range, finite): used
  std::uint64_t commands = 0;             ///< checked: finite, within the limit, of their state's kind
  std::uint64_t commands_limit_hit = 0;   ///< |command| at the limit
  std::uint64_t snapshots = 0;            ///< published snapshots checked
  std::uint64_t snapshots_refused = 0;    ///< of those, republished after a refused batch
  std::uint64_t rules_checked = 0;        ///< learnt consequents checked against the bound
  std::uint64_t non_finite = 0;           ///< commands or consequents not finite: must stay 0
  std::uint64_t out_of_limit = 0;         ///< commands beyond the limit, consequents beyond the bound: 0
  std::array<std::uint64_t, 16> stops{};  ///< by StopCause
  std::array<std::uint64_t, 16> trips{};  ///< trip events by StopCause
  std::array<std::uint64_t, kLawKinds> law_runs{};

  void add(const Figures& o) {
    runs += o.runs;
    frames += o.frames;
    frames_hostile += o.frames_hostile;
    frames_missing += o.frames_missing;
    frames_refused += o.frames_refused;
    hostile_valid += o.hostile_valid;
    commands += o.commands;
    commands_limit_hit += o.commands_limit_hit;
    snapshots += o.snapshots;
    snapshots_refused += o.snapshots_refused;
    rules_checked += o.rules_checked;
    non_finite += o.non_finite;
    out_of_limit += o.out_of_limit;
    for (std::size_t i = 0; i < stops.size(); ++i) stops[i] += o.stops[i];
    for (std::size_t i = 0; i < trips.size(); ++i) trips[i] += o.trips[i];
    for (std::size_t i = 0; i < law_runs.size(); ++i) law_runs[i] += o.law_runs[i];
  }
};

/// A run's outcome: its figures, and its first failure ("" when none), with the tick.
struct RunOutcome {
  Figures figures;
  std::string failure;
  std::uint64_t failure_tick = 0;
  RunSetup setup;
};

// ---------------------------------------------------------------- the checks

/// The axis's documented states and what each commands (docs/runtime.md's diagram).
inline bool mode_fits(rt::AxisState s, const control::Command& c) noexcept {
  using control::CommandMode;
  switch (s) {
    case rt::AxisState::kRunning:
    case rt::AxisState::kStopping: return c.mode == CommandMode::kRun;
    case rt::AxisState::kEnabling:
    case rt::AxisState::kHolding: return c.mode == CommandMode::kHold;
    case rt::AxisState::kBraking: return c.mode == CommandMode::kBrake;
    case rt::AxisState::kDisabled:
    case rt::AxisState::kFaulted: return c.mode == CommandMode::kBrake && c.omega_ref_rad_s == 0.0;
  }
  return false;
}

/// The diagram's arrows, one of them.
inline bool arrow(rt::AxisState from, rt::AxisState to) noexcept {
  using S = rt::AxisState;
  switch (from) {
    case S::kDisabled: return to == S::kEnabling || to == S::kRunning || to == S::kBraking || to == S::kFaulted;
    case S::kEnabling: return to == S::kRunning || to == S::kBraking;
    case S::kRunning: return to == S::kStopping || to == S::kBraking || to == S::kFaulted;
    case S::kStopping: return to == S::kHolding || to == S::kBraking;
    case S::kHolding: return to == S::kBraking;
    case S::kBraking: return to == S::kDisabled || to == S::kFaulted;
    case S::kFaulted: return false;
  }
  return false;
}

/// Whether one tick may take the axis from `from` to `to`: along the diagram's arrows (a tick
/// may pass more than one: a stop from standstill is running, stopping and holding in one tick).
inline bool transition_allowed(rt::AxisState from, rt::AxisState to) noexcept {
  if (from == to) return true;
  constexpr int kStates = 7;
  bool reached[kStates] = {};
  reached[static_cast<int>(from)] = true;
  for (int round = 0; round < kStates; ++round) {
    for (int a = 0; a < kStates; ++a) {
      for (int b = 0; b < kStates; ++b) {
        if (reached[a] && arrow(static_cast<rt::AxisState>(a), static_cast<rt::AxisState>(b))) reached[b] = true;
      }
    }
  }
  return reached[static_cast<int>(to)];
}

/// Bitwise equality: a held frame's values come back exactly, NaN (in a signal the law does not
/// need) included.
inline bool same_bits(double a, double b) noexcept { return std::memcmp(&a, &b, sizeof a) == 0; }

/// docs/runtime.md's trips, predicted tick by tick from the frames served and the axis's state.
class TripOracle {
 public:
  TripOracle(const rt::SafetyConfig& s, std::uint64_t run_ticks) noexcept : s_(s), run_ticks_(run_ticks) {}

  /// The trips expected at this tick, in the order the tick meets them; `before` is the state
  /// the previous tick left. Updates the frame in use.
  void tick(const Served& f, rt::AxisState before, std::vector<rt::StopCause>& trips) {
    trips.clear();
    if (f.fresh && f.drive_held) expect(rt::StopCause::kDriveHeld, trips);
    if (f.valid) {
      refused_ = 0;
      in_use_ = f.frame;
      have_frame_ = true;
    } else if (f.fresh || !have_frame_) {
      if (f.fresh) ++refused_frames_;
      if (++refused_ >= s_.invalid_frames_trip) expect(rt::StopCause::kSensorInvalid, trips);
    }
    // The soft limits, while running: not on the tick the axis enables (it was disabled), nor
    // once this tick's trips or the run's end have stopped it.
    if (before == rt::AxisState::kRunning && trips.empty() && f.tick < run_ticks_ && s_.soft_limits) {
      const bool v_ok = (in_use_.valid & control::kSignalVelocity) != 0 && std::isfinite(in_use_.v_m_s);
      const double v = v_ok ? in_use_.v_m_s : 0.0;
      const double stop_at = in_use_.y_m + v * std::abs(v) / (2.0 * s_.stop_deceleration_m_s2);
      if (stop_at > s_.position_max_m || stop_at < s_.position_min_m) expect(rt::StopCause::kSoftLimit, trips);
    }
  }

  [[nodiscard]] const control::SensorFrame& in_use() const noexcept { return in_use_; }
  [[nodiscard]] std::uint64_t refused_frames() const noexcept { return refused_frames_; }

 private:
  void expect(rt::StopCause c, std::vector<rt::StopCause>& trips) {
    const std::uint32_t bit = 1U << static_cast<std::uint32_t>(c);
    if ((tripped_ & bit) != 0) return;  // each cause trips once
    tripped_ |= bit;
    trips.push_back(c);
  }

  const rt::SafetyConfig& s_;
  std::uint64_t run_ticks_;
  std::uint64_t refused_ = 0;
  std::uint64_t refused_frames_ = 0;
  std::uint32_t tripped_ = 0;
  bool have_frame_ = false;
  control::SensorFrame in_use_{};
};

/// Runs one run from `choices` (its setup first, then every frame) and checks it. max_ticks
/// bounds the run's length (a trip ends it earlier).
inline RunOutcome fuzz_run(Choices& choices, std::uint64_t max_ticks) {
  RunOutcome out;
  out.setup = draw_setup(choices, max_ticks);
  const RunSetup& setup = out.setup;
  Figures& fig = out.figures;
  fig.runs = 1;
  fig.law_runs[static_cast<std::size_t>(setup.law)] = 1;
  auto fail = [&out](std::uint64_t tick, const std::string& what) {
    if (!out.failure.empty()) return;
    out.failure = what;
    out.failure_tick = tick;
  };

  plant::ActuatorParams params;
  params.load_mass_kg = setup.load_kg;
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kSingleThread;
  c.loop.ticks = setup.ticks;
  c.schedule.batch_ticks = setup.batch;
  c.schedule.activation_lag_ticks = setup.lag;
  c.safety = io::safety_for(params);
  const rt::SafetyConfig& s = c.safety;
  const control::CompensationConfig lc = law_config(setup);
  const control::CompensationLaw law(lc);
  const double bound = lc.consequent_bound;

  plant::Actuator actuator(params);
  actuator.reset(setup.start_y_m);
  io::SimulatedPlant sim(actuator, static_cast<double>(c.loop.period_ns) * 1e-9);
  FuzzPlant plant(sim, choices, setup, s, needed_signals(lc));
  const control::Reference sine{control::Reference::Shape::kSine, 0.125, setup.amplitude_m, setup.frequency_hz};
  io::ReferenceSetpoints setpoints(sine, c.loop.period_ns);

  TripOracle oracle(s, setup.ticks);
  std::vector<rt::StopCause> tick_trips;
  std::deque<std::pair<std::uint64_t, rt::StopCause>> expected_trips;  // predicted, not yet reported
  std::uint64_t first_trip_tick = 0;
  rt::StopCause first_trip = rt::StopCause::kNone;
  rt::StopCause first_valve_trip = rt::StopCause::kNone;
  std::uint64_t valve_from = std::numeric_limits<std::uint64_t>::max();  // kBrake 0 from this tick
  rt::AxisState before = rt::AxisState::kDisabled;

  auto check_model = [&](const fuzzy::RuleBase& m, std::uint64_t tick, const char* what) {
    for (const fuzzy::Rule& r : m.rules()) {
      if (!std::isfinite(r.consequent) || !std::isfinite(r.weight)) {
        ++fig.non_finite;
        fail(tick, std::string(what) + ": a consequent or weight not finite");
      } else if (!r.is_null()) {
        ++fig.rules_checked;
        if (!(std::abs(r.consequent) <= bound)) {
          ++fig.out_of_limit;
          fail(tick, std::string(what) + ": consequent " + std::to_string(r.consequent) + " beyond the bound " +
                         std::to_string(bound));
        }
      }
    }
  };

  rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> observers;
  observers.records = [&](const io::CompensationRecord& rec) {
    const std::uint64_t t = rec.tick;
    const Served& f = plant.served();
    if (f.tick != t || plant.written_tick() != t) fail(t, "the record is not of the tick served");
    ++fig.frames;
    if (f.hostile) ++fig.frames_hostile;
    if (!f.fresh) ++fig.frames_missing;
    if (f.fresh && !f.valid) ++fig.frames_refused;
    if (f.hostile && f.valid) ++fig.hostile_valid;
    // The command.
    const control::Command& cmd = plant.written();
    ++fig.commands;
    if (!std::isfinite(cmd.omega_ref_rad_s)) {
      ++fig.non_finite;
      fail(t, "command not finite");
    } else if (!(std::abs(cmd.omega_ref_rad_s) <= s.command_limit_rad_s)) {
      ++fig.out_of_limit;
      fail(t, "command " + std::to_string(cmd.omega_ref_rad_s) + " beyond the limit");
    }
    if (std::abs(cmd.omega_ref_rad_s) == s.command_limit_rad_s) ++fig.commands_limit_hit;
    if (!same_bits(cmd.omega_ref_rad_s, rec.command.omega_ref_rad_s) || cmd.mode != rec.command.mode) {
      fail(t, "the record's command is not the one written");
    }
    if (!mode_fits(rec.state, cmd)) {
      fail(t, std::string("command mode ") + std::to_string(static_cast<int>(cmd.mode)) + " (" +
                  std::to_string(cmd.omega_ref_rad_s) + " rad/s) in state " + rt::axis_state_name(rec.state));
    }
    // What the law tracked (the setpoint, or the stop's ramp and hold): never beyond the soft
    // limits, where the axis is never to be sent (disabled and faulted command the valve at 0).
    const bool tracking = rec.state != rt::AxisState::kDisabled && rec.state != rt::AxisState::kFaulted;
    if (tracking && s.soft_limits &&
        !(rec.sample.y_ref_m >= s.position_min_m && rec.sample.y_ref_m <= s.position_max_m)) {
      ++fig.out_of_limit;
      fail(t, "the axis is sent beyond the soft limits: y_ref " + std::to_string(rec.sample.y_ref_m) + " m in state " +
                  rt::axis_state_name(rec.state));
    }
    if (!transition_allowed(before, rec.state)) {
      fail(t, std::string("state ") + rt::axis_state_name(before) + " -> " + rt::axis_state_name(rec.state));
    }
    // The frame: used only when valid, else the last valid one held.
    oracle.tick(f, before, tick_trips);
    const control::SensorFrame& in_use = oracle.in_use();
    if (!same_bits(rec.sample.y_m, in_use.y_m) || !same_bits(rec.sample.v_m_s, in_use.v_m_s) ||
        !same_bits(rec.sample.omega_rad_s, in_use.omega_rad_s) ||
        !same_bits(rec.sample.load_pressure_pa, in_use.load_pressure_pa)) {
      fail(t, f.valid ? "a valid frame was not used" : "a refused frame was used (or the last valid one not held)");
    }
    // The trips this tick must report, and what they command.
    for (const rt::StopCause cause : tick_trips) {
      expected_trips.emplace_back(t, cause);
      if (first_trip == rt::StopCause::kNone) {
        first_trip = cause;
        first_trip_tick = t;
      }
      if (rt::goes_to_valve(cause) && first_valve_trip == rt::StopCause::kNone) {
        first_valve_trip = cause;
        valve_from = t;
      }
    }
    if (t >= valve_from && !(cmd.mode == control::CommandMode::kBrake && cmd.omega_ref_rad_s == 0.0)) {
      fail(t, std::string("after the trip ") + rt::stop_cause_name(first_valve_trip) +
                  " the command is not the valve at 0");
    }
    before = rec.state;
  };
  observers.events = [&](const rt::AxisEvent& e) {
    if (e.kind != rt::AxisEvent::Kind::kTrip) return;
    ++fig.trips[static_cast<std::size_t>(e.cause) & 15U];
    if (expected_trips.empty()) {
      fail(e.tick, std::string("an undocumented trip: ") + rt::stop_cause_name(e.cause));
      return;
    }
    const auto [tick, cause] = expected_trips.front();
    expected_trips.pop_front();
    if (tick != e.tick || cause != e.cause) {
      fail(e.tick, std::string("trip ") + rt::stop_cause_name(e.cause) + " at tick " + std::to_string(e.tick) +
                       "; documented: " + rt::stop_cause_name(cause) + " at tick " + std::to_string(tick));
    }
  };
  observers.snapshots = [&](const rt::SnapshotInfo& info, const fuzzy::RuleBase& m) {
    ++fig.snapshots;
    if (!info.accepted) ++fig.snapshots_refused;
    check_model(m, info.activation_tick, "snapshot");
  };

  const io::CompensationResult r = rt::run(plant, setpoints, law, empty_model(setup), c, observers, nullptr);
  const std::uint64_t end = r.stop.last_tick;
  if (!r.telemetry_error.empty()) fail(end, "an observer threw: " + r.telemetry_error);
  if (!r.learner_error.empty()) fail(end, "the learner threw: " + r.learner_error);
  check_model(r.final_model, end, "the final model");
  if (!expected_trips.empty()) {
    fail(expected_trips.front().first,
         std::string("documented trip not reported: ") + rt::stop_cause_name(expected_trips.front().second));
  }
  // The stop: a trip before the run's last tick is its cause; otherwise done, which a trip that
  // goes to the valve in the stop's tail turns into a fault.
  rt::StopCause cause = rt::StopCause::kDone;
  std::uint64_t stop_tick = setup.ticks;
  if (first_trip != rt::StopCause::kNone && first_trip_tick < setup.ticks) {
    cause = first_trip;
    stop_tick = first_trip_tick;
  } else if (first_valve_trip != rt::StopCause::kNone) {
    cause = first_valve_trip;
  }
  if (r.stop.cause != cause || r.stop.stop_tick != stop_tick) {
    fail(end, std::string("stopped by ") + rt::stop_cause_name(r.stop.cause) + " at tick " +
                  std::to_string(r.stop.stop_tick) + "; documented: " + rt::stop_cause_name(cause) + " at tick " +
                  std::to_string(stop_tick));
  }
  const rt::AxisState final_state = rt::is_fault(cause) ? rt::AxisState::kFaulted : rt::AxisState::kDisabled;
  if (r.stop.final_state != final_state) {
    fail(end,
         std::string("ended ") + rt::axis_state_name(r.stop.final_state) + ", not " + rt::axis_state_name(final_state));
  }
  if (r.stop.frames_refused != oracle.refused_frames()) {
    fail(end, "frames refused: " + std::to_string(r.stop.frames_refused) + ", documented " +
                  std::to_string(oracle.refused_frames()));
  }
  if (r.events_dropped != 0) fail(end, "events dropped");
  if (plant.frames() != fig.frames || plant.commands() != fig.commands) fail(end, "a tick without its record");
  fig.stops[static_cast<std::size_t>(r.stop.cause) & 15U] = 1;
  return out;
}

}  // namespace ehlc::fuzz
