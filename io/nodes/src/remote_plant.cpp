// The remote plant over DDS (remote_plant.h).
#include "ehlc/io/nodes/remote_plant.h"

#include <ostream>

namespace ehlc::io::dds {

RunInfo describe_for_dds(const detail::ControlPlan& plan, const detail::ControlRun& run,
                         const detail::RunIdentity& id) {
  RunInfo d;
  d.run_index = id.index;
  d.run_count = id.count;
  d.scenario_name = id.scenario_name;
  d.run_name = run.spec.name;
  d.scenario_text = id.scenario_text;
  d.scenario_hash = fnv1a(id.scenario_text);
  d.time_scale = id.time_scale;
  const PlantConfig rig = detail::run_plant(plan, run.spec);
  const plant::ActuatorParams& params = rig.params;
  d.parameter_hash = parameter_hash(params, rig.drift, rig.noise);
  d.seed = rig.noise_seed;  // the simulated sensors' seed, as the in-process run uses it
  d.period_ns = run.runtime.loop.period_ns;
  d.substep_s = params.substep_s;
  d.ticks = run.runtime.loop.ticks;
  d.initial_position_m = run.spec.reference.at(0.0);
  return d;
}

namespace {

nlohmann::json use_json(const ThreadUse& u) {
  return {{"cpu_pct", 100.0 * u.cpu_share()},
          {"wakeups_per_s", u.wakeups_per_s()},
          {"preempted", u.involuntary},
          {"seconds", static_cast<double>(u.wall_ns) * 1e-9}};
}

}  // namespace

nlohmann::json link_json(const LinkReport& r) {
  const auto us = [](std::uint64_t ns) { return static_cast<double>(ns) / 1e3; };
  const rt::LatencyHistogram& a = r.pump.added_latency;
  const rt::LatencyHistogram& h = r.pump.handoff;
  return {
      {"states", r.pump.states},
      {"states_lost", r.stream.sequence.lost()},
      {"states_out_of_sequence", {{"backwards", r.stream.sequence.backwards()}, {"ahead", r.stream.sequence.ahead()}}},
      {"states_foreign", r.stream.foreign},
      {"foreign_state_writers", r.stream.foreign_writers},
      {"states_of_an_earlier_run", r.stream.sequence.earlier_run()},
      {"commands", r.pump.commands},
      {"states_skipped", r.states_skipped},
      {"state_ring_overflows", r.state_overflows},
      {"command_ring_overflows", r.command_overflows},
      {"telemetry_written", r.telemetry_written},
      {"ended_early", r.ended_early},
      {"added_latency_us",
       {{"p50", us(a.quantile_ns(0.5))},
        {"p99", us(a.quantile_ns(0.99))},
        {"p999", us(a.quantile_ns(0.999))},
        {"max", us(a.max_ns())}}},
      {"handoff_us", {{"p50", us(h.quantile_ns(0.5))}, {"p99", us(h.quantile_ns(0.99))}, {"max", us(h.max_ns())}}},
      {"phase_us",
       {{"p1", us(r.pump.phase.quantile_ns(0.01))},
        {"p50", us(r.pump.phase.quantile_ns(0.5))},
        {"p99", us(r.pump.phase.quantile_ns(0.99))}}},
      {"tick_on_arrival", r.on_arrival},
      {"ticks_on_arrival", r.arrival_ticks},
      {"io_threads", {{"state", use_json(r.pump.states_use)}, {"command", use_json(r.pump.commands_use)}}}};
}

CompensationResult DdsRemotePlant::run(const detail::ControlPlan& plan, const detail::ControlRun& run,
                                       const detail::RunIdentity& id, const control::CompensationLaw& law,
                                       const fuzzy::RuleBase& model, rt::SetpointSource& setpoints,
                                       const rt::RecordSink<control::CompensationSample>& sink,
                                       const rt::SnapshotSink<fuzzy::RuleBase>& snapshots, std::ostream& out) {
  return controller_.run(describe_for_dds(plan, run, id), law, model, run.runtime, setpoints, sink, out, {}, snapshots);
}

nlohmann::json DdsRemotePlant::report_link(std::ostream& out) const {
  nlohmann::json j = link_json(controller_.last_report());
  j["timing"] = name_of(kTimingNames, controller_.timing());
  const nlohmann::json& a = j["added_latency_us"];
  const StateStream& stream = controller_.last_report().stream;
  out << "dds       " << j["states"].get<std::uint64_t>() << " states (" << stream.sequence.lost()
      << " lost by sequence number";
  if (const std::uint64_t odd = stream.sequence.backwards() + stream.sequence.ahead(); odd > 0)
    out << ", " << odd << " out of sequence refused";
  out << "), " << j["commands"].get<std::uint64_t>() << " commands; the controller's added latency p50 "
      << a["p50"].get<double>() << " us, p99 " << a["p99"].get<double>() << " us, max " << a["max"].get<double>()
      << " us\n";
  const ThreadUse& st = controller_.last_report().pump.states_use;
  const ThreadUse& cm = controller_.last_report().pump.commands_use;
  if (cm.wall_ns > 0) {
    out << "dds       I/O threads: ";
    if (st.wall_ns > 0)
      out << "state " << 100.0 * st.cpu_share() << " % of a core, " << st.wakeups_per_s() << " wake-ups/s; ";
    out << "command " << 100.0 * cm.cpu_share() << " %, " << cm.wakeups_per_s() << " wake-ups/s";
    if (controller_.last_report().on_arrival) {
      out << "; " << controller_.last_report().arrival_ticks << " ticks started on their state's arrival";
    }
    out << "\n";
  }
  if (stream.foreign > 0) {
    out << "dds       " << stream.foreign << " states from " << stream.foreign_writers
        << " writers of other participants refused (the axis is bound to its plant)\n";
  }
  return j;
}

}  // namespace ehlc::io::dds
