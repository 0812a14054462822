// The DDS nodes' shared pieces (dds/transport.h).
#include "ehlc/io/dds/transport.h"

#include <cmath>
#include <cstring>
#include <iomanip>
#include <sstream>
#include <thread>

#include "ehlc/io/dds/topics.h"
#include "ehlc/rt/clock.h"

namespace ehlc::io::dds {
namespace {

Entity topic_entity(dds_entity_t participant, const char* name) {
  const TopicSpec& spec = topic(name);
  Qos q;
  apply(spec.qos, q);
  return make_topic(participant, *spec.type, name, q);
}

// A string the loaned sample owns, or "".
std::string str(const char* s) { return s != nullptr ? s : ""; }

template <typename T>
std::string value_text(const T& v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

}  // namespace

Topics::Topics(dds_entity_t p)
    : participant(p),
      state(topic_entity(p, "ehlc_actuator_state")),
      command(topic_entity(p, "ehlc_actuator_command")),
      setpoint(topic_entity(p, "ehlc_setpoint")),
      telemetry(topic_entity(p, "ehlc_telemetry")),
      loop_statistics(topic_entity(p, "ehlc_loop_statistics")),
      rule_base(topic_entity(p, "ehlc_rule_base")),
      run(topic_entity(p, "ehlc_run")),
      event(topic_entity(p, "ehlc_event")),
      axis_request(topic_entity(p, "ehlc_axis_request")) {}

void topic_qos(const std::string& name, Qos& qos) { apply(topic(name).qos, qos); }

// ---- conversions

ehlc_ActuatorState to_state(std::uint16_t axis, const control::SensorFrame& f) noexcept {
  ehlc_ActuatorState s{};
  s.actuator_id = axis;
  s.sequence_number = f.sequence;
  s.plant_time_ns = f.plant_time_ns;
  s.position_m = f.y_m;
  s.velocity_m_s = f.v_m_s;
  s.motor_speed_rad_s = f.omega_rad_s;
  s.load_pressure_pa = f.load_pressure_pa;
  s.accumulator_pa = f.accumulator_pa;
  s.temperature_c = f.temperature_c;
  s.valid = f.valid;
  s.drive = f.drive;
  return s;
}

control::SensorFrame to_frame(const ehlc_ActuatorState& s) noexcept {
  control::SensorFrame f;
  f.sequence = s.sequence_number;
  f.plant_time_ns = s.plant_time_ns;
  f.y_m = s.position_m;
  f.v_m_s = s.velocity_m_s;
  f.omega_rad_s = s.motor_speed_rad_s;
  f.load_pressure_pa = s.load_pressure_pa;
  f.accumulator_pa = s.accumulator_pa;
  f.temperature_c = s.temperature_c;
  f.valid = s.valid;
  f.drive = s.drive;
  return f;
}

ehlc_ActuatorCommand to_command(std::uint16_t axis, std::uint64_t state_sequence, std::int64_t time_ns,
                                const control::Command& c) noexcept {
  ehlc_ActuatorCommand out{};
  out.actuator_id = axis;
  out.state_sequence = state_sequence;
  out.controller_time_ns = time_ns;
  out.motor_speed_rad_s = c.omega_ref_rad_s;
  switch (c.mode) {
    case control::CommandMode::kRun: out.mode = ehlc_COMMAND_RUN; break;
    case control::CommandMode::kHold: out.mode = ehlc_COMMAND_HOLD; break;
    case control::CommandMode::kBrake: out.mode = ehlc_COMMAND_BRAKE; break;
  }
  return out;
}

control::Command to_command(const ehlc_ActuatorCommand& c) noexcept {
  control::Command out;
  out.omega_ref_rad_s = c.motor_speed_rad_s;
  out.mode = c.mode == ehlc_COMMAND_BRAKE  ? control::CommandMode::kBrake
             : c.mode == ehlc_COMMAND_HOLD ? control::CommandMode::kHold
                                           : control::CommandMode::kRun;
  return out;
}

TimedSetpoint to_setpoint(const ehlc_Setpoint& s) noexcept {
  TimedSetpoint timed;
  timed.apply_tick = s.apply_tick;
  control::Setpoint& out = timed.setpoint;
  out.y_m = s.position_m;
  out.has_velocity = s.has_velocity;
  out.v_m_s = s.has_velocity ? s.velocity_m_s : 0.0;
  out.has_acceleration = s.has_acceleration;
  out.a_m_s2 = s.has_acceleration ? s.acceleration_m_s2 : 0.0;
  return timed;
}

// ---- the run description

std::uint64_t fnv1a(std::string_view bytes, std::uint64_t hash) noexcept {
  for (const char c : bytes) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

namespace {

struct FieldHash {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  void add(double v) noexcept {
    char b[sizeof v];
    std::memcpy(b, &v, sizeof v);
    h = fnv1a(std::string_view(b, sizeof b), h);
  }
  void add(std::uint64_t v) noexcept {
    char b[sizeof v];
    std::memcpy(b, &v, sizeof v);
    h = fnv1a(std::string_view(b, sizeof b), h);
  }
};

}  // namespace

std::uint64_t parameter_hash(const plant::ActuatorParams& p, const plant::ActuatorDrift& d,
                             const plant::SensorNoise& n) noexcept {
  FieldHash f;
  for (const double v : {p.motor_time_constant_s,
                         p.max_speed_rad_s,
                         p.max_accel_rad_s2,
                         p.displacement_m3_rad,
                         p.internal_leakage_m3_s_pa,
                         p.external_leakage_m3_s_pa,
                         p.bore_m,
                         p.rod_m,
                         p.stroke_m,
                         p.dead_volume_cap_m3,
                         p.dead_volume_rod_m3,
                         p.moving_mass_kg,
                         p.load_mass_kg,
                         p.incline_deg,
                         p.stiction_n,
                         p.coulomb_n,
                         p.stribeck_speed_m_s,
                         p.viscous_n_s_m,
                         p.accumulator_pa,
                         p.makeup_crack_pa,
                         p.makeup_gain_m3_s_pa,
                         p.relief_pa,
                         p.relief_gain_m3_s_pa,
                         p.holding_valve_engage_s,
                         p.holding_valve_release_s,
                         p.holding_valve_leakage_m3_s_pa,
                         p.oil_bulk_modulus_pa,
                         p.bulk_modulus_per_k,
                         p.air_fraction,
                         p.temperature_c,
                         p.reference_temperature_c,
                         p.viscosity_per_k,
                         p.substep_s}) {
    f.add(v);
  }
  f.add(static_cast<std::uint64_t>(d.enabled));
  for (const double v : {d.duration_s, d.accumulator_end_pa, d.temperature_end_c}) f.add(v);
  f.add(static_cast<std::uint64_t>(n.adc_bits));
  for (const double v : {n.position_std_m, n.speed_std_m_s, n.omega_std_rad_s, n.pressure_std_pa, n.position_span_m,
                         n.speed_span_m_s, n.omega_span_rad_s, n.pressure_span_pa}) {
    f.add(v);
  }
  return f.h;
}

std::vector<std::string> differences(const RunInfo& c, const RunInfo& p) {
  std::vector<std::string> out;
  const auto cmp = [&out](const char* field, const auto& a, const auto& b) {
    if (a != b) out.push_back(std::string(field) + " (controller " + value_text(a) + ", plant " + value_text(b) + ")");
  };
  cmp("run_index", c.run_index, p.run_index);
  cmp("scenario_name", c.scenario_name, p.scenario_name);
  cmp("run_name", c.run_name, p.run_name);
  cmp("scenario_hash", c.scenario_hash, p.scenario_hash);
  cmp("time_scale", c.time_scale, p.time_scale);
  cmp("parameter_hash", c.parameter_hash, p.parameter_hash);
  cmp("seed", c.seed, p.seed);
  cmp("period_ns", c.period_ns, p.period_ns);
  cmp("substep_s", c.substep_s, p.substep_s);
  cmp("ticks", c.ticks, p.ticks);
  cmp("initial_position_m", c.initial_position_m, p.initial_position_m);
  cmp("timing", static_cast<int>(c.timing), static_cast<int>(p.timing));
  return out;
}

void write_run(Writer<ehlc_RunDescription>& w, std::uint16_t axis, const RunInfo& d) {
  ehlc_RunDescription s{};
  s.actuator_id = axis;
  s.role = d.role;
  s.run_index = d.run_index;
  s.run_count = d.run_count;
  // The generated type holds char*; dds_write only reads them.
  s.scenario_name = const_cast<char*>(
      d.scenario_name.c_str());  // NOLINT(cppcoreguidelines-pro-type-const-cast): write only reads the strings
  s.run_name = const_cast<char*>(
      d.run_name.c_str());  // NOLINT(cppcoreguidelines-pro-type-const-cast): write only reads the strings
  s.scenario_text = const_cast<char*>(
      d.scenario_text.c_str());  // NOLINT(cppcoreguidelines-pro-type-const-cast): write only reads the strings
  s.scenario_hash = d.scenario_hash;
  s.time_scale = d.time_scale;
  s.parameter_hash = d.parameter_hash;
  s.seed = d.seed;
  s.period_ns = d.period_ns;
  s.substep_s = d.substep_s;
  s.ticks = d.ticks;
  s.initial_position_m = d.initial_position_m;
  s.timing = d.timing == LinkTiming::kStepped ? ehlc_TIMING_STEPPED : ehlc_TIMING_REALTIME;
  w.write(s);
}

void dispose_run(Writer<ehlc_RunDescription>& w, std::uint16_t axis, std::uint16_t role) {
  ehlc_RunDescription key{};  // the key's members; dds_dispose reads no other
  key.actuator_id = axis;
  key.role = role;
  (void)check(dds_dispose(w.entity().get(), &key), "dds_dispose(topic 'ehlc_run')");
}

std::optional<ReceivedRun> take_run(dds_entity_t reader, std::uint16_t axis, std::uint16_t role, bool alive_only) {
  std::vector<ReceivedRun> all = take_runs(reader, axis, role, alive_only);
  if (all.empty()) return std::nullopt;
  return std::move(all.back());
}

std::vector<ReceivedRun> take_runs(dds_entity_t reader, std::uint16_t axis, std::uint16_t role, bool alive_only) {
  std::vector<ReceivedRun> taken;
  for (;;) {
    void* samples[1] = {nullptr};  // loaned: the type holds strings
    dds_sample_info_t info;
    const dds_return_t n = check(dds_take(reader, samples, &info, 1, 1), "dds_take(topic 'ehlc_run')");
    if (n == 0) break;
    const auto* s = static_cast<const ehlc_RunDescription*>(samples[0]);
    const bool alive = info.instance_state == DDS_IST_ALIVE;
    if (info.valid_data && s->actuator_id == axis && s->role == role && (alive || !alive_only)) {
      ReceivedRun r;
      r.info.role = s->role;
      r.info.run_index = s->run_index;
      r.info.run_count = s->run_count;
      r.info.scenario_name = str(s->scenario_name);
      r.info.run_name = str(s->run_name);
      r.info.scenario_text = str(s->scenario_text);
      r.info.scenario_hash = s->scenario_hash;
      r.info.time_scale = s->time_scale;
      r.info.parameter_hash = s->parameter_hash;
      r.info.seed = s->seed;
      r.info.period_ns = s->period_ns;
      r.info.substep_s = s->substep_s;
      r.info.ticks = s->ticks;
      r.info.initial_position_m = s->initial_position_m;
      r.info.timing = s->timing == ehlc_TIMING_STEPPED ? LinkTiming::kStepped : LinkTiming::kRealtime;
      dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, info.publication_handle);
      if (ep != nullptr) {
        std::memcpy(&r.writer_participant, &ep->participant_key, sizeof r.writer_participant);
        dds_builtintopic_free_endpoint(ep);
      }
      taken.push_back(std::move(r));
    }
    (void)check(dds_return_loan(reader, samples, n), "dds_return_loan(topic 'ehlc_run')");
  }
  return taken;
}

// ---- events

EventWriter::EventWriter(const Topics& t, std::uint16_t axis, std::uint16_t role)
    : writer_(make_writer<ehlc_Event>(t, t.event, "ehlc_event")), axis_(axis), role_(role) {}

void EventWriter::write(ehlc_EventKind kind, std::uint32_t run_index, const std::string& text) {
  ehlc_Event e{};
  e.actuator_id = axis_;
  e.sequence_number = sequence_.fetch_add(1, std::memory_order_relaxed);
  e.time_ns = rt::now_ns();
  e.kind = kind;
  e.role = role_;
  e.run_index = run_index;
  e.text =
      const_cast<char*>(text.c_str());  // NOLINT(cppcoreguidelines-pro-type-const-cast): write only reads the string
  writer_.write(e);
}

void state_qos(LinkTiming timing, Qos& q) {
  topic_qos("ehlc_actuator_state", q);
  if (timing == LinkTiming::kRealtime) q.best_effort();
}

// ---- matching

bool matched_with(dds_entity_t endpoint, bool writer, const dds_guid_t& peer) {
  dds_instance_handle_t handles[64];
  const dds_return_t n = writer ? dds_get_matched_subscriptions(endpoint, handles, 64)
                                : dds_get_matched_publications(endpoint, handles, 64);
  (void)check(n, writer ? "dds_get_matched_subscriptions" : "dds_get_matched_publications");
  for (dds_return_t i = 0; i < n && i < 64; ++i) {
    dds_builtintopic_endpoint_t* ep = writer ? dds_get_matched_subscription_data(endpoint, handles[i])
                                             : dds_get_matched_publication_data(endpoint, handles[i]);
    if (ep == nullptr) continue;  // unmatched meanwhile
    const bool same = std::memcmp(&ep->participant_key, &peer, sizeof peer) == 0;
    dds_builtintopic_free_endpoint(ep);
    if (same) return true;
  }
  return false;
}

void wait_matched(const std::vector<dds_entity_t>& writers, const std::vector<dds_entity_t>& readers,
                  const dds_guid_t& peer, std::chrono::milliseconds timeout, const std::string& what,
                  const std::function<void()>& meanwhile) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (meanwhile) meanwhile();
    bool all = true;
    for (const dds_entity_t w : writers) all = all && matched_with(w, true, peer);
    for (const dds_entity_t r : readers) all = all && matched_with(r, false, peer);
    if (all) return;
    if (std::chrono::steady_clock::now() > until) {
      throw DdsError(what + ": the peer's endpoints did not match within " + std::to_string(timeout.count()) + " ms",
                     DDS_RETCODE_TIMEOUT);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

std::string guid_text(const dds_guid_t& g) {
  std::ostringstream s;
  s << std::hex << std::setfill('0');
  for (const unsigned char b : g.v) s << std::setw(2) << static_cast<unsigned>(b);
  return s.str();
}

// ---- binding a stream to the run's peer

void WriterBinding::bind(const dds_guid_t& participant, bool enforce) {
  bound_ = participant;
  enforce_ = enforce;
  writers_.clear();
  foreign_writers_ = 0;
}

WriterBinding::Seen WriterBinding::check(dds_entity_t reader, dds_instance_handle_t writer, dds_guid_t& participant) {
  for (const auto& [handle, bound] : writers_) {
    if (handle == writer) return bound ? Seen::kBound : Seen::kForeign;
  }
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, writer);
  if (ep == nullptr) return Seen::kGone;  // unmatched meanwhile: nothing to bind it to
  std::memcpy(&participant, &ep->participant_key, sizeof participant);
  dds_builtintopic_free_endpoint(ep);
  const bool bound = !enforce_ || std::memcmp(&participant, &bound_, sizeof participant) == 0;
  if (writers_.size() >= kRemembered) return bound ? Seen::kBound : Seen::kForeign;
  writers_.emplace_back(writer, bound);
  if (bound) return Seen::kBound;
  ++foreign_writers_;
  return Seen::kNewForeign;
}

// ---- the controller's transport

namespace {

Reader<ehlc_ActuatorState> make_state_reader(const Topics& t, LinkTiming timing) {
  Qos q;
  state_qos(timing, q);
  return {t.participant, t.state, q, "ehlc_actuator_state"};
}

}  // namespace

ControllerTransport::ControllerTransport(const Topics& t, std::uint16_t axis, bool setpoints, LinkTiming timing)
    : axis_(axis),
      states_(make_state_reader(t, timing)),
      commands_(make_writer<ehlc_ActuatorCommand>(t, t.command, "ehlc_actuator_command")),
      waitset_(dds_create_waitset(t.participant), "dds_create_waitset(controller I/O)"),
      condition_(dds_create_readcondition(states_.entity().get(), DDS_ANY_STATE),
                 "dds_create_readcondition(topic 'ehlc_actuator_state')"),
      interrupt_(dds_create_guardcondition(t.participant), "dds_create_guardcondition(controller I/O)") {
  (void)check(dds_waitset_attach(waitset_.get(), condition_.get(), 0),
              "dds_waitset_attach(topic 'ehlc_actuator_state')");
  (void)check(dds_waitset_attach(waitset_.get(), interrupt_.get(), 1), "dds_waitset_attach(guard condition)");
  if (setpoints) {
    Qos q;
    topic_qos("ehlc_setpoint", q);
    setpoints_.emplace(t.participant, t.setpoint, q, "ehlc_setpoint");
    // A setpoint wakes the state thread too: it is taken when it comes, not at the next state.
    setpoint_condition_ = Entity(dds_create_readcondition(setpoints_->entity().get(), DDS_ANY_STATE),
                                 "dds_create_readcondition(topic 'ehlc_setpoint')");
    (void)check(dds_waitset_attach(waitset_.get(), setpoint_condition_.get(), 2),
                "dds_waitset_attach(topic 'ehlc_setpoint')");
  }
}

void ControllerTransport::take_setpoints(const std::function<void(const TimedSetpoint&)>& on) {
  if (!setpoints_) return;
  while (const std::optional<ehlc_Setpoint> s = setpoints_->take()) {
    if (s->actuator_id == axis_ && std::isfinite(s->position_m)) on(to_setpoint(*s));
  }
}

void ControllerTransport::wait_until(std::int64_t until_ns) {
  // The waitset's clock is the wall clock (dds_time); wait for the same span.
  const std::int64_t span = until_ns - rt::now_ns();
  if (span <= 0) return;
  dds_attach_t triggered[1];
  const dds_return_t rc = dds_waitset_wait(waitset_.get(), triggered, 1, span);
  if (rc < 0) throw DdsError("dds_waitset_wait(controller I/O)", rc);  // the text only on failure
}

void ControllerTransport::interrupt() {
  (void)check(dds_set_guardcondition(interrupt_.get(), true), "dds_set_guardcondition(controller I/O)");
}

bool ControllerTransport::call_on_states(std::function<void()> on_data) {
  on_states_ = std::move(on_data);
  dds_listener_t* l = dds_create_listener(this);
  if (l == nullptr) return false;
  dds_lset_data_available(l, [](dds_entity_t, void* self) { static_cast<ControllerTransport*>(self)->on_states_(); });
  const dds_return_t rc = dds_set_listener(states_.entity().get(), l);
  dds_delete_listener(l);
  (void)check(rc, "dds_set_listener(topic 'ehlc_actuator_state')");
  const dds_return_t detached = dds_waitset_detach(waitset_.get(), condition_.get());
  if (detached < 0) {
    // no listener left behind on a failure: its caller does not take it back
    (void)dds_set_listener(states_.entity().get(), nullptr);
    (void)check(detached, "dds_waitset_detach(topic 'ehlc_actuator_state')");
  }
  return true;
}

void ControllerTransport::stop_calling_on_states() {
  (void)check(dds_set_listener(states_.entity().get(), nullptr), "dds_set_listener(topic 'ehlc_actuator_state')");
  (void)check(dds_waitset_attach(waitset_.get(), condition_.get(), 0),
              "dds_waitset_attach(topic 'ehlc_actuator_state')");
}

void ControllerTransport::take_states(const std::function<void(const control::SensorFrame&)>& on) {
  dds_sample_info_t info;
  while (const std::optional<ehlc_ActuatorState> s = states_.take(info)) {
    if (s->actuator_id == axis_) take_state(*s, info, on);
  }
}

// The bound plant's states alone, before anything reads their values (a stranger's NaN is
// refused as foreign, not as invalid sensor data), and only those in sequence.
void ControllerTransport::take_state(const ehlc_ActuatorState& s, const dds_sample_info_t& info,
                                     const std::function<void(const control::SensorFrame&)>& on) {
  const std::int64_t now = rt::now_ns();
  dds_guid_t writer{};
  switch (writers_.check(states_.entity().get(), info.publication_handle, writer)) {
    case WriterBinding::Seen::kBound: break;
    case WriterBinding::Seen::kNewForeign:
      notice({StreamNotice::Kind::kForeignWriter, writer, s.sequence_number, 0, now});
      [[fallthrough]];
    case WriterBinding::Seen::kForeign: ++foreign_; return;
    case WriterBinding::Seen::kGone: return;
  }
  const std::uint64_t limit = binding_.timing == LinkTiming::kStepped
                                  ? command_sequence_  // state k + 1 answers command k
                                  : realtime_limit(binding_.since_ns, now, binding_.period_ns);
  switch (sequence_.check(s.sequence_number, limit)) {
    case SequenceCheck::Verdict::kTaken: on(to_frame(s)); return;
    case SequenceCheck::Verdict::kEarlierRun: return;  // the plant's last run, published after our discard
    case SequenceCheck::Verdict::kBackwards:
      if (!std::exchange(noticed_backwards_, true))
        notice({StreamNotice::Kind::kBackwards, writer, s.sequence_number, sequence_.last(), now});
      return;
    case SequenceCheck::Verdict::kAhead:
      if (!std::exchange(noticed_ahead_, true))
        notice({StreamNotice::Kind::kAhead, writer, s.sequence_number, limit, now});
      return;
  }
}

void ControllerTransport::write_command(const CommandSample& c) {
  ehlc_ActuatorCommand out = to_command(axis_, c.state_sequence, rt::now_ns(), c.command);
  out.sequence_number = command_sequence_++;
  commands_.write(out);
}

void ControllerTransport::discard_states() {
  while (states_.take()) {
  }
}

void ControllerTransport::bind(const StateBinding& b) {
  (void)check(dds_set_guardcondition(interrupt_.get(), false), "dds_set_guardcondition(controller I/O)");
  binding_ = b;
  writers_.bind(b.plant, b.enforce);
  sequence_ = SequenceCheck{};
  foreign_ = 0;
  command_sequence_ = 0;
  noticed_backwards_ = false;
  noticed_ahead_ = false;
}

StateStream ControllerTransport::stream() const noexcept { return {sequence_, foreign_, writers_.foreign_writers()}; }

}  // namespace ehlc::io::dds
