// `ehlc record` (nodes/recorder.h): the DDS loop on the main thread, which only takes samples and
// sorts them into runs (run_router.cpp); a writer thread that turns each ended run into its files
// (run_writer.h), so that a slow training stage or figure never holds up the taking (the
// telemetry reader keeps 1000).
#include "ehlc/io/nodes/recorder.h"

#include <chrono>
#include <cstdint>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ehlc/io/base/output_dir.h"
#include "run_writer.h"

namespace ehlc::io::dds {
namespace {

// A reader with the table's QoS for its topic; `depth`, when given, deepens its history (not a
// policy the writer's must match), so that no sample is replaced before it is taken.
template <typename T>
Reader<T> make_reader(const Topics& t, const Entity& topic, const std::string& name, std::int32_t depth = 0) {
  Qos q;
  topic_qos(name, q);
  if (depth > 0) q.keep_last(depth);
  return Reader<T>(t.participant, topic, q, name);
}

// The recorder's readers, each with the table's QoS, and a waitset on all of them.
struct Endpoints {
  explicit Endpoints(const RecordOptions& o)
      : participant(make_node_participant(o.domain)),
        topics(participant.get()),
        runs(run_reader(topics)),
        events(make_reader<ehlc_Event>(topics, topics.event, "ehlc_event")),
        telemetry(make_reader<ehlc_ControllerTelemetry>(topics, topics.telemetry, "ehlc_telemetry")),
        // Keep-last 1 in the table; each version counts for the snapshot counts.
        rule_bases(make_reader<ehlc_RuleBaseInfo>(topics, topics.rule_base, "ehlc_rule_base", 256)),
        statistics(make_reader<ehlc_LoopStatistics>(topics, topics.loop_statistics, "ehlc_loop_statistics")),
        waitset(dds_create_waitset(topics.participant), "dds_create_waitset(recorder)") {
    for (const dds_entity_t r : {runs.get(), events.entity().get(), telemetry.entity().get(), rule_bases.entity().get(),
                                 statistics.entity().get()}) {
      conditions.emplace_back(dds_create_readcondition(r, DDS_ANY_STATE), "dds_create_readcondition(recorder)");
      (void)check(dds_waitset_attach(waitset.get(), conditions.back().get(), 0), "dds_waitset_attach(recorder)");
    }
  }

  static Entity run_reader(const Topics& t) {
    Qos q;
    topic_qos("ehlc_run", q);
    return {dds_create_reader(t.participant, t.run.get(), q.get(), nullptr), "dds_create_reader(topic 'ehlc_run')"};
  }

  // Waits up to `timeout` for a sample on any reader.
  void wait(std::chrono::milliseconds timeout) const {
    dds_attach_t triggered[1];
    (void)check(dds_waitset_wait(waitset.get(), triggered, 1, DDS_MSECS(timeout.count())),
                "dds_waitset_wait(recorder)");
  }

  Participant participant;
  Topics topics;
  Entity runs;
  Reader<ehlc_Event> events;
  Reader<ehlc_ControllerTelemetry> telemetry;
  Reader<ehlc_RuleBaseInfo> rule_bases;
  Reader<ehlc_LoopStatistics> statistics;
  Entity waitset;
  std::vector<Entity> conditions;
};

// Takes everything the readers hold into the router; reports starts and stops on `log`.
void take_samples(Endpoints& e, RunRouter& router, std::uint16_t axis, recording::Log& log) {
  if (std::optional<ReceivedRun> d = take_run(e.runs.get(), axis, ehlc_ROLE_CONTROLLER)) router.on_description(d->info);
  while (e.events.take_each([&](const ehlc_Event& ev) {
    if (ev.actuator_id != axis || ev.role != ehlc_ROLE_CONTROLLER) return;
    const auto now = RunRouter::Clock::now();
    router.on_event(ev.kind, ev.run_index, now);
    if (ev.kind != ehlc_EVENT_START && ev.kind != ehlc_EVENT_STOP) return;
    const RunInfo* d = router.description(ev.run_index);
    std::ostringstream line;
    line << "record    run " << ev.run_index + 1;
    if (d != nullptr) line << " of " << d->run_count << " '" << d->run_name << "' (" << d->scenario_name << ")";
    line << (ev.kind == ehlc_EVENT_START ? " started" : " stopped") << "\n";
    log.print(line.str());
  }) > 0) {
  }
  while (e.telemetry.take_each([&](const ehlc_ControllerTelemetry& t) {
    if (t.actuator_id == axis) router.on_telemetry(t);
  }) > 0) {
  }
  while (e.rule_bases.take_each([&](const ehlc_RuleBaseInfo& r) {
    if (r.actuator_id == axis) router.on_rule_base(r);
  }) > 0) {
  }
  while (e.statistics.take_each([&](const ehlc_LoopStatistics& s) {
    if (s.actuator_id == axis) router.on_statistics(s);
  }) > 0) {
  }
}

// Whether a run ended counts towards the runs asked for: one that arrived, with its
// description. Sets `last` when it was the session's last run.
bool counts(const RecordedRun& r, bool& last) {
  if (!r.info || r.samples.empty()) return false;
  last = r.info->run_index + 1 >= r.info->run_count;
  return true;
}

}  // namespace

int record(const RecordOptions& o, StopFlag& stop, std::ostream& out) {
  recording::Log log(out);
  // Written into DIR.tmp-PID, which replaces DIR once every run is written: a recorder killed
  // or failing leaves the previous recording (output_dir.h).
  OutputDir output(o.out_dir, "record");
  Endpoints endpoints(o);
  RunRouter router(o.drain);
  recording::RunWriter writer(o, output.staging(), log);
  log.print("record    axis " + std::to_string(o.axis) + " on domain " + std::to_string(o.domain) + " into " +
            o.out_dir.string() + "/\n");
  const auto started = std::chrono::steady_clock::now();
  std::uint32_t recorded = 0;
  bool done = false;
  while (!done && !stop.requested()) {
    if (o.max_seconds > 0 &&
        std::chrono::steady_clock::now() - started > std::chrono::duration<double>(o.max_seconds)) {
      stop.request("--max-seconds");
      break;
    }
    endpoints.wait(std::chrono::milliseconds(20));
    take_samples(endpoints, router, o.axis, log);
    for (RecordedRun& r : router.take_ended(RunRouter::Clock::now())) {
      bool last = false;
      if (counts(r, last)) {
        ++recorded;
        done = o.runs > 0 ? recorded >= o.runs : last;
      }
      writer.push(std::move(r));
      if (done) break;  // a run after it is not this recording's
    }
  }
  if (!done) {  // stopped: what has stopped is written now, what is still running is not
    for (RecordedRun& r : router.take_all()) {
      if (r.stopped) {
        writer.push(std::move(r));
      } else if (!r.samples.empty()) {
        log.print("record    run " + std::to_string(r.run_index + 1) +
                  " still running: " + std::to_string(r.samples.size()) + " samples not written\n");
      }
    }
    log.print(std::string("record    stopped (") + stop.why() + ") after " + std::to_string(recorded) + " runs\n");
  }
  const bool written = writer.finish();
  if (written) {
    output.commit();
  } else {
    log.print("record    nothing written to " + o.out_dir.string() + ": a run could not be written\n");
  }
  const bool timed_out = !done && std::string(stop.why()) == "--max-seconds";
  return written && !timed_out ? 0 : 1;
}

}  // namespace ehlc::io::dds
