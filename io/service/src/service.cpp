// The service's loop (service.h): resume, then segments on the operator's enables, the model
// carried from one to the next and checkpointed; each event one line.
#include "ehlc/io/service/service.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <optional>
#include <sstream>
#include <thread>
#include <utility>

#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/checkpoint.h"
#include "ehlc/io/service/checkpoint_dir.h"
#include "ehlc/rt/realtime_setup.h"

namespace ehlc::io::service {
namespace {

// The segment's watcher: the fast thread's heartbeat to the watchdog's Liveness, every 10 ms,
// until the segment ends (joined by the destructor, whichever way the segment is left).
class SegmentWatcher {
 public:
  SegmentWatcher(const rt::AxisControl& axis, Liveness& live) : axis_(axis), live_(live) {
    live_.set_fast(axis_.heartbeat());
    live_.set_enabled(true);
    thread_ = std::thread([this] {
      while (!done_.load(std::memory_order_acquire)) {
        live_.set_fast(axis_.heartbeat());
        live_.loop_beat();
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    });
    (void)rt::name_thread(thread_, "ehlc-segwatch");
  }
  ~SegmentWatcher() {
    done_.store(true, std::memory_order_release);
    if (thread_.joinable()) thread_.join();
    live_.set_enabled(false);
  }
  SegmentWatcher(const SegmentWatcher&) = delete;
  SegmentWatcher& operator=(const SegmentWatcher&) = delete;

 private:
  const rt::AxisControl& axis_;
  Liveness& live_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

std::string mm(double m) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << m * 1e3 << " mm";
  return s.str();
}

}  // namespace

void SegmentTally::add_from_telemetry(const CompensationRecord& r) noexcept {
  if (r.state != rt::AxisState::kRunning) return;
  if (first_running_ == std::numeric_limits<std::uint64_t>::max()) first_running_ = r.tick;
  if (r.tick < first_running_ + settle_) return;
  const double e = r.sample.y_ref_m - r.sample.y_m;
  if (!std::isfinite(e)) return;
  sum_sq_ += e * e;
  max_abs_ = std::max(max_abs_, std::abs(e));
  ++counted_;
}

double SegmentTally::rms_error_m() const noexcept {
  return counted_ == 0 ? 0.0 : std::sqrt(sum_sq_ / static_cast<double>(counted_));
}

ServiceReport run_service(ServedRun& run, ServiceAxis& axis, const ServiceOptions& o, StopFlag& stop, Liveness& live,
                          ServiceStatus& status, std::ostream& out) {
  const control::CompensationLaw law(run.law);
  const std::string identity = checkpoint_identity(run.name, run.parameter_hash);
  const double period_s = static_cast<double>(run.runtime.loop.period_ns) * 1e-9;
  ServiceReport report;
  fuzzy::RuleBase model = run.model;
  std::uint64_t total_versions = 0;
  std::uint64_t service_ticks = 0;  // every segment's ticks so far
  std::optional<CheckpointDir> dir;
  std::optional<Recorder> recorder;
  if (!o.recording.dir.empty()) {
    recorder.emplace(o.recording, period_s);
    out << "record    every " << o.recording.every_ticks << " ticks into " << o.recording.dir.string() << ", parts of "
        << o.recording.part_bytes << " bytes, the newest " << o.recording.parts << " kept\n";
  }
  bool told_recorder = false;
  if (!o.state_dir.empty()) {
    dir.emplace(o.state_dir, o.keep_checkpoints);
    if (std::optional<Resumed> r = dir->newest_usable(identity, run.model, law, o.any_plant, out)) {
      r->model.set_null_policy(run.model.null_policy());  // the run's inference, as configured
      model = std::move(r->model);
      total_versions = r->total_version;
      report.resumed_from = r->path.string();
    } else {
      out << "resume    no checkpoint to resume from in " << dir->dir().string() << ": the run's own model\n";
    }
  }
  const auto beat = [&live] { live.loop_beat(); };
  status.status("starting: waiting for the plant");
  out << std::flush;
  live.loop_beat();
  if (!axis.await_plant(beat, out) || stop.requested()) {
    report.end = stop.requested() ? std::string(stop.why()) : "no plant";
    out << "service   ended on " << report.end << " before its plant came\n" << std::flush;
    return report;
  }
  status.ready();
  for (std::uint32_t index = 0; o.max_segments == 0 || index < o.max_segments; ++index) {
    status.status(axis.state_text() + ", waiting for an enable; " + std::to_string(index) + " segments run");
    if (stop.requested() || !axis.await_enable(beat, out) || stop.requested()) break;
    const ServiceAxis::LearningHand hand = axis.take_learning_hand();
    if (hand.revert != 0) {
      std::optional<Resumed> r;
      if (dir) {
        r = dir->numbered(hand.revert, identity, run.model, law, o.any_plant, out);
      } else {
        out << "resume    refused checkpoint " << hand.revert << ": the service keeps no checkpoints\n";
      }
      if (r) {
        r->model.set_null_policy(run.model.null_policy());
        model = std::move(r->model);
        total_versions = r->total_version;
        out << "service   reverted to " << r->path.string() << " (model version " << total_versions << ")\n";
      }
    }
    const bool learns = run.learns && !hand.frozen;
    if (run.learns && hand.frozen)
      out << "service   learning frozen (ehlc axis freeze): the segment runs the model as it is\n";
    std::optional<CheckpointSaver> saver;
    if (dir && learns) {
      CheckpointOptions k;
      k.path = dir->next_path();
      k.every_s = o.checkpoint_every_s;
      saver.emplace(k, identity, model, total_versions, checkpoint_cpu(run.runtime));
    }
    SegmentTally tally(o.settle_ticks);
    rt::AxisControl control;
    Segment s;
    s.index = index;
    s.law = &law;
    s.model = &model;
    s.config = run.runtime;
    s.config.loop.ticks = o.segment_ticks;
    // The run's start of learning is in the service's time: a later segment learns from its start.
    const std::uint64_t learn_from = run.runtime.schedule.learn_from_tick;
    s.config.schedule.learn_from_tick = learn_from > service_ticks ? learn_from - service_ticks : 0;
    s.config.schedule.learn = learns;
    const std::uint64_t offset = service_ticks;  // the segment's first tick in service time
    Recorder* const rec = recorder ? &*recorder : nullptr;
    s.observers.records = [&tally, rec, index, offset](const CompensationRecord& r) {
      tally.add_from_telemetry(r);
      if (rec != nullptr) rec->offer_from_telemetry(index + 1, offset + r.tick, r);
    };
    if (saver) s.observers.snapshots = saver->observer();
    s.axis = &control;
    out << "service   segment " << index + 1 << " starts from model version " << total_versions << " ("
        << model.null_count() << " of " << model.cell_count() << " rules null)\n"
        << std::flush;
    status.status("running segment " + std::to_string(index + 1));
    CompensationResult result = [&] {
      const AttachedAxis attached(&stop, control);
      const SegmentWatcher watcher(control, live);
      return axis.run_segment(s, out);
    }();
    SegmentReport seg;
    seg.index = index;
    seg.ticks = result.stats.ticks;
    seg.stop = result.stop;
    seg.rms_error_m = tally.rms_error_m();
    seg.max_error_m = tally.max_error_m();
    seg.counted = tally.counted();
    // The model's versions: the batches learnt and accepted (a refused batch republishes the last).
    seg.versions = result.snapshots_published - result.snapshots_rejected;
    seg.command_hash = result.command_hash;
    if (learns) model = std::move(result.final_model);
    total_versions += seg.versions;
    service_ticks += result.stats.ticks + result.stop.tail_ticks;  // the safe stop after the last tick ran too
    seg.total_versions = total_versions;
    seg.null_rules = model.null_count();
    if (saver) {
      const CheckpointReport saved = saver->finish();
      seg.checkpoint = saved.path.string();
      out << "checkpoint " << describe(saved, o.checkpoint_every_s) << "\n";
      if (saved.failures > 0) {
        out << "warning   the checkpoint failed " << saved.failures << " times: " << saved.last_error << "\n";
      }
      dir->prune(out);
    }
    std::ostringstream hash;
    hash << std::hex << seg.command_hash;
    out << "service   segment " << index + 1 << " ended after " << seg.ticks << " ticks ("
        << static_cast<double>(seg.ticks) * period_s << " s): " << describe(seg.stop, period_s) << "; error RMS "
        << mm(seg.rms_error_m) << ", max " << mm(seg.max_error_m) << " over " << tally.counted()
        << " ticks; model version " << total_versions << " (+" << seg.versions << "), " << seg.null_rules
        << " rules null; command hash " << hash.str() << "\n"
        << std::flush;
    if (recorder) {
      const RecorderStats rs = recorder->stats();
      if (rs.failed && !told_recorder) {
        told_recorder = true;
        out << "warning   the recorder stopped: " << rs.error << " (the control goes on; " << rs.written
            << " rows written)\n";
        status.status("recorder stopped: " + rs.error);
      }
    }
    constexpr std::size_t kReportsKept = 64;  // the newest: a service's report does not grow with its enables
    if (report.segments.size() == kReportsKept) report.segments.erase(report.segments.begin());
    report.segments.push_back(seg);
    if (o.on_segment) o.on_segment(seg);
  }
  report.end = stop.requested() ? std::string(stop.why()) : "the operator's end";
  if (recorder) {
    report.recording = recorder->finish();  // its last rows written
    out << "record    " << report.recording.written << " rows in " << report.recording.parts_begun << " parts ("
        << report.recording.parts_removed << " removed), " << report.recording.dropped << " dropped"
        << (report.recording.failed ? ", stopped: " + report.recording.error : std::string()) << "\n";
  }
  report.exit_code = axis.state() == rt::AxisState::kFaulted ? kExitTripped : 0;
  status.status("ended: " + report.end);
  out << "service   ended on " << report.end << ": " << axis.state_text() << "\n" << std::flush;
  return report;
}

}  // namespace ehlc::io::service
