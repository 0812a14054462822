// PlantLink and IoPump (dds/io_pump.h).
#include "ehlc/io/dds/io_pump.h"

#include <sys/prctl.h>
#include <sys/resource.h>

#include <algorithm>
#include <exception>
#include <string>
#include <thread>

#include "ehlc/rt/clock.h"
#include "ehlc/rt/realtime_setup.h"

namespace ehlc::io {
// [rt-begin] the fast thread's side of the link
bool PlantLink::read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept {
  read_ns_ = rt::now_ns();
  if (timing_ == LinkTiming::kStepped) {
    const std::uint64_t want = first_sequence_ + tick;
    for (;;) {
      const std::optional<StateSample> s = states_.try_pop();
      if (!s) {
        if (stopped()) return false;
        std::this_thread::yield();  // lockstep only: the plant steps when our command arrives
        continue;
      }
      if (s->frame.sequence < want) {
        skipped_.store(skipped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        continue;  // a repeat of a state already answered
      }
      last_ = *s;
      have_last_ = true;
      out = s->frame;
      return s->frame.sequence == want;  // a later state means ours was lost: a sensor miss
    }
  }
  bool fresh = false;
  // Bounded: the ring holds at most kCapacity states.
  for (std::size_t i = 0; i < kCapacity; ++i) {
    const std::optional<StateSample> s = states_.try_pop();
    if (!s) break;
    if (have_last_ && s->frame.sequence <= last_.frame.sequence) continue;  // stale or repeated
    if (fresh) skipped_.store(skipped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    last_ = *s;
    have_last_ = true;
    fresh = true;
  }
  if (fresh) out = last_.frame;
  return fresh;
}

std::int64_t PlantLink::wait_from_rt(std::uint64_t tick, std::int64_t deadline_ns) noexcept {
  if (!on_arrival_ || timing_ != LinkTiming::kRealtime) {
    rt::sleep_until_ns(deadline_ns);
    return deadline_ns;
  }
  const std::uint64_t want = first_sequence_ + tick + 1;  // newest_pushed_ counts from 1
  // Bounded: each pass ends in a state pushed, a signal or the deadline; a ring's worth of
  // states (or wake-ups) without tick t's is a plant far off its sequence: the deadline then.
  for (std::size_t i = 0; i < kCapacity; ++i) {
    const std::uint32_t seen = state_word_.value();
    if (newest_pushed_.load(std::memory_order_acquire) >= want) {
      const std::int64_t at = newest_pushed_ns_.load(std::memory_order_relaxed);  // ordered by the acquire above
      return at < deadline_ns ? at : deadline_ns;
    }
    if (rt::now_ns() >= deadline_ns) return deadline_ns;
    (void)state_word_.wait_until(seen, deadline_ns);
  }
  rt::sleep_until_ns(deadline_ns);
  return deadline_ns;
}

void PlantLink::write_from_rt(std::uint64_t tick, const control::Command& command) noexcept {
  CommandSample c;
  c.tick = tick;
  c.state_sequence = have_last_ ? last_.frame.sequence : 0;
  c.command = command;
  c.state_taken_ns = last_.taken_ns;
  c.tick_read_ns = read_ns_;
  c.pushed_ns = rt::now_ns();
  (void)commands_.try_push(c);
  command_word_.raise_from_rt();
}

control::Setpoint SetpointLink::setpoint_from_rt(std::uint64_t tick) noexcept {
  // Bounded: the ring holds at most 256 setpoints. Each in turn, until one is due later.
  for (std::size_t i = 0; i <= 256; ++i) {
    if (!have_pending_) {
      const std::optional<TimedSetpoint> s = ring_.try_pop();
      if (!s) break;
      pending_ = *s;
      have_pending_ = true;
    }
    if (pending_.apply_tick > tick) break;  // early: held until its tick
    if (pending_.apply_tick != 0 && pending_.apply_tick < tick) {
      late_.store(late_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    }
    newest_ = pending_.setpoint;
    have_ = true;
    have_pending_ = false;
    taken_.store(taken_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  return have_ ? newest_ : before_.setpoint_from_rt(tick);
}
// [rt-end]

bool PlantLink::push_state_from_io(const StateSample& s) noexcept {
  const bool pushed = states_.try_push(s);
  if (pushed) {
    newest_pushed_ns_.store(s.taken_ns, std::memory_order_relaxed);
    newest_pushed_.store(s.frame.sequence + 1, std::memory_order_release);  // publishes the time above
    state_word_.raise_from_rt();
  }
  return pushed;
}

IoPump::IoPump(PlantLink& link, Transport& transport, LinkTiming timing, std::int64_t poll_ns,
               const IoPlacement& placement, SetpointLink* setpoints, StateHandoff handoff)
    : link_(link),
      transport_(transport),
      timing_(timing),
      poll_ns_(poll_ns),
      setpoints_(setpoints),
      stats_holder_(std::make_unique<PumpStats>()),
      stats_(*stats_holder_),
      handoff_(handoff),
      placement_(placement) {
  if (timing_ == LinkTiming::kRealtime) {
    state_thread_ = std::thread([this] { run_guarded(&IoPump::state_loop, "DDS I/O state thread", state_report_); });
    (void)rt::name_thread(state_thread_, "ehlc-io-state");
    try {
      thread_ = std::thread([this] { run_guarded(&IoPump::command_loop, "DDS I/O command thread", report_); });
    } catch (...) {  // no second thread: the first is stopped and joined before the failure goes on
      stop_threads();
      throw;
    }
  } else {
    thread_ = std::thread([this] { run_guarded(&IoPump::polling_loop, "DDS I/O thread", report_); });
  }
  (void)rt::name_thread(thread_, "ehlc-io");
}

IoPump::~IoPump() { stop_threads(); }

void IoPump::stop_threads() noexcept {
  done_.store(true, std::memory_order_release);
  try {
    transport_.interrupt();
  } catch (...) {  // the state thread then ends at its wait's timeout (100 ms)
  }
  link_.wake_command_side();
  if (state_thread_.joinable()) state_thread_.join();  // the last states, then the last commands
  if (thread_.joinable()) thread_.join();
}

std::int64_t IoPump::earliest_origin_ns(std::int64_t period_ns) const noexcept {
  const std::size_t n = arrivals_.load(std::memory_order_acquire);  // pairs with the I/O thread's release
  std::int64_t origin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t o = arrival_[i].taken_ns - static_cast<std::int64_t>(arrival_[i].sequence) * period_ns;
    if (i == 0 || o < origin) origin = o;
  }
  return origin;
}

void IoPump::join() {
  stop_threads();
  for (const std::string& a : state_report_.applied) report_.applied.push_back("state thread: " + a);
  for (const std::string& n : state_report_.not_applied) report_.not_applied.push_back("state thread: " + n);
  state_report_ = {};
  if (receive_failure_) std::rethrow_exception(receive_failure_);
  if (state_failure_) std::rethrow_exception(state_failure_);
  if (failure_) std::rethrow_exception(failure_);
}

namespace {

bool usage_now(std::int64_t& cpu_ns, std::uint64_t& voluntary, std::uint64_t& involuntary) noexcept {
  rusage u{};
  if (getrusage(RUSAGE_THREAD, &u) != 0) return false;
  const auto ns = [](const timeval& t) {
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_usec * 1000;
  };
  cpu_ns = ns(u.ru_utime) + ns(u.ru_stime);
  voluntary = static_cast<std::uint64_t>(u.ru_nvcsw);
  involuntary = static_cast<std::uint64_t>(u.ru_nivcsw);
  return true;
}

}  // namespace

void IoPump::run_guarded(void (IoPump::*loop)(), const char* name, rt::RealtimeReport& report) noexcept {
  // Waits of tens of microseconds: the default 50 us timer slack would more than double them.
  (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  const bool state_side = loop == &IoPump::state_loop;
  std::exception_ptr& failure = state_side ? state_failure_ : failure_;
  ThreadUse& use = state_side ? stats_.states_use : stats_.commands_use;
  std::int64_t cpu0 = 0;
  std::uint64_t vol0 = 0;
  std::uint64_t invol0 = 0;
  try {
    report = rt::apply_realtime_to_this_thread(state_side ? placement_.states : placement_.commands, name);
    const bool measured = usage_now(cpu0, vol0, invol0);
    const std::int64_t start = rt::now_ns();
    (this->*loop)();
    std::int64_t cpu1 = 0;
    std::uint64_t vol1 = 0;
    std::uint64_t invol1 = 0;
    if (measured && usage_now(cpu1, vol1, invol1)) {
      use = {cpu1 - cpu0, rt::now_ns() - start, vol1 - vol0, invol1 - invol0};
    }
  } catch (...) {
    failure = std::current_exception();
    link_.stop();
    if (state_side) link_.wake_command_side();  // the command side drains what is there (it ends at join())
  }
}

// On the transport's receiving thread, one call at a time (Cyclone serialises a reader's
// listener calls): the states in, as the state thread would take them. A failure stops the link
// and wakes the state thread, which ends; join() rethrows it.
void IoPump::take_states_on_receive() noexcept {
  timespec t0{};
  timespec t1{};
  (void)clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
  try {
    transport_.take_states([this](const control::SensorFrame& f) { hand_on_state(f); });
  } catch (...) {
    if (!receive_failure_) receive_failure_ = std::current_exception();
    link_.stop();
    try {
      transport_.interrupt();
    } catch (...) {  // the state thread ends at its wait's timeout
    }
  }
  (void)clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
  stats_.receive_cpu_ns += (t1.tv_sec - t0.tv_sec) * 1'000'000'000 + (t1.tv_nsec - t0.tv_nsec);
  ++stats_.receive_calls;
}

void IoPump::hand_on_state(const control::SensorFrame& f) {
  const std::int64_t now = rt::now_ns();
  if (stats_.states == 0) {
    stats_.first_state_ns = now;
    first_state_.store(now, std::memory_order_release);
  }
  ++stats_.states;
  states_taken_.store(stats_.states, std::memory_order_relaxed);
  last_state_.store(now, std::memory_order_release);
  const std::size_t n = arrivals_.load(std::memory_order_relaxed);  // one thread at a time writes it
  if (n < kArrivals) {
    arrival_[n] = {f.sequence, now};
    arrivals_.store(n + 1, std::memory_order_release);  // publishes arrival_[n]
  }
  (void)link_.push_state_from_io({f, now});
}

void IoPump::take_states() {
  if (!on_receive_.load(std::memory_order_acquire)) {
    transport_.take_states([this](const control::SensorFrame& f) { hand_on_state(f); });
  }
  if (setpoints_ != nullptr) {
    transport_.take_setpoints([this](const TimedSetpoint& sp) { (void)setpoints_->push_from_io(sp); });
  }
}

bool IoPump::send() {
  bool sent = false;
  while (const std::optional<CommandSample> c = link_.pop_command_from_io()) {
    sent = true;
    const std::int64_t before = rt::now_ns();
    transport_.write_command(*c);
    ++stats_.commands;
    stats_.added_latency.record(before - std::max(c->state_taken_ns, c->tick_read_ns));
    stats_.handoff.record(before - c->pushed_ns);
    stats_.phase.record(c->tick_read_ns - c->state_taken_ns);
  }
  return sent;
}

void IoPump::polling_loop() {
  for (;;) {
    const bool done = done_.load(std::memory_order_acquire);  // before the last drain
    take_states();
    (void)send();
    if (done) break;
    transport_.wait_until(rt::now_ns() + poll_ns_);
  }
}

// Wakes per state (the waitset), and when interrupted to stop; the timeout only bounds a wait
// on a plant that has gone quiet. With the handoff on the receive thread, it hands that over
// first, and then wakes for setpoints and the stop alone.
void IoPump::state_loop() {
  constexpr std::int64_t kQuiet = 100'000'000;
  // This thread alone hands the states over and takes them back, also when it fails.
  struct HandBack {
    explicit HandBack(IoPump& p) : pump(p) {}
    IoPump& pump;
    HandBack(const HandBack&) = delete;
    HandBack& operator=(const HandBack&) = delete;
    ~HandBack() { pump.hand_back_states(); }
  } hand_back(*this);
  if (handoff_ == StateHandoff::kReceiveThread) {
    take_states();  // what came before the listener
    on_receive_.store(transport_.call_on_states([this] { take_states_on_receive(); }), std::memory_order_release);
  }
  for (;;) {
    const bool done = done_.load(std::memory_order_acquire);  // before the last take
    take_states();
    if (done) break;
    transport_.wait_until(rt::now_ns() + kQuiet);
  }
  hand_back_states();
  take_states();  // what the receiving thread left
}

void IoPump::hand_back_states() noexcept {
  if (!on_receive_.load(std::memory_order_acquire)) return;
  try {
    transport_.stop_calling_on_states();
  } catch (...) {  // DDS refused to remove its listener: what it may still call is in the link
  }
  on_receive_.store(false, std::memory_order_release);
}

// Wakes per command the fast thread pushed (its command word), and when woken to stop.
void IoPump::command_loop() {
  constexpr std::int64_t kQuiet = 100'000'000;
  for (;;) {
    const std::uint32_t seen = link_.command_word().value();  // before the drain: a later push wakes us
    const bool done = done_.load(std::memory_order_acquire);  // before the last drain
    (void)send();
    if (done) break;
    (void)link_.command_word().wait_until(seen, rt::now_ns() + kQuiet);
  }
}

}  // namespace ehlc::io
