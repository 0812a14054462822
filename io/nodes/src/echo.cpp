#include "ehlc/io/nodes/echo.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <ostream>
#include <stdexcept>
#include <system_error>
#include <type_traits>

#include "ehlc/io/dds/api.h"
#include "ehlc/io/dds/topics.h"
#include "ehlc/io/dds/transport.h"

namespace ehlc::io::dds {
namespace {

using ordered_json = nlohmann::ordered_json;

Member integer(const char* name, std::int64_t v) { return {name, v}; }
Member count(const char* name, std::uint64_t v) { return {name, v}; }
Member real(const char* name, double v) { return {name, v}; }
Member flag(const char* name, bool v) { return {name, v}; }
// A C string of a sample; Cyclone gives null for none.
Member text(const char* name, const char* v) { return {name, std::string_view(v != nullptr ? v : "")}; }

template <typename E, std::size_t N>
Member enumerator(const char* name, E v, const std::array<const char*, N>& names) {
  const auto i = static_cast<std::int64_t>(v);
  return {name,
          EnumValue{i >= 0 && i < static_cast<std::int64_t>(N) ? names[static_cast<std::size_t>(i)] : nullptr, i}};
}

// The enumerators of idl/ehlc.idl, in their order (their values are 0, 1, 2...).
const std::array<const char*, 3> kCommandModes = {"COMMAND_RUN", "COMMAND_HOLD", "COMMAND_BRAKE"};
const std::array<const char*, 7> kAxisStates = {"AXIS_DISABLED", "AXIS_ENABLING", "AXIS_RUNNING", "AXIS_STOPPING",
                                                "AXIS_HOLDING",  "AXIS_BRAKING",  "AXIS_FAULTED"};
const std::array<const char*, 2> kPlantTimings = {"TIMING_STEPPED", "TIMING_REALTIME"};
const std::array<const char*, 6> kEventKinds = {"EVENT_START",   "EVENT_STOP",           "EVENT_TRIP",
                                                "EVENT_WARNING", "EVENT_REALTIME_SETUP", "EVENT_STATE"};
const std::array<const char*, 6> kAxisRequests = {"REQUEST_ENABLE", "REQUEST_RESET", "REQUEST_STOP",
                                                  "REQUEST_FREEZE", "REQUEST_LEARN", "REQUEST_REVERT"};

std::string summary(std::string_view s) {
  return "<" + std::to_string(s.size()) + " bytes, fnv1a " + std::to_string(fnv1a(s)) + ">";
}

// Quoted and escaped as JSON has it, so that the line stays one line.
std::string quoted(std::string_view s) {
  return ordered_json(std::string(s)).dump(-1, ' ', false, ordered_json::error_handler_t::replace);
}

// The shortest text that reads back as the same double: in plain digits from 1e-4 to 1e15
// (1500000, 0.0001), as %g would switch, with an exponent outside (2e-06).
std::string real_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::array<char, 64> buf{};
  const double a = std::fabs(v);
  const std::to_chars_result r = a == 0.0 || (a >= 1e-4 && a < 1e15)
                                     ? std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed)
                                     : std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return r.ec == std::errc() ? std::string(buf.data(), r.ptr) : std::to_string(v);  // 64 bytes always do
}

std::string value_text(const Member::Value& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using V = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<V, bool>) {
          return v ? "true" : "false";
        } else if constexpr (std::is_same_v<V, double>) {
          return real_text(v);
        } else if constexpr (std::is_same_v<V, EnumValue>) {
          return v.name != nullptr ? std::string(v.name) : std::to_string(v.value);
        } else if constexpr (std::is_same_v<V, std::string_view>) {
          return v.size() > kLongestEchoedString ? summary(v) : quoted(v);
        } else if constexpr (std::is_same_v<V, Document>) {
          return summary(v.text);
        } else {
          return std::to_string(v);
        }
      },
      value);
}

ordered_json value_json(const Member::Value& value) {
  return std::visit(
      [](const auto& v) -> ordered_json {
        using V = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<V, double>) {
          return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr);
        } else if constexpr (std::is_same_v<V, EnumValue>) {
          return v.name != nullptr ? ordered_json(v.name) : ordered_json(v.value);
        } else if constexpr (std::is_same_v<V, std::string_view>) {
          return std::string(v);
        } else if constexpr (std::is_same_v<V, Document>) {
          return std::string(v.text);
        } else {
          return v;
        }
      },
      value);
}

