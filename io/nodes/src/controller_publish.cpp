// What the controller publishes of a run (controller_impl.h): the runtime's observers turn its
// records, loop statistics, axis events, real-time setup and snapshots into telemetry, loop
// statistics, events and rule-base information.
#include "controller_impl.h"

#include <cstdint>
#include <mutex>
#include <ostream>
#include <string>

#include "ehlc/io/base/realtime_report.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/rt/process_setup.h"

namespace ehlc::io::dds {
namespace {

// The telemetry sample of a tick.
ehlc_ControllerTelemetry to_telemetry(std::uint16_t axis, const CompensationRecord& r, double period_s) {
  const control::CompensationSample& s = r.sample;
  ehlc_ControllerTelemetry t{};
  t.actuator_id = axis;
  t.tick = r.tick;
  t.time_s = static_cast<double>(r.tick) * period_s;
  t.reference_m = s.y_ref_m;
  t.position_command_m = s.y_cmd_m;
  t.position_m = s.y_m;
  t.error_m = s.y_ref_m - s.y_m;
  t.velocity_m_s = s.v_m_s;
  t.motor_speed_rad_s = s.omega_rad_s;
  t.command_rad_s = r.command.omega_ref_rad_s;
  t.regulator_rad_s = s.omega_p_rad_s;
  t.compensation_rad_s = s.omega_comp_rad_s;
  t.load_pressure_pa = s.load_pressure_pa;
  t.null_weight = s.null_weight;
  t.model_version = r.model_version;
  t.axis_state = static_cast<ehlc_AxisState>(r.state);
  t.command_mode = static_cast<ehlc_CommandMode>(r.command.mode);
  t.skipped_before = r.skipped_before;
  t.asked_velocity_m_s = s.v_asked_m_s;
  return t;
}

ehlc_LoopStatistics to_statistics(std::uint16_t axis, const rt::IntervalStats& s, double period_s) {
  ehlc_LoopStatistics o{};
  o.actuator_id = axis;
  o.ticks = s.ticks;
  o.interval_s = static_cast<double>(s.interval_ticks) * period_s;
  o.wake_latency_p50_s = static_cast<double>(s.wake_p50_ns) * 1e-9;
  o.wake_latency_p99_s = static_cast<double>(s.wake_p99_ns) * 1e-9;
  o.wake_latency_max_s = static_cast<double>(s.wake_max_ns) * 1e-9;
  o.compute_p50_s = static_cast<double>(s.compute_p50_ns) * 1e-9;
  o.compute_p99_s = static_cast<double>(s.compute_p99_ns) * 1e-9;
  o.compute_max_s = static_cast<double>(s.compute_max_ns) * 1e-9;
  o.overruns = s.overruns;
  o.late_snapshots = s.late_snapshots;
  o.sensor_misses = s.sensor_misses;
  o.ring_overflows = s.ring_overflows;
  const rt::HeapView heap = rt::read_heap();  // on the telemetry thread: mallinfo2 takes the arenas' locks
  o.heap_in_use_bytes = heap.in_use_bytes;
  o.heap_system_bytes = heap.system_bytes;
  return o;
}

}  // namespace

rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> Controller::Impl::observers(
    const rt::RecordSink<control::CompensationSample>& sink, double period_s, std::uint32_t every, std::ostream& out,
    const rt::SnapshotSink<fuzzy::RuleBase>& also) {
  rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> obs;
  const std::uint16_t axis = options.axis;
  skipped_unsent = 0;
  obs.records = [this, sink, period_s, every, axis](const CompensationRecord& r) {
    if (sink) sink(r);
    skipped_unsent += r.skipped_before;  // the ticks skipped since the last sample published
    if (r.tick % every == 0) {
      CompensationRecord sent = r;
      sent.skipped_before = skipped_unsent;
      skipped_unsent = 0;
      telemetry.write(to_telemetry(axis, sent, period_s));
      ++report.telemetry_written;
    }
  };
  obs.stats = [this, period_s, axis](const rt::IntervalStats& s) {
    statistics.write(to_statistics(axis, s, period_s));
  };
  const std::uint32_t index = run_index;
  obs.events = [this, period_s, index](const rt::AxisEvent& e) {
    events.write(e.kind == rt::AxisEvent::Kind::kTrip ? ehlc_EVENT_TRIP : ehlc_EVENT_STATE, index,
                 describe(e, period_s));
  };
  // The threads' real-time setup, printed and as events, before tick 0 (the run's thread).
  obs.realtime = [this, index, &out](const rt::RealtimeReport& r) {
    {
      const std::lock_guard<std::mutex> lock(out_mutex);  // the watcher tells notices meanwhile
      print_realtime_report(r, out);
    }
    for (const std::string& a : r.applied) events.write(ehlc_EVENT_REALTIME_SETUP, index, a);
    for (const std::string& n : r.not_applied) events.write(ehlc_EVENT_REALTIME_SETUP, index, "NOT applied: " + n);
  };
  previous_null.clear();
  previous_value.clear();
  obs.snapshots = [this, axis, also](const rt::SnapshotInfo& info, const fuzzy::RuleBase& rb) {
    ehlc_RuleBaseInfo r{};
    r.actuator_id = axis;
    r.version = info.version;
    r.activation_tick = info.activation_tick;
    r.cells = static_cast<std::uint32_t>(rb.cell_count());
    r.null_rules = static_cast<std::uint32_t>(rb.null_count());
    r.rules_changed = rules_changed(rb);
    rule_base.write(r);
    if (also) also(info, rb);
  };
  return obs;
}

std::uint32_t Controller::Impl::rules_changed(const fuzzy::RuleBase& rb) {
  const auto rules = rb.rules();
  std::uint32_t changed = 0;
  previous_null.resize(rules.size(), 1);
  previous_value.resize(rules.size(), 0.0);
  for (std::size_t i = 0; i < rules.size(); ++i) {
    const bool null = rules[i].is_null();
    if (null != (previous_null[i] != 0) || (!null && rules[i].consequent != previous_value[i])) ++changed;
    previous_null[i] = null ? 1 : 0;
    previous_value[i] = rules[i].consequent;
  }
  return changed;
}

}  // namespace ehlc::io::dds
