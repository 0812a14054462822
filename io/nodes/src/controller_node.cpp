// The controller node (nodes/controller_node.h): its endpoints, the enable before each run, and
// the run: the handshake (controller_binding.cpp), the I/O thread and the watcher
// (controller_watch.cpp) started, tick 0 phased, the runtime run with its observers
// (controller_publish.cpp), then the run's report.
#include "ehlc/io/nodes/controller_node.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "controller_impl.h"
#include "ehlc/io/base/realtime_report.h"
#include "ehlc/io/dds/exposure.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/realtime_setup.h"

namespace ehlc::io::dds {
namespace {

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

}  // namespace

Controller::Impl::Impl(const NodeOptions& o, StopFlag& s)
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

Reader<ehlc_AxisRequest> Controller::Impl::make_request_reader(const Topics& t) {
  Qos q;
  topic_qos("ehlc_axis_request", q);
  return {t.participant, t.axis_request, q, "ehlc_axis_request"};
}

std::optional<AxisRequest> Controller::Impl::request_of(ehlc_AxisRequestKind k) noexcept {
  switch (k) {
    case ehlc_REQUEST_ENABLE: return AxisRequest::kEnable;
    case ehlc_REQUEST_RESET: return AxisRequest::kReset;
    case ehlc_REQUEST_STOP: return AxisRequest::kStop;
    case ehlc_REQUEST_FREEZE: return AxisRequest::kFreeze;
    case ehlc_REQUEST_LEARN: return AxisRequest::kLearn;
    case ehlc_REQUEST_REVERT: return AxisRequest::kRevert;
  }
  return std::nullopt;
}

void Controller::Impl::await_enable(const std::string& name, std::ostream& out, const std::function<void()>& beat) {
  const std::uint32_t index = next_index;
  // kAuto enables at once: a stop request meanwhile ends the session (as a signal would).
  (void)take_requests(index, &out, [this](AxisRequest r, const ehlc_AxisRequest& sample) {
    RequestAnswer a = session.request(r, sample.checkpoint);
    if (r == AxisRequest::kStop && session.mode() == EnableMode::kAuto) stop.request("a stop request (ehlc axis stop)");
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
    (void)take_requests(index, &out, [this](AxisRequest r, const ehlc_AxisRequest& sample) {
      return session.request(r, sample.checkpoint);
    });
    if (session.enabled() || time_up()) return;
    if (beat) beat();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

bool Controller::Impl::time_up() const {
  if (options.max_seconds > 0 &&
      std::chrono::steady_clock::now() - started > std::chrono::duration<double>(options.max_seconds)) {
    stop.request("--max-seconds");
  }
  return stop.requested();
}

std::int64_t Controller::Impl::phase(const PlantLink& link, const IoPump& pump, std::int64_t period_ns,
                                     const std::string& run, std::uint64_t& first_sequence) const {
  const auto until = std::chrono::steady_clock::now() + options.peer_timeout;
  while (pump.arrivals() < IoPump::kArrivals) {
    if (link.stopped() || std::chrono::steady_clock::now() > until) {
      throw std::runtime_error("run '" + run + "': no state from the plant before tick 0");
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const std::int64_t origin = pump.earliest_origin_ns(period_ns);
  std::int64_t start = origin + options.phase_offset_ns;
  const std::int64_t now = rt::now_ns();
  if (start < now + period_ns) start += ((now + period_ns - start) / period_ns + 1) * period_ns;  // still to come
  first_sequence = static_cast<std::uint64_t>((start - options.phase_offset_ns - origin) / period_ns);
  return start;
}

void Controller::Impl::announce(const RunInfo& d, std::int64_t period_ns) {
  events.write(ehlc_EVENT_START, d.run_index,
               "run '" + d.run_name + "' starts: " + std::to_string(d.ticks) + " ticks of " +
                   std::to_string(period_ns) + " ns, " +
                   (options.timing == LinkTiming::kStepped ? "stepped" : "realtime"));
}

void Controller::Impl::raise_receive(std::uint32_t run, bool require, std::ostream& out) {
  const rt::RealtimeReport raised = raise_receive_threads(options.receive_priority);
  print_realtime_report(raised, out);
  for (const std::string& a : raised.applied) events.write(ehlc_EVENT_REALTIME_SETUP, run, a);
  for (const std::string& n : raised.not_applied) events.write(ehlc_EVENT_REALTIME_SETUP, run, "NOT applied: " + n);
  if (require && !raised.not_applied.empty()) throw rt::RealtimeRefused(raised.not_applied.front());
}

void Controller::Impl::finish(const RunInfo& d, const CompensationResult& result, const IoPump& pump,
                              const PlantLink& link, std::ostream& out) {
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
  report.on_arrival = link.ticks_on_arrival();
  report.arrival_ticks = result.stats.arrival_ticks;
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

Controller::Controller(const NodeOptions& options, StopFlag& stop) : impl_(std::make_unique<Impl>(options, stop)) {}
Controller::~Controller() = default;

const LinkReport& Controller::last_report() const noexcept { return impl_->report; }
const std::string& Controller::exposure_warning() const noexcept { return impl_->exposure; }
void Controller::await_enable(const std::string& run_name, std::ostream& out, const std::function<void()>& beat) {
  impl_->await_enable(run_name, out, beat);
}
const AxisSession& Controller::session() const noexcept { return impl_->session; }
AxisSession& Controller::session() noexcept { return impl_->session; }
LinkTiming Controller::timing() const noexcept { return impl_->options.timing; }

bool Controller::plant_matched() const {
  dds_subscription_matched_status_t s{};
  return dds_get_subscription_matched_status(impl_->transport.state_reader(), &s) == DDS_RETCODE_OK &&
         s.current_count > 0;
}

CompensationResult Controller::run(RunInfo d, const control::CompensationLaw& law, const fuzzy::RuleBase& model,
                                   rt::RuntimeConfig c, rt::SetpointSource& setpoints,
                                   const rt::RecordSink<control::CompensationSample>& sink, std::ostream& out,
                                   const LinkWrapper& wrap, const rt::SnapshotSink<fuzzy::RuleBase>& snapshots,
                                   rt::AxisControl* external_axis) {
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
  if (rt_setup && o.receive_priority > 0) m.raise_receive(d.run_index, c.threads.require, out);
  std::optional<SetpointLink> topic_setpoints;
  if (o.setpoint_topic) topic_setpoints.emplace(setpoints);
  IoPump pump(link, m.transport, o.timing, o.poll_ns,
              rt_setup ? IoPlacement{o.io_thread, o.io_state_thread} : IoPlacement{},
              topic_setpoints ? &*topic_setpoints : nullptr, o.state_handoff);
  std::atomic<bool> done{false};
  rt::AxisControl own_axis;
  rt::AxisControl& axis = external_axis != nullptr ? *external_axis : own_axis;
  std::thread watcher([&] { m.watch(link, pump, done, axis, d.run_index, out); });
  (void)rt::name_thread(watcher, "ehlc-watch");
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
    std::uint64_t first_sequence = 0;
    c.loop.start_ns = m.phase(link, pump, c.loop.period_ns, d.run_name, first_sequence);
    if (o.tick == TickStart::kArrival) {
      link.tick_on_arrival(first_sequence);
      // the plant's clock, not ours (docs/dds.md); at least 1 ns, as 0 would stop following it
      c.loop.follow_arrivals_ns = std::max<std::int64_t>(o.phase_offset_ns, 1);
    }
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
  if (topic_setpoints && topic_setpoints->taken() > 0) {
    out << "dds       run '" << d.run_name << "': " << topic_setpoints->taken() << " setpoints from ehlc_setpoint, "
        << topic_setpoints->late() << " after their tick\n";
  }
  return result;
}

}  // namespace ehlc::io::dds