// Echoes the samples of one topic, of the generated type T.
template <typename T>
std::uint64_t echo_as(const TopicSpec& spec, const EchoOptions& o, std::ostream& out,
                      const std::function<bool()>& stop_requested) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const Participant participant = make_participant(o.domain);
  Qos qos;
  apply(spec.qos, qos);
  const Entity topic = make_topic(participant.get(), *spec.type, spec.name, qos);
  // The state is best-effort from a real-time plant (dds::state_qos): a best-effort reader
  // matches its writer in both timings, a reliable one only the lockstep plant's.
  Qos reader_qos;
  apply(spec.qos, reader_qos);
  if (std::string_view(spec.name) == "ehlc_actuator_state") reader_qos.best_effort();
  Reader<T> reader(participant.get(), topic, reader_qos, spec.name);
  // Woken when samples arrive, or after at most 100 ms to look at the clock and the stop.
  const Entity waitset(dds_create_waitset(participant.get()), "dds_create_waitset");
  const Entity arrived(dds_create_readcondition(reader.entity().get(), DDS_ANY_STATE),
                       std::string("dds_create_readcondition(topic '") + spec.name + "')");
  (void)check(dds_waitset_attach(waitset.get(), arrived.get(), 0), "dds_waitset_attach");
  EchoSelection selection(o);
  const auto print = [&](const T& sample) {
    if (selection.done() || !selection.admit(sample.actuator_id)) return;
    out << format_line(sample, o.json) << '\n';
  };
  const std::chrono::duration<double> limit(o.max_seconds);
  while (!selection.done() && !stop_requested()) {
    auto wait = std::chrono::duration<double>(0.1);
    if (o.max_seconds > 0.0) {
      const std::chrono::duration<double> left = limit - (Clock::now() - start);
      if (left <= std::chrono::duration<double>::zero()) break;
      wait = std::min(wait, left);
    }
    (void)check(dds_waitset_wait(waitset.get(), nullptr, 0, static_cast<dds_duration_t>(wait.count() * 1e9)),
                "dds_waitset_wait");
    while (!selection.done() && reader.take_each(print) > 0) {
    }
    out.flush();
    if (!out) throw std::runtime_error(std::string("echo of topic '") + spec.name + "': the output failed");
  }
  return selection.printed();
}

using EchoFunction = std::uint64_t (*)(const TopicSpec&, const EchoOptions&, std::ostream&,
                                       const std::function<bool()>&);
struct EchoType {
  const dds_topic_descriptor_t* type;
  EchoFunction echo;
};

// Every type of the topic table, with its echo.
const std::array<EchoType, 9> kEchoTypes = {{
    {&ehlc_ActuatorState_desc, &echo_as<ehlc_ActuatorState>},
    {&ehlc_ActuatorCommand_desc, &echo_as<ehlc_ActuatorCommand>},
    {&ehlc_Setpoint_desc, &echo_as<ehlc_Setpoint>},
    {&ehlc_ControllerTelemetry_desc, &echo_as<ehlc_ControllerTelemetry>},
    {&ehlc_LoopStatistics_desc, &echo_as<ehlc_LoopStatistics>},
    {&ehlc_RuleBaseInfo_desc, &echo_as<ehlc_RuleBaseInfo>},
    {&ehlc_RunDescription_desc, &echo_as<ehlc_RunDescription>},
    {&ehlc_Event_desc, &echo_as<ehlc_Event>},
    {&ehlc_AxisRequest_desc, &echo_as<ehlc_AxisRequest>},
}};

}  // namespace

std::vector<Member> members(const ehlc_ActuatorState& s) {
  return {count("actuator_id", s.actuator_id),
          count("sequence_number", s.sequence_number),
          integer("plant_time_ns", s.plant_time_ns),
          real("position_m", s.position_m),
          real("velocity_m_s", s.velocity_m_s),
          real("motor_speed_rad_s", s.motor_speed_rad_s),
          real("load_pressure_pa", s.load_pressure_pa),
          real("accumulator_pa", s.accumulator_pa),
          real("temperature_c", s.temperature_c),
          count("valid", s.valid),
          count("drive", s.drive)};
}

std::vector<Member> members(const ehlc_ActuatorCommand& s) {
  return {count("actuator_id", s.actuator_id),
          count("sequence_number", s.sequence_number),
          count("state_sequence", s.state_sequence),
          integer("controller_time_ns", s.controller_time_ns),
          real("motor_speed_rad_s", s.motor_speed_rad_s),
          enumerator("mode", s.mode, kCommandModes)};
}

std::vector<Member> members(const ehlc_Setpoint& s) {
  return {count("actuator_id", s.actuator_id),
          count("sequence_number", s.sequence_number),
          real("position_m", s.position_m),
          flag("has_velocity", s.has_velocity),
          real("velocity_m_s", s.velocity_m_s),
          flag("has_acceleration", s.has_acceleration),
          real("acceleration_m_s2", s.acceleration_m_s2),
          count("apply_tick", s.apply_tick)};
}

