// run_local: the runtime against the simulated actuator, with the tracking error over
// the second half of the run and the loop's own statistics.
#include "ehlc/io/rig/local_run.h"

#include <iomanip>
#include <memory>
#include <optional>
#include <ostream>

#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/base/realtime_report.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/model_file.h"
#include "ehlc/io/files/names.h"
#include "ehlc/io/files/telemetry.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"

namespace ehlc::io {
namespace {

fuzzy::RuleBase initial_model(const std::string& path) {
  return path.empty() ? default_compensator() : load_model_file(path, "--model " + path);
}

void report(const rt::RuntimeConfig& c, const CompensationResult& r, const TrackingError& tracking,
            const control::Reference& reference, std::ostream& out) {
  const rt::LoopStats& st = r.stats;
  out << std::fixed << std::setprecision(2);
  out << "mode        " << name_of(kRuntimeNames, c.loop.mode) << ", " << st.ticks << " ticks of "
      << static_cast<double>(c.loop.period_ns) / 1e3 << " us, batches of " << c.schedule.batch_ticks
      << ", activation lag " << c.schedule.activation_lag_ticks << " ticks\n";
  if (tracking.counted() > 0) {
    out << "tracking    RMS error over the second half " << 1000.0 * tracking.rms_m() << " mm ("
        << 100.0 * tracking.rms_m() / reference.amplitude_m << " % of the amplitude)\n";
  }
  out << "snapshots   " << r.snapshots_published << " published, " << st.snapshots_applied << " applied, "
      << r.snapshots_rejected << " rejected, " << st.late_snapshots << " late (max " << st.max_snapshot_delay_ticks
      << " ticks), " << r.publish_timeouts << " publish timeouts\n";
  out << "loop        " << st.overruns << " overruns, " << st.sensor_misses << " sensor misses, " << st.invalid_frames
      << " invalid frames, " << r.learner_ring_overflows << " learner-ring overflows, " << r.telemetry_ring_overflows
      << " telemetry-ring overflows, " << st.lockstep_waits << " lockstep waits\n";
  if (st.wake_latency.count() > 0) out << "wake-up     " << st.wake_latency.summary_us() << "\n";
  out << "compute     " << st.compute.summary_us() << "\n";
  out << "commands    hash " << std::hex << r.command_hash << std::dec << "\n";
  const double period_s = static_cast<double>(c.loop.period_ns) * 1e-9;
  for (const rt::AxisEvent& e : r.events) {
    if (e.kind != rt::AxisEvent::Kind::kTicksSkipped) out << "event       " << describe(e, period_s) << "\n";
  }
  if (r.overrun_events > rt::kOverrunEventsKept) {
    out << "events      " << r.overrun_events << " overruns, the first " << rt::kOverrunEventsKept
        << " kept in the result (every one sent as an event)\n";
  }
  out << "stop        " << describe(r.stop, period_s) << "; " << r.stop.tail_ticks << " ticks after the run\n";
  if (!r.learner_error.empty()) out << "learner     failed: " << r.learner_error << "\n";
  if (!r.telemetry_error.empty()) out << "telemetry   failed: " << r.telemetry_error << "\n";
}

}  // namespace

rt::StopReport run_local(const PlantConfig& plant_config, const LocalRunOptions& options, std::ostream& out) {
  rt::RuntimeConfig c = options.runtime;
  c.safety = safety_for(plant_config.params);
  if (options.realtime_setup) {
    c.threads = rt::ThreadPlacement::two_core();
    c.threads.require = options.require_realtime;
  }
  const control::CompensationLaw law(options.law);
  fuzzy::RuleBase initial = initial_model(options.model_path);
  if (!options.model_path.empty()) check_compensator_model(law, initial, "--model " + options.model_path);
  law.check(initial);
  const CheckpointOptions& ckpt = options.checkpoint;
  std::uint64_t versions_before = 0;
  if (ckpt.resuming()) {  // the learnt model instead of the empty grid, checked against it
    ResumedModel resumed = load_checkpoint(ckpt.resume);
    check_resumed_model(resumed.model, initial, law, ckpt.resume);
    out << "resume      " << describe_resume(resumed, ckpt.resume) << "\n";
    if (resumed.info) versions_before = resumed.info->total_version;
    initial = std::move(resumed.model);
  }
  const control::Reference reference;
  check_reference_in_stroke(reference, plant_config.params, "ehlc control: ");
  LocalRig rig(plant_config, reference, c.loop.period_ns);
  std::unique_ptr<TickCsvWriter> csv;
  if (!options.csv_path.empty()) csv = std::make_unique<TickCsvWriter>(options.csv_path);
  TrackingError tracking{c.loop.ticks / 2, c.loop.ticks};
  rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> observers;
  observers.records = [&](const CompensationRecord& rec) {
    tracking.add_from_telemetry(rec);
    if (csv) csv->write_from_telemetry(rec);
  };
  observers.realtime = [&out](const rt::RealtimeReport& rep) { print_realtime_report(rep, out); };  // before tick 0
  std::optional<CheckpointSaver> saver;  // before tick 0: the starting model saved, the path proven
  if (ckpt.saving()) {
    saver.emplace(ckpt, "control", initial, versions_before, checkpoint_cpu(c));
    observers.snapshots = saver->observer();
  }
  rt::AxisControl axis;
  const AttachedAxis attached(options.stop, axis);
  const CompensationResult r = rt::run(rig.plant, rig.setpoints, law, initial, c, observers, &axis);
  report(c, r, tracking, reference, out);
  std::optional<CheckpointReport> saved;
  if (saver) {
    saved = saver->finish();  // the last snapshot saved
    out << "checkpoint  " << describe(*saved, ckpt.every_s) << "\n";
  }
  if (csv) csv->finish();  // a write that failed is an error (exit 1), the report printed first
  if (saved) throw_if_failed(*saved);
  return r.stop;
}

}  // namespace ehlc::io
