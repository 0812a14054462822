// The service in process (local_axis.h).
#include "ehlc/io/service/local_axis.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/simulated_plant.h"

namespace ehlc::io::service {
namespace {

// splitmix64: the k-th target's bits from (seed, k).
constexpr std::uint64_t mix(std::uint64_t x) noexcept {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27U)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31U);
}

// The simulated plant behind the boundary, with the script's end of the segment: at `stop_at`
// the fast thread asks its own axis to stop; from `lose_at` the position sensor reads NaN (the
// supervisor refuses the frames and trips on invalid_frames_trip in a row), while the commands
// still move the piston.
class ScriptedPlant final : public rt::PlantIo {
 public:
  ScriptedPlant(SimulatedPlant& plant, rt::AxisControl& axis, std::uint64_t stop_at, std::uint64_t lose_at) noexcept
      : plant_(plant), axis_(axis), stop_at_(stop_at), lose_at_(lose_at) {}
  // [rt-begin] the fast thread, every tick
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    if (tick == stop_at_) axis_.request_stop();
    const bool fresh = plant_.read_from_rt(tick, out);
    if (tick >= lose_at_) out.y_m = std::numeric_limits<double>::quiet_NaN();  // the position sensor failed
    return fresh;
  }
  void write_from_rt(std::uint64_t tick, const control::Command& c) noexcept override { plant_.write_from_rt(tick, c); }
  // [rt-end]

 private:
  SimulatedPlant& plant_;
  rt::AxisControl& axis_;
  std::uint64_t stop_at_;
  std::uint64_t lose_at_;
};

// The generator at service time: the segment's tick plus the ticks of the segments before.
class MovesSource final : public rt::SetpointSource {
 public:
  MovesSource(const SetpointMoves& moves, std::uint64_t offset, std::int64_t period_ns) noexcept
      : moves_(moves), offset_(offset), period_s_(static_cast<double>(period_ns) * 1e-9) {}
  // [rt-begin]
  control::Setpoint setpoint_from_rt(std::uint64_t tick) noexcept override {
    return moves_.at(static_cast<double>(offset_ + tick) * period_s_);
  }
  // [rt-end]

 private:
  const SetpointMoves& moves_;
  std::uint64_t offset_;
  double period_s_;
};

}  // namespace

double SetpointMoves::target(std::uint64_t k) const noexcept {
  const double u = static_cast<double>(mix(c_.seed ^ mix(k)) >> 11U) * 0x1.0p-53;
  return c_.min_m + (c_.max_m - c_.min_m) * u;
}

control::Setpoint SetpointMoves::at(double t_s) const noexcept {
  if (!(t_s > 0.0)) return {c_.start_m, 0.0, 0.0, true, true};
  const double k_real = std::floor(t_s / c_.dwell_s);
  const auto k = static_cast<std::uint64_t>(k_real);
  const double from = k == 0 ? c_.start_m : target(k - 1);
  const double to = target(k);
  const double phase = t_s - k_real * c_.dwell_s;
  if (phase >= c_.move_s) return {to, 0.0, 0.0, true, true};
  const double w = std::numbers::pi / c_.move_s;
  const double d = to - from;
  return {from + d * 0.5 * (1.0 - std::cos(w * phase)), d * 0.5 * w * std::sin(w * phase),
          d * 0.5 * w * w * std::cos(w * phase), true, true};
}

LocalServiceAxis::LocalServiceAxis(const PlantConfig& plant, const MovesConfig& moves, std::int64_t period_ns,
                                   std::vector<OperatorStep> script, PlantWrapper wrap)
    : actuator_(plant.params, plant.drift, plant.noise, plant.noise_seed),
      moves_(moves),
      period_ns_(period_ns),
      script_(std::move(script)),
      wrap_(std::move(wrap)) {
  // Every load of the script checked now, as the plant would take it: a refusal is the
  // script's error before the service starts, never the service's end between segments.
  for (const OperatorStep& s : script_) {
    if (s.kind != OperatorStep::Kind::kLoad) continue;
    plant::Actuator check(plant.params, plant.drift);
    check.set_load_mass_kg(s.kg);
  }
  actuator_.reset(moves.start_m);
}

bool LocalServiceAxis::await_enable(const std::function<void()>& beat, std::ostream& out) {
  while (next_ < script_.size()) {
    const OperatorStep& step = script_[next_];
    if (step.kind == OperatorStep::Kind::kStop || step.kind == OperatorStep::Kind::kTrip) break;  // a segment's
    ++next_;
    beat();
    if (step.kind == OperatorStep::Kind::kLoad) {
      actuator_.set_load_mass_kg(step.kg);
      out << "plant     load " << step.kg << " kg\n";
      continue;
    }
    AxisRequest r = AxisRequest::kReset;
    switch (step.kind) {
      case OperatorStep::Kind::kEnable: r = AxisRequest::kEnable; break;
      case OperatorStep::Kind::kFreeze: r = AxisRequest::kFreeze; break;
      case OperatorStep::Kind::kLearn: r = AxisRequest::kLearn; break;
      case OperatorStep::Kind::kRevert: r = AxisRequest::kRevert; break;
      default: break;
    }
    const RequestAnswer a = session_.request(r, step.kind == OperatorStep::Kind::kRevert ? step.ticks : 0);
    out << "axis      " << axis_request_name(r) << ": " << a.text << "\n";
    if (session_.enabled()) return true;
  }
  out << "axis      the operator's script has ended\n";
  return false;
}

CompensationResult LocalServiceAxis::run_segment(const Segment& s, std::ostream& out) {
  (void)out;
  std::uint64_t stop_at = UINT64_MAX;
  std::uint64_t lose_at = UINT64_MAX;
  if (next_ < script_.size()) {
    const OperatorStep& step = script_[next_];
    if (step.kind == OperatorStep::Kind::kStop) stop_at = step.ticks, ++next_;
    if (step.kind == OperatorStep::Kind::kTrip) lose_at = step.ticks, ++next_;
  }
  SimulatedPlant plant(actuator_, static_cast<double>(period_ns_) * 1e-9);
  ScriptedPlant scripted(plant, *s.axis, stop_at, lose_at);
  MovesSource setpoints(moves_, service_ticks_, period_ns_);
  session_.started();
  rt::PlantIo& boundary = wrap_ ? wrap_(scripted) : scripted;
  CompensationResult result = rt::run(boundary, setpoints, *s.law, *s.model, s.config, s.observers, s.axis);
  session_.ended(result.stop);
  service_ticks_ += result.stats.ticks + result.stop.tail_ticks;  // the plant ran the stop after the last tick too
  return result;
}

std::string LocalServiceAxis::state_text() const {
  return session_.state() == rt::AxisState::kFaulted ? session_.why_not_enabled() : "disabled";
}

}  // namespace ehlc::io::service
