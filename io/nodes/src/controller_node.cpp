// The controller node (nodes/controller_node.h).
#include "ehlc/io/nodes/controller_node.h"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "ehlc/io/base/realtime_report.h"
#include "ehlc/io/dds/exposure.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/rig/local_run.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/process_setup.h"

namespace ehlc::io::dds {

// ---- the participant and the signals

Participant make_node_participant(dds_domainid_t domain) {
  // Cyclone's threads get the default stack size: at most 1 MiB, ample for them, keeps
  // mlockall's locked memory small (glibc's default follows RLIMIT_STACK, often 8 MiB). A
  // smaller default set by the process's real-time setup (rt/process_setup.h) stays.
  constexpr std::size_t kMaxStack = std::size_t{1} << 20;
  pthread_attr_t attr;
  std::size_t current = 0;
  if (pthread_getattr_default_np(&attr) == 0) {
    (void)pthread_attr_getstacksize(&attr, &current);
    (void)pthread_attr_destroy(&attr);
  }
  if ((current == 0 || current > kMaxStack) && pthread_attr_init(&attr) == 0) {
    (void)pthread_attr_setstacksize(&attr, kMaxStack);
    (void)pthread_setattr_default_np(&attr);
    (void)pthread_attr_destroy(&attr);
  }
  std::optional<Participant> p;
  std::exception_ptr failure;
  std::thread creator([&] {
    // A thread on CPU 0 at the caller's scheduling: the threads Cyclone starts inherit both.
    // The nodes' main threads are normal; a plant node started under `chrt -f 50` (as the
    // latency benchmark starts it) has every Cyclone thread at FIFO 50, as a drive's would be.
    (void)rt::apply_realtime_to_this_thread({.enabled = true, .fifo = false, .cpu = 0, .prefault_stack_bytes = 0},
                                            "participant");
    try {
      p.emplace(domain);
    } catch (...) {
      failure = std::current_exception();
    }
  });
  creator.join();
  if (failure) std::rethrow_exception(failure);
  return std::move(*p);
}

namespace {

// With the real-time setup, the I/O thread spins for each command from 30 us before its tick
// until the command is out, at most 100 us after the tick; both at most a tenth and a quarter of
// the period, so that at 10 kHz it leaves CPU 0 to the plant's states (Cyclone's receive
// threads) and the slow threads. Without it, it never spins.
SpinWindow spin_window(std::int64_t period_ns, bool realtime) noexcept {
  return {std::min<std::int64_t>(30'000, period_ns / 10),
          realtime ? std::min<std::int64_t>(100'000, period_ns / 4) : 0};
}

std::string thread_name(const std::filesystem::path& task) {
  std::ifstream comm(task / "comm");
  std::string name;
  std::getline(comm, name);
  return name;
}

// A thread names itself once it runs (Cyclone's does, in ddsrt's start routine): until then it
// carries the main thread's name. Cyclone's threads exist once their participant does, so this
// waits, at most a second, until no thread but the main one carries that name.
void wait_until_threads_are_named() {
  const std::filesystem::path self = "/proc/self/task";
  const std::string main_tid = std::to_string(getpid());
  const std::string main_name = thread_name(self / main_tid);
  const auto unnamed = [&] {
    std::error_code ec;
    for (const auto& task : std::filesystem::directory_iterator(self, ec))
      if (task.path().filename() != main_tid && thread_name(task.path()) == main_name) return true;
    return false;
  };
  for (int i = 0; i < 1000 && unnamed(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

}  // namespace

rt::RealtimeReport raise_receive_threads(int priority) {
  wait_until_threads_are_named();
  rt::RealtimeReport r;
  const std::string what = "Cyclone's receive threads: SCHED_FIFO priority " + std::to_string(priority);
  std::vector<std::string> raised;
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    const std::string name = thread_name(task.path());
    if (name != "recv" && name != "recvUC" && name != "recvMC") continue;
    const auto tid = static_cast<pid_t>(std::stol(task.path().filename().string()));
    const sched_param p{.sched_priority = priority};
    std::string refused = what;
    refused.append(": ").append(name).append(": ");
    if (sched_setscheduler(tid, SCHED_FIFO, &p) != 0) {
      r.not_applied.push_back(refused.append(std::generic_category().message(errno)));
      continue;
    }
    sched_param now{};
    if (sched_getscheduler(tid) != SCHED_FIFO || sched_getparam(tid, &now) != 0 || now.sched_priority != priority) {
      r.not_applied.push_back(refused.append("the kernel reports otherwise (sched_getscheduler)"));
      continue;
    }
    raised.push_back(name);
  }
  if (!raised.empty()) {
    std::string names;
    for (const std::string& n : raised) names += (names.empty() ? " (" : ", ") + n;
    r.applied.push_back(what + names + ", sched_getscheduler)");
  } else if (r.not_applied.empty()) {
    r.not_applied.push_back(what + ": none found among this process's threads");
  }
  return r;
}

// ---- the controller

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

std::uint32_t telemetry_every(const NodeOptions& o, std::int64_t period_ns) {
  if (o.telemetry_every > 0) return o.telemetry_every;
  const std::int64_t per_ms = 1'000'000 / period_ns;
  return per_ms > 1 ? static_cast<std::uint32_t>(per_ms) : 1U;
}

// The runtime's mode against a plant of `timing`: a real-time plant needs the paced loop, a
// stepped one a loop that may wait for each state.
rt::Mode mode_for(LinkTiming timing, rt::Mode mode, const std::string& run) {
  if (timing == LinkTiming::kRealtime) {
    if (mode == rt::Mode::kSerialCycle || mode == rt::Mode::kSingleThread) {
      throw std::runtime_error("run '" + run + "': the " + std::string(rt::mode_name(mode)) +
                               " runtime is not paced; against a real-time plant use --timing stepped");
    }
    return rt::Mode::kRealtime;
  }
  return mode == rt::Mode::kRealtime ? rt::Mode::kLockstep : mode;
}

std::optional<AxisRequest> request_of(ehlc_AxisRequestKind k) noexcept {
  switch (k) {
    case ehlc_REQUEST_ENABLE: return AxisRequest::kEnable;
    case ehlc_REQUEST_RESET: return AxisRequest::kReset;
    case ehlc_REQUEST_STOP: return AxisRequest::kStop;
  }
  return std::nullopt;
}

std::string join(const std::vector<std::string>& parts) {
  std::string s;
  for (const std::string& p : parts) s += (s.empty() ? "" : "; ") + p;
  return s;
}

}  // namespace

struct Controller::Impl {
  Impl(const NodeOptions& o, StopFlag& s)
      : options(o),
        stop(s),
        participant(make_node_participant(o.domain)),
        topics(participant.get()),
        transport(topics, o.axis, o.setpoint_topic, o.timing),
        telemetry(make_writer<ehlc_ControllerTelemetry>(topics, topics.telemetry, "ehlc_telemetry")),
        statistics(make_writer<ehlc_LoopStatistics>(topics, topics.loop_statistics, "ehlc_loop_statistics")),
        rule_base(make_writer<ehlc_RuleBaseInfo>(topics, topics.rule_base, "ehlc_rule_base")),
        run_writer(make_writer<ehlc_RunDescription>(topics, topics.run, "ehlc_run")),
        run_reader(make_run_reader(topics)),
        requests(make_request_reader(topics)),
        events(topics, o.axis, ehlc_ROLE_CONTROLLER),
        session(o.enable),
        started(std::chrono::steady_clock::now()),
        exposure(dds::exposure_warning(exposure_from_environment(static_cast<int>(o.domain)))) {
    if (!exposure.empty()) events.write(ehlc_EVENT_WARNING, 0, exposure);
  }

  static Reader<ehlc_AxisRequest> make_request_reader(const Topics& t) {
    Qos q;
    topic_qos("ehlc_axis_request", q);
    return {t.participant, t.axis_request, q, "ehlc_axis_request"};
  }

  // Takes the requests for this axis, answers each with answer_for(request) on ehlc_event
  // ("request enable #7 from ...: accepted, ..."), and to `out` when there is one; returns the
  // requests taken. Any thread but the fast one (the main thread, the watcher).
  template <typename AnswerFor>
  int take_requests(std::uint32_t index, std::ostream* out, AnswerFor&& answer_for) {
    int taken = 0;
    while (requests.take_each([&](const ehlc_AxisRequest& r) {
      if (r.actuator_id != options.axis) return;
      ++taken;
      const std::optional<AxisRequest> kind = request_of(r.request);
      const RequestAnswer a = kind ? answer_for(*kind) : RequestAnswer{false, {}, {}, "refused: an unknown request"};
      const std::string text = std::string("request ") + (kind ? axis_request_name(*kind) : "?") + " #" +
                               std::to_string(r.request_id) + " from " + (r.origin != nullptr ? r.origin : "?") + ": " +
                               (a.accepted ? "accepted: " : "") + a.text;
      events.write(a.accepted ? ehlc_EVENT_STATE : ehlc_EVENT_WARNING, index, text);
      if (out != nullptr) *out << "axis      " << text << "\n" << std::flush;
    }) > 0) {
    }
    return taken;
  }

  // kRequest: waits for the run's enable, answering requests; kAuto: the session's own enable,
  // none after a trip or a stop request (the stop flag set instead).
  void await_enable(const std::string& name, std::ostream& out) {
    const std::uint32_t index = next_index;
    // kAuto enables at once: a stop request meanwhile ends the session (as a signal would).
    (void)take_requests(index, &out, [this](AxisRequest r) {
      RequestAnswer a = session.request(r);
      if (r == AxisRequest::kStop && session.mode() == EnableMode::kAuto)
        stop.request("a stop request (ehlc axis stop)");
      return a;
    });
    if (session.enabled() || stop.requested()) return;
    if (!session.waits_for_requests()) {
      stop.request(session.state() == rt::AxisState::kFaulted ? "a trip: no automatic restart"
                                                              : "a stop request: no run starts again");
      return;
    }
    const std::string why = session.why_not_enabled() + "; run '" + name + "' waits";
    events.write(ehlc_EVENT_STATE, index, why);
    out << "axis      " << why << "\n" << std::flush;  // what tools and tests wait for
    for (;;) {
      (void)take_requests(index, &out, [this](AxisRequest r) { return session.request(r); });
      if (session.enabled() || time_up()) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  // Whether the stop flag is set, setting it when the node's time is up.
  bool time_up() const {
    if (options.max_seconds > 0 &&
        std::chrono::steady_clock::now() - started > std::chrono::duration<double>(options.max_seconds)) {
      stop.request("--max-seconds");
    }
    return stop.requested();
  }

  static Entity make_run_reader(const Topics& t) {
    Qos q;
    topic_qos("ehlc_run", q);
    return {dds_create_reader(t.participant, t.run.get(), q.get(), nullptr), "dds_create_reader(topic 'ehlc_run')"};
  }

  // The plant's description of run `index`, or DdsError after the peer timeout.
  ReceivedRun await_plant(std::uint32_t index) {
    const auto until = std::chrono::steady_clock::now() + options.peer_timeout;
    for (;;) {
      std::optional<ReceivedRun> found;
      for (ReceivedRun& r : take_runs(run_reader.get(), options.axis, ehlc_ROLE_PLANT)) {
        if (r.info.run_index != index) continue;
        if (found) refuse_second_plant(*found, r);
        found = std::move(r);
      }
      if (found) return *found;
      if (stop.requested())
        throw std::runtime_error(std::string("stopped (") + stop.why() + ") before the run started");
      if (std::chrono::steady_clock::now() > until) {
        throw DdsError("no plant answered on axis " + std::to_string(options.axis) + " within " +
                           std::to_string(options.peer_timeout.count()) + " ms (is `ehlc plant-node` running?)",
                       DDS_RETCODE_TIMEOUT);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  // Stops the link when the plant has sent no state for the peer timeout (the plant is gone);
  // the node's time up asks the axis for its orderly stop (as a signal does, through the flag).
  // Answers requests: a stop asks `axis` for its orderly stop (with --enable auto it ends the
  // session, as a signal does); an enable or a reset is refused while the run is under way.
  void watch(PlantLink& link, const IoPump& pump, const std::atomic<bool>& done, rt::AxisControl& axis,
             std::uint32_t index, std::ostream& out) {
    std::uint64_t seen = 0;
    auto since = std::chrono::steady_clock::now();
    while (!done.load(std::memory_order_acquire)) {
      tell_notices(index, out);
      watch_for_second_plant(index, out);
      (void)take_requests(index, nullptr, [&](AxisRequest r) {
        RequestAnswer a = AxisSession::request_during_run(r, axis.state());
        if (r == AxisRequest::kStop) {
          if (options.enable == EnableMode::kAuto) stop.request("a stop request (ehlc axis stop)");
          axis.request_stop();
        }
        return a;
      });
      const auto now = std::chrono::steady_clock::now();
      if (pump.states_taken() != seen) {
        seen = pump.states_taken();
        since = now;
      } else if (now - since > options.peer_timeout) {
        stop.request("no state from the plant within the peer timeout");
        link.stop();
        return;
      }
      (void)time_up();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  // Until the plant's endpoints have matched ours (by participant), refusing the run if another
  // participant answers it as its plant meanwhile, and once more after.
  void await_matched(const ReceivedRun& plant) {
    const auto others = [&] {
      for (const ReceivedRun& r : take_runs(run_reader.get(), options.axis, ehlc_ROLE_PLANT)) {
        if (r.info.run_index == plant.info.run_index) refuse_second_plant(plant, r);
      }
    };
    wait_matched({transport.command_writer()}, {transport.state_reader()}, plant.writer_participant,
                 options.peer_timeout, "axis " + std::to_string(options.axis), others);
    others();
  }

  // During a run: a participant other than the run's plant answering the run as its plant (a
  // plant node that came back, a stranger) is named once; the run stays bound to its plant, and
  // the other's states are refused as foreign.
  void watch_for_second_plant(std::uint32_t index, std::ostream& out) {
    for (const ReceivedRun& r : take_runs(run_reader.get(), options.axis, ehlc_ROLE_PLANT)) {
      if (r.info.run_index != index || told_second_plant ||
          std::memcmp(&r.writer_participant, &bound_plant, sizeof bound_plant) == 0)
        continue;
      told_second_plant = true;
      const std::string text = "participant " + guid_text(r.writer_participant) + " answered run " +
                               std::to_string(index + 1) + " as axis " + std::to_string(options.axis) +
                               "'s plant too; the run stays bound to its plant (participant " + guid_text(bound_plant) +
                               ")";
      events.write(ehlc_EVENT_WARNING, index, text);
      const std::lock_guard<std::mutex> lock(out_mutex);
      out << "dds       " << text << "\n" << std::flush;
    }
  }

  // Two participants answered the run as its plant (two plant nodes for one axis, or a stranger
  // that answered too): the run is refused, naming both, rather than bound to either.
  void refuse_second_plant(const ReceivedRun& first, const ReceivedRun& second) {
    if (std::memcmp(&first.writer_participant, &second.writer_participant, sizeof first.writer_participant) == 0)
      return;  // the same plant, describing itself again
    const std::string text = "run " + std::to_string(first.info.run_index + 1) +
                             " refused: two participants answered as axis " + std::to_string(options.axis) +
                             "'s plant (" + guid_text(first.writer_participant) + " and " +
                             guid_text(second.writer_participant) + "); one plant per axis";
    events.write(ehlc_EVENT_WARNING, first.info.run_index, text);
    throw std::runtime_error(text);
  }

  // What the I/O thread noticed in the state stream (StreamNotice), on stdout and as a warning
  // event: the first sample of each foreign writer, the first out of sequence of each kind.
  void tell_notices(std::uint32_t index, std::ostream& out) {
    while (const std::optional<StreamNotice> n = transport.pop_notice()) {
      std::ostringstream o;
      o << "states for axis " << options.axis;
      switch (n->kind) {
        case StreamNotice::Kind::kForeignWriter:
          o << " from participant " << guid_text(n->participant) << " refused: the axis is bound to the plant of run "
            << index + 1 << " (participant " << guid_text(bound_plant) << ")";
          break;
        case StreamNotice::Kind::kBackwards:
          o << " from the plant: sequence number " << n->sequence << " is not above the last one taken (" << n->bound
            << "): refused, and counted out of sequence";
          break;
        case StreamNotice::Kind::kAhead:
          o << " from the plant: sequence number " << n->sequence
            << " is more than the plant can have sent by now (at most " << n->bound
            << "): refused, and counted out of sequence";
          break;
      }
      const std::string text = o.str();
      events.write(ehlc_EVENT_WARNING, index, text);
      const std::lock_guard<std::mutex> lock(out_mutex);
      out << "dds       " << text << "\n" << std::flush;
    }
  }

  // Our description, the plant's (refused on a mismatch), the plant's endpoints matched; the
  // state stream bound to the participant that wrote the plant's description.
  void handshake(const RunInfo& d) {
    transport.discard_states();
    const std::int64_t described = rt::now_ns();  // the plant numbers no state of this run before
    write_run(run_writer, options.axis, d);
    const ReceivedRun plant = await_plant(d.run_index);
    const std::vector<std::string> diff = differences(d, plant.info);
    if (!diff.empty()) {
      const std::string text = "run '" + d.run_name + "' refused: the plant's description differs: " + join(diff);
      events.write(ehlc_EVENT_WARNING, d.run_index, text);
      throw std::runtime_error(text);
    }
    await_matched(plant);
    bound_plant = plant.writer_participant;
    told_second_plant = false;
    transport.bind({plant.writer_participant, options.bind_states, options.timing, described, d.period_ns});
  }

  // Tick 0's time: the phase offset after a state's arrival, the plant's clock placed by the
  // earliest of the first IoPump::kArrivals arrivals (the one least delayed; a state the I/O
  // thread took late, or that queued during the handshake, only places it later).
  std::int64_t phase(const PlantLink& link, const IoPump& pump, std::int64_t period_ns, const std::string& run) const {
    const auto until = std::chrono::steady_clock::now() + options.peer_timeout;
    while (pump.arrivals() < IoPump::kArrivals) {
      if (link.stopped() || std::chrono::steady_clock::now() > until) {
        throw std::runtime_error("run '" + run + "': no state from the plant before tick 0");
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    std::int64_t start = pump.earliest_origin_ns(period_ns) + options.phase_offset_ns;
    const std::int64_t now = rt::now_ns();
    if (start < now + period_ns) start += ((now + period_ns - start) / period_ns + 1) * period_ns;  // still to come
    return start;
  }

  // What the runtime hands on: records to `sink` and, decimated, to the telemetry topic; loop
  // statistics; each snapshot's rule-base information (on the learner thread).
  rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> observers(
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

  // Rules that changed (null or not, or their conclusion) since the last snapshot.
  std::uint32_t rules_changed(const fuzzy::RuleBase& rb) {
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

  // After the run: the I/O thread's real-time setup as events, the link's report, the stop event.
  void announce(const RunInfo& d, std::int64_t period_ns) {
    events.write(ehlc_EVENT_START, d.run_index,
                 "run '" + d.run_name + "' starts: " + std::to_string(d.ticks) + " ticks of " +
                     std::to_string(period_ns) + " ns, " +
                     (options.timing == LinkTiming::kStepped ? "stepped" : "realtime"));
  }

  // Cyclone's receive threads at their real-time priority (`--rt`): every state comes through
  // them. Printed and published before the first state; a refusal with `--require-rt` ends the
  // run before it starts.
  void raise_receive(std::uint32_t run, bool require, std::ostream& out) {
    const rt::RealtimeReport raised = raise_receive_threads(options.receive_priority);
    print_realtime_report(raised, out);
    for (const std::string& a : raised.applied) events.write(ehlc_EVENT_REALTIME_SETUP, run, a);
    for (const std::string& n : raised.not_applied) events.write(ehlc_EVENT_REALTIME_SETUP, run, "NOT applied: " + n);
    if (require && !raised.not_applied.empty()) throw rt::RealtimeRefused(raised.not_applied.front());
  }

  void finish(const RunInfo& d, const CompensationResult& result, const IoPump& pump, const PlantLink& link,
              std::ostream& out) {
    const auto setup = [&](const rt::RealtimeReport& r) {
      for (const std::string& a : r.applied) events.write(ehlc_EVENT_REALTIME_SETUP, d.run_index, a);
      for (const std::string& n : r.not_applied)
        events.write(ehlc_EVENT_REALTIME_SETUP, d.run_index, "NOT applied: " + n);
    };
    setup(pump.report());            // the runtime's threads: before tick 0 (observers)
    tell_notices(d.run_index, out);  // the I/O thread's last, after the watcher
    report.pump = pump.stats();
    report.stream = transport.stream();
    report.state_overflows = link.state_overflows();
    report.command_overflows = link.command_overflows();
    report.states_skipped = link.states_skipped();
    report.ended_early = result.ended_early;
    report.stop_reason = stop.why();
    const double period_s = static_cast<double>(d.period_ns) * 1e-9;
    std::ostringstream hash;
    hash << std::hex << result.command_hash;
    const std::string how =
        describe(result.stop, period_s) + (stop.why() != nullptr ? std::string(" on ") + stop.why() : "");
    events.write(ehlc_EVENT_STOP, d.run_index, "run '" + d.run_name + "' " + how + ", command hash " + hash.str());
    if (result.ended_early || rt::is_fault(result.stop.cause)) {
      out << "dds       run '" << d.run_name << "' ended after " << result.stats.ticks << " of " << d.ticks
          << " ticks: " << how << "\n";
    }
    if (const std::uint64_t shift = result.stats.start_shift_periods; shift > 0) {
      const std::string late = "tick 0 came " + std::to_string(shift) + " periods after its phased start (" +
                               std::to_string(static_cast<double>(shift) * period_s * 1e3) +
                               " ms): the run's setup outlasted it; the phase was kept";
      out << "dds       run '" << d.run_name << "': " << late << "\n";
      events.write(ehlc_EVENT_WARNING, d.run_index, late);
    }
  }

  NodeOptions options;
  StopFlag& stop;
  Participant participant;
  Topics topics;
  ControllerTransport transport;
  Writer<ehlc_ControllerTelemetry> telemetry;
  Writer<ehlc_LoopStatistics> statistics;
  Writer<ehlc_RuleBaseInfo> rule_base;
  Writer<ehlc_RunDescription> run_writer;
  Entity run_reader;
  Reader<ehlc_AxisRequest> requests;
  EventWriter events;
  AxisSession session;  // the main thread's
  std::chrono::steady_clock::time_point started;
  LinkReport report;
  std::vector<std::uint8_t> previous_null;  // the learner thread's: the last snapshot's null rules
  std::vector<double> previous_value;
  std::uint32_t run_index = 0;       // the run under way, for its events
  std::uint32_t next_index = 0;      // the run to come, for the events before it
  std::uint32_t skipped_unsent = 0;  // the telemetry thread's: skipped ticks not yet published
  std::string exposure;              // the start's warning: unsecured beyond loopback (dds/exposure.h)
  dds_guid_t bound_plant{};          // the run's plant (the handshake's), for the notices
  bool told_second_plant = false;    // the watcher's: a second plant answering the run, named once
  std::mutex out_mutex;              // `out` during a run: the watcher's notices, the runtime's report
};

Controller::Controller(const NodeOptions& options, StopFlag& stop) : impl_(std::make_unique<Impl>(options, stop)) {}
Controller::~Controller() = default;

const LinkReport& Controller::last_report() const noexcept { return impl_->report; }
const std::string& Controller::exposure_warning() const noexcept { return impl_->exposure; }
void Controller::await_enable(const std::string& run_name, std::ostream& out) { impl_->await_enable(run_name, out); }
const AxisSession& Controller::session() const noexcept { return impl_->session; }
LinkTiming Controller::timing() const noexcept { return impl_->options.timing; }

CompensationResult Controller::run(RunInfo d, const control::CompensationLaw& law, const fuzzy::RuleBase& model,
                                   rt::RuntimeConfig c, rt::SetpointSource& setpoints,
                                   const rt::RecordSink<control::CompensationSample>& sink, std::ostream& out,
                                   const LinkWrapper& wrap, const rt::SnapshotSink<fuzzy::RuleBase>& snapshots) {
  Impl& m = *impl_;
  const NodeOptions& o = m.options;
  d.role = ehlc_ROLE_CONTROLLER;
  d.timing = o.timing;
  c.loop.mode = mode_for(o.timing, c.loop.mode, d.run_name);
  if (!m.session.enabled()) {
    throw std::logic_error("run '" + d.run_name + "' not enabled: " + m.session.why_not_enabled());
  }
  m.next_index = d.run_index;

  m.handshake(d);

  PlantLink link(o.timing);
  // The I/O thread is real-time when the fast thread is (the run's real-time setup).
  const bool rt_setup = c.threads.fast.enabled;
  const SpinWindow spin = spin_window(c.loop.period_ns, rt_setup);
  if (rt_setup && o.receive_priority > 0) m.raise_receive(d.run_index, c.threads.require, out);
  std::optional<SetpointLink> topic_setpoints;
  if (o.setpoint_topic) topic_setpoints.emplace(setpoints);
  IoPump pump(link, m.transport, o.poll_ns, rt_setup ? o.io_thread : rt::ThreadRealtimeConfig{}, spin,
              topic_setpoints ? &*topic_setpoints : nullptr);
  std::atomic<bool> done{false};
  rt::AxisControl axis;
  std::thread watcher([&] { m.watch(link, pump, done, axis, d.run_index, out); });
  struct Joiner {  // the watcher ends with the run, or with this scope, whichever way it is left
    std::atomic<bool>& done;
    std::thread& t;
    void join() {
      done.store(true, std::memory_order_release);
      if (t.joinable()) t.join();
    }
    ~Joiner() { join(); }
  } joiner{done, watcher};

  if (o.timing == LinkTiming::kRealtime) {
    c.loop.start_ns = m.phase(link, pump, c.loop.period_ns, d.run_name);
    pump.spin_around_ticks(c.loop.start_ns, c.loop.period_ns);
  }

  const double period_s = static_cast<double>(c.loop.period_ns) * 1e-9;
  const std::uint32_t every = telemetry_every(o, c.loop.period_ns);
  m.report = LinkReport{};
  m.run_index = d.run_index;
  const auto observers = m.observers(sink, period_s, every, out, snapshots);

  m.announce(d, c.loop.period_ns);
  rt::PlantIo& boundary = wrap ? wrap(link) : link;
  rt::SetpointSource& followed = topic_setpoints ? static_cast<rt::SetpointSource&>(*topic_setpoints) : setpoints;
  const AttachedAxis attached(&m.stop, axis);
  m.session.started();
  CompensationResult result = rt::run(boundary, followed, law, model, c, observers, &axis);
  m.session.ended(result.stop);
  pump.join();
  joiner.join();                                            // before `out` is the main thread's again
  dispose_run(m.run_writer, o.axis, ehlc_ROLE_CONTROLLER);  // over: a plant that joins later serves nothing
  m.next_index = d.run_index + 1;
  m.finish(d, result, pump, link, out);
  return result;
}

}  // namespace ehlc::io::dds