std::vector<Member> members(const ehlc_ControllerTelemetry& s) {
  return {count("actuator_id", s.actuator_id),
          count("tick", s.tick),
          real("time_s", s.time_s),
          real("reference_m", s.reference_m),
          real("position_command_m", s.position_command_m),
          real("position_m", s.position_m),
          real("error_m", s.error_m),
          real("velocity_m_s", s.velocity_m_s),
          real("motor_speed_rad_s", s.motor_speed_rad_s),
          real("command_rad_s", s.command_rad_s),
          real("regulator_rad_s", s.regulator_rad_s),
          real("compensation_rad_s", s.compensation_rad_s),
          real("load_pressure_pa", s.load_pressure_pa),
          real("null_weight", s.null_weight),
          count("model_version", s.model_version),
          enumerator("axis_state", s.axis_state, kAxisStates),
          enumerator("command_mode", s.command_mode, kCommandModes),
          count("skipped_before", s.skipped_before),
          real("asked_velocity_m_s", s.asked_velocity_m_s)};
}

std::vector<Member> members(const ehlc_LoopStatistics& s) {
  return {count("actuator_id", s.actuator_id),
          count("ticks", s.ticks),
          real("interval_s", s.interval_s),
          real("wake_latency_p50_s", s.wake_latency_p50_s),
          real("wake_latency_p99_s", s.wake_latency_p99_s),
          real("wake_latency_max_s", s.wake_latency_max_s),
          real("compute_p50_s", s.compute_p50_s),
          real("compute_p99_s", s.compute_p99_s),
          real("compute_max_s", s.compute_max_s),
          count("overruns", s.overruns),
          count("late_snapshots", s.late_snapshots),
          count("sensor_misses", s.sensor_misses),
          count("ring_overflows", s.ring_overflows),
          count("heap_in_use_bytes", s.heap_in_use_bytes),
          count("heap_system_bytes", s.heap_system_bytes)};
}

std::vector<Member> members(const ehlc_RuleBaseInfo& s) {
  return {count("actuator_id", s.actuator_id),         count("version", s.version),
          count("activation_tick", s.activation_tick), count("cells", s.cells),
          count("null_rules", s.null_rules),           count("rules_changed", s.rules_changed)};
}

std::vector<Member> members(const ehlc_RunDescription& s) {
  return {count("actuator_id", s.actuator_id),
          count("role", s.role),
          count("run_index", s.run_index),
          count("run_count", s.run_count),
          text("scenario_name", s.scenario_name),
          text("run_name", s.run_name),
          {"scenario_text", Document{s.scenario_text != nullptr ? s.scenario_text : ""}},
          count("scenario_hash", s.scenario_hash),
          real("time_scale", s.time_scale),
          count("parameter_hash", s.parameter_hash),
          count("seed", s.seed),
          integer("period_ns", s.period_ns),
          real("substep_s", s.substep_s),
          count("ticks", s.ticks),
          real("initial_position_m", s.initial_position_m),
          enumerator("timing", s.timing, kPlantTimings)};
}

std::vector<Member> members(const ehlc_Event& s) {
  return {count("actuator_id", s.actuator_id),
          count("sequence_number", s.sequence_number),
          integer("time_ns", s.time_ns),
          enumerator("kind", s.kind, kEventKinds),
          count("role", s.role),
          count("run_index", s.run_index),
          text("text", s.text)};
}

std::vector<Member> members(const ehlc_AxisRequest& s) {
  return {count("actuator_id", s.actuator_id),
          count("request_id", s.request_id),
          enumerator("request", s.request, kAxisRequests),
          text("origin", s.origin),
          count("at_tick", s.at_tick),
          count("checkpoint", s.checkpoint)};
}

ordered_json to_json(const std::vector<Member>& sample) {
  ordered_json j = ordered_json::object();
  for (const Member& m : sample) j[m.name] = value_json(m.value);
  return j;
}

std::string format_line(const std::vector<Member>& sample, bool json) {
  if (json) return to_json(sample).dump(-1, ' ', false, ordered_json::error_handler_t::replace);
  std::string line;
  for (const Member& m : sample) {
    if (!line.empty()) line += ' ';
    line += m.name;
    line += '=';
    line += value_text(m.value);
  }
  return line;
}

EchoSelection::EchoSelection(const EchoOptions& o) noexcept
    : actuator_(o.actuator), every_(o.every > 0 ? o.every : 1), count_(o.count) {}

bool EchoSelection::admit(std::uint16_t actuator_id) noexcept {
  if (done() || (actuator_ && *actuator_ != actuator_id)) return false;
  const bool print = seen_ % every_ == 0;
  ++seen_;
  if (print) ++printed_;
  return print;
}

std::uint64_t echo(const std::string& topic_name, const EchoOptions& o, std::ostream& out,
                   const std::function<bool()>& stop_requested) {
  const TopicSpec& spec = topic(topic_name);
  for (const EchoType& t : kEchoTypes) {
    if (t.type == spec.type) return t.echo(spec, o, out, stop_requested);
  }
  throw std::logic_error(std::string("ehlc echo cannot show the type of topic '") + spec.name + "'");
}

}  // namespace ehlc::io::dds
