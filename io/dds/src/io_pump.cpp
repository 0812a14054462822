// PlantLink and IoPump (dds/io_pump.h).
#include "ehlc/io/dds/io_pump.h"

#include <sys/prctl.h>

#include <algorithm>
#include <exception>
#include <thread>

#include "ehlc/rt/clock.h"
#include "ehlc/rt/realtime_setup.h"

namespace ehlc::io {
namespace {

// A spinning thread's pause: lets the sibling hyper-thread run, saves power.
inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

}  // namespace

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

void PlantLink::write_from_rt(std::uint64_t tick, const control::Command& command) noexcept {
  CommandSample c;
  c.tick = tick;
  c.state_sequence = have_last_ ? last_.frame.sequence : 0;
  c.command = command;
  c.state_taken_ns = last_.taken_ns;
  c.tick_read_ns = read_ns_;
  c.pushed_ns = rt::now_ns();
  (void)commands_.try_push(c);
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

IoPump::IoPump(PlantLink& link, Transport& transport, std::int64_t poll_ns, const rt::ThreadRealtimeConfig& placement,
               SpinWindow spin, SetpointLink* setpoints)
    : link_(link),
      transport_(transport),
      poll_ns_(poll_ns),
      spin_(spin),
      setpoints_(setpoints),
      stats_holder_(std::make_unique<PumpStats>()),
      stats_(*stats_holder_),
      placement_(placement),
      thread_([this] { loop(); }) {
  (void)rt::name_thread(thread_, "ehlc-io");
}

IoPump::~IoPump() {
  if (thread_.joinable()) {
    done_.store(true, std::memory_order_release);
    thread_.join();
  }
}

// Around each tick of the schedule, [T - before, T + for): 0, poll for its command without
// sleeping; elsewhere when to wake: when a state comes, at the next window, or after the poll
// interval.
std::int64_t IoPump::next_wake(std::int64_t now, bool sent, std::int64_t& served_tick) const noexcept {
  const std::int64_t start = tick0_ns_.load(std::memory_order_acquire);
  const std::int64_t period = tick_period_ns_.load(std::memory_order_acquire);
  const std::int64_t wake = now + poll_ns_;
  if (spin_.for_ns <= 0 || start <= 0 || period <= 0) return wake;
  const std::int64_t k = now + spin_.before_ns < start ? 0 : (now + spin_.before_ns - start) / period;
  const std::int64_t tick = start + k * period;
  if (sent && now >= tick - spin_.before_ns) served_tick = k;
  if (now >= tick - spin_.before_ns && now < tick + spin_.for_ns && served_tick != k) return 0;
  return std::min(wake, (now < tick - spin_.before_ns ? tick : tick + period) - spin_.before_ns);
}

void IoPump::spin_around_ticks(std::int64_t tick0_ns, std::int64_t period_ns) noexcept {
  tick_period_ns_.store(period_ns, std::memory_order_release);
  tick0_ns_.store(tick0_ns, std::memory_order_release);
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
  done_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  if (failure_) std::rethrow_exception(failure_);
}

void IoPump::loop() {
  // Waits of tens of microseconds: the default 50 us timer slack would more than double them.
  (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  report_ = rt::apply_realtime_to_this_thread(placement_, "DDS I/O thread");
  try {
    const auto on_state = [this](const control::SensorFrame& f) {
      const std::int64_t now = rt::now_ns();
      if (stats_.states == 0) {
        stats_.first_state_ns = now;
        first_state_.store(now, std::memory_order_release);
      }
      ++stats_.states;
      states_taken_.store(stats_.states, std::memory_order_relaxed);
      last_state_.store(now, std::memory_order_release);
      const std::size_t n = arrivals_.load(std::memory_order_relaxed);  // only this thread writes it
      if (n < kArrivals) {
        arrival_[n] = {f.sequence, now};
        arrivals_.store(n + 1, std::memory_order_release);  // publishes arrival_[n]
      }
      (void)link_.push_state_from_io({f, now});
    };
    const auto send = [this] {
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
    };
    std::int64_t served_tick = -1;  // the last tick whose command went out within its window
    for (;;) {
      const bool done = done_.load(std::memory_order_acquire);  // before the last drain
      transport_.take_states(on_state);
      if (setpoints_ != nullptr) {
        transport_.take_setpoints([this](const TimedSetpoint& sp) { (void)setpoints_->push_from_io(sp); });
      }
      const bool sent = send();
      if (done) break;
      const std::int64_t now = rt::now_ns();
      const std::int64_t wake = next_wake(now, sent, served_tick);
      if (wake == 0) {
        for (int i = 0; i < 32; ++i) cpu_relax();
        continue;
      }
      transport_.wait_until(wake);
    }
  } catch (...) {
    failure_ = std::current_exception();
    link_.stop();
  }
}

}  // namespace ehlc::io
