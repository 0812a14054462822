// The fast thread's handoff to the I/O threads (io/dds/io_pump.h) with in-process fake
// transports, so that TSan sees every access between the threads (Debian's Cyclone DDS is not
// built with it): a stepped plant behind the fake gives the in-process run bit for bit; a plant
// on its own clock is answered by ticks on their states' arrival, by I/O threads that sleep
// until there is work.
#include "ehlc/io/dds/io_pump.h"

#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/rt/clock.h"

namespace ehlc::io {
namespace {

// A stepped plant on the I/O thread: each command steps the simulator one period and queues
// the next state, as `ehlc plant-node --timing stepped` does over DDS.
class FakeSteppedPlant final : public Transport {
 public:
  FakeSteppedPlant(plant::Actuator& a, double period_s) : sim_(a, period_s) { queue_state(); }
  void wait_until(std::int64_t) override {}
  void take_states(const std::function<void(const control::SensorFrame&)>& on) override {
    while (!pending_.empty()) {
      on(pending_.front());
      pending_.pop_front();
    }
  }
  void write_command(const CommandSample& c) override {
    ASSERT_EQ(c.state_sequence, step_);  // the command answers the state just sent
    sim_.write_from_rt(step_, c.command);
    ++step_;
    queue_state();
  }

 private:
  void queue_state() {
    control::SensorFrame f;
    (void)sim_.read_from_rt(step_, f);
    pending_.push_back(f);
  }
  SimulatedPlant sim_;
  std::deque<control::SensorFrame> pending_;
  std::uint64_t step_ = 0;
};

// A plant on its own clock, one state per period from `origin_ns`, for the state thread; the
// commands it is sent are kept. Its wait sleeps to the next state (or until interrupted). With
// `receives`, it has a receiving thread of its own, as Cyclone does: call_on_states has that
// thread call on_data as each state comes, and the wait then no longer returns for states.
class FakeClockedPlant final : public Transport {
 public:
  FakeClockedPlant(plant::Actuator& a, std::int64_t origin_ns, std::int64_t period_ns, bool receives = false)
      : sim_(a, static_cast<double>(period_ns) * 1e-9), origin_(origin_ns), period_(period_ns), receives_(receives) {}
  FakeClockedPlant(const FakeClockedPlant&) = delete;
  FakeClockedPlant& operator=(const FakeClockedPlant&) = delete;
  ~FakeClockedPlant() override { stop_calling_on_states(); }
  bool call_on_states(std::function<void()> on_data) override {
    if (!receives_) return false;
    on_data_ = std::move(on_data);
    receiver_ = std::thread([this] { receive_loop(); });
    return true;
  }
  void stop_calling_on_states() override {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_receiving_ = true;
    }
    received_.notify_all();
    if (receiver_.joinable()) {
      receiver_.join();
      ++stops_;
    }
  }
  [[nodiscard]] std::uint64_t calls() const noexcept { return calls_.load(); }
  [[nodiscard]] int stops() const noexcept { return stops_; }
  void wait_until(std::int64_t until_ns) override {
    std::unique_lock<std::mutex> lock(mutex_);
    const std::int64_t due = origin_ + static_cast<std::int64_t>(next_) * period_;
    const std::int64_t wake = receiver_.joinable() ? until_ns : std::min(until_ns, due);
    const auto span = std::chrono::nanoseconds(wake - rt::now_ns());
    if (span.count() > 0) (void)woken_.wait_for(lock, span, [this] { return interrupted_; });
    interrupted_ = false;
  }
  void take_states(const std::function<void(const control::SensorFrame&)>& on) override {
    std::vector<control::SensorFrame> due;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      while (origin_ + static_cast<std::int64_t>(next_) * period_ <= rt::now_ns()) {
        control::SensorFrame f;
        (void)sim_.read_from_rt(next_, f);
        sim_.write_from_rt(next_, last_);  // the newest command, held over the period
        ++next_;
        due.push_back(f);
      }
    }
    for (const control::SensorFrame& f : due) on(f);
  }
  void write_command(const CommandSample& c) override {
    const std::lock_guard<std::mutex> lock(mutex_);
    commands_.push_back(c);
    last_ = c.command;
  }
  void interrupt() override {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      interrupted_ = true;
    }
    woken_.notify_all();
  }
  [[nodiscard]] std::vector<CommandSample> commands() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return commands_;
  }

 private:
  void receive_loop() {
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        const std::int64_t due = origin_ + static_cast<std::int64_t>(next_) * period_;
        const auto span = std::chrono::nanoseconds(due - rt::now_ns());
        if (span.count() > 0) (void)received_.wait_for(lock, span, [this] { return stop_receiving_; });
        if (stop_receiving_) return;
      }
      ++calls_;
      on_data_();
    }
  }

  SimulatedPlant sim_;
  control::Command last_{};
  const std::int64_t origin_;
  const std::int64_t period_;
  mutable std::mutex mutex_;
  std::condition_variable woken_;
  bool interrupted_ = false;
  std::uint64_t next_ = 0;
  std::vector<CommandSample> commands_;
  const bool receives_;
  std::function<void()> on_data_;
  std::thread receiver_;
  std::condition_variable received_;
  bool stop_receiving_ = false;
  std::atomic<std::uint64_t> calls_{0};
  int stops_ = 0;
};

fuzzy::RuleBase empty_model() { return default_compensator(9); }

// Real time against FakeClockedPlant at 2 ms: tick 0 phased `offset` after state 10's instant.
struct ClockedRun {
  std::optional<CompensationResult> result;
  PumpStats pump;
  std::vector<CommandSample> commands;
  std::uint64_t first_sequence = 10;
  bool on_receive = false;  // the pump handed the states to the receiving thread
  std::uint64_t receive_calls = 0;
  int stops = 0;  // the transport's listener removed
};

// `plant_period_ns`: the plant's period on our clock (its clock's rate error: 2'004'000 is 2000 ppm slow).
// `ahead`: the plant's state 0 this many periods from now (negative: already past, so that tick
// 0's instant has passed when the loop starts and it comes periods later, the phase kept).
ClockedRun run_clocked(bool on_arrival, std::int64_t offset_ns, std::int64_t plant_period_ns = 2'000'000,
                       bool follow = true, std::int64_t ahead = 5, StateHandoff handoff = StateHandoff::kStateThread) {
  constexpr std::int64_t kPeriod = 2'000'000;
  ClockedRun out;
  const std::int64_t origin = rt::now_ns() + ahead * kPeriod;
  const PlantConfig rig = load_plant("");
  const control::Reference reference;
  plant::Actuator actuator(rig.params, rig.drift, rig.noise);
  actuator.reset(reference.at(0.0));
  FakeClockedPlant transport(actuator, origin, plant_period_ns, handoff == StateHandoff::kReceiveThread);
  PlantLink link(LinkTiming::kRealtime);
  if (on_arrival) link.tick_on_arrival(out.first_sequence);
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kRealtime;
  c.loop.ticks = 500;
  c.loop.period_ns = kPeriod;
  c.loop.start_ns = origin + static_cast<std::int64_t>(out.first_sequence) * plant_period_ns + offset_ns;
  if (on_arrival && follow) c.loop.follow_arrivals_ns = offset_ns;  // as the controller node does
  ReferenceSetpoints setpoints(reference, kPeriod);
  IoPump pump(link, transport, LinkTiming::kRealtime, 20'000, {}, nullptr, handoff);
  out.result.emplace(
      rt::run(link, setpoints, control::CompensationLaw{control::CompensationConfig{}}, empty_model(), c));
  out.on_receive = pump.hands_on_receive_thread();
  pump.join();
  out.pump = pump.stats();
  out.commands = transport.commands();
  out.receive_calls = transport.calls();
  out.stops = transport.stops();  // read after the pump's end: the listener was removed by it
  return out;
}

// Each tick on its own state's arrival, the phase offset (1 ms of a 2 ms period) only its
// latest start: the commands answer their tick's state, and neither I/O thread polls: the
// command thread wakes about once per command, the state thread about once per state.
TEST(IoPump, TicksOnTheirStatesArrivalAndTheIoThreadsSleepUntilThereIsWork) {
  const ClockedRun r = run_clocked(true, 1'000'000);
  const std::uint64_t ticks = r.result->stats.ticks;
  ASSERT_EQ(ticks, 500U);
  // A tick whose state came after the deadline is a miss; on a loaded test machine a few.
  EXPECT_GT(r.result->stats.arrival_ticks, ticks * 9 / 10) << r.result->stats.sensor_misses << " misses";
  std::uint64_t own = 0;  // the state due at the tick's instant (tick 0's may have come periods late)
  const std::uint64_t first = r.first_sequence + r.result->stats.start_shift_periods;
  for (const CommandSample& c : r.commands) {
    if (c.tick < ticks && c.state_sequence == first + c.tick) ++own;
  }
  EXPECT_GT(own, ticks * 9 / 10);
  // Each tick's wake-up is measured from the instant it was due, its state's handoff or its deadline.
  EXPECT_EQ(r.result->stats.wake_latency.count() + r.result->stats.skipped_ticks, ticks);
  EXPECT_EQ(r.pump.commands, r.commands.size());
  // The old design polled the command ring every 20 us: 100 wake-ups a period.
  EXPECT_LT(r.pump.commands_use.voluntary, 2 * r.pump.commands + 50);
  EXPECT_LT(r.pump.states_use.voluntary, 4 * r.pump.states + 50);
  EXPECT_GT(r.pump.commands_use.wall_ns, 0);
}

// The handoff on the transport's receiving thread (Cyclone's, through a listener): each tick
// still starts on its own state, the states come in through the receiving thread's calls, the
// state thread all but sleeps (it wakes for setpoints and the stop alone: at its 100 ms
// timeout here), and the pump removes the listener before it ends (once).
TEST(IoPump, TheReceivingThreadHandsOnTheStatesAndTheStateThreadSleeps) {
  const ClockedRun r = run_clocked(true, 1'000'000, 2'000'000, true, 5, StateHandoff::kReceiveThread);
  const std::uint64_t ticks = r.result->stats.ticks;
  ASSERT_EQ(ticks, 500U);
  EXPECT_TRUE(r.on_receive);
  EXPECT_GT(r.result->stats.arrival_ticks, ticks * 9 / 10) << r.result->stats.sensor_misses << " misses";
  std::uint64_t own = 0;
  const std::uint64_t first = r.first_sequence + r.result->stats.start_shift_periods;
  for (const CommandSample& c : r.commands) {
    if (c.tick < ticks && c.state_sequence == first + c.tick) ++own;
  }
  EXPECT_GT(own, ticks * 9 / 10);
  EXPECT_GE(r.receive_calls, r.pump.states / 2) << "the states came in through the receiving thread";
  EXPECT_EQ(r.pump.receive_calls, r.receive_calls);
  EXPECT_GT(r.pump.receive_cpu_ns, 0);
  // about 1 s of run at the state thread's 100 ms timeout, against one wake-up per state
  EXPECT_LT(r.pump.states_use.voluntary, 40U) << r.pump.states << " states";
  EXPECT_EQ(r.stops, 1);
}

// A plant clock 2000 ppm slower than ours: over 500 ticks its states come a whole period later
// than our schedule would have them. Following their arrivals, each tick still starts on its
// own; on the schedule set once, the arrivals slide past its deadlines (1 ms after them) from
// about tick 250 on, and those ticks start at the deadline with the state before (not a miss: a
// fresh state, a period old), read later and later after it came.
TEST(IoPump, TheTickOnArrivalFollowsAPlantClockSlowerThanOurs) {
  const ClockedRun followed = run_clocked(true, 1'000'000, 2'004'000);
  EXPECT_EQ(followed.result->stats.ticks, 500U);
  EXPECT_GT(followed.result->stats.arrival_ticks, 450U) << followed.result->stats.sensor_misses << " misses";
  const ClockedRun fixed = run_clocked(true, 1'000'000, 2'004'000, false);
  EXPECT_LT(fixed.result->stats.arrival_ticks, 300U);
  // From the state's handoff to the tick that read it: tens of microseconds when followed, up to
  // a period when not.
  EXPECT_GT(fixed.pump.phase.quantile_ns(0.9), followed.pump.phase.quantile_ns(0.9) + 400'000U)
      << fixed.pump.phase.summary_us() << " against " << followed.pump.phase.summary_us();
}

// Tick 0's instant already past when the loop starts (the run's setup outlasted the phase, as
// it does over DDS): tick 0 comes periods later on the same phase, and each tick still waits for
// the state due at its own instant, not for states already there.
TEST(IoPump, ATickZeroComeLateStillWaitsForTheStateOfItsInstant) {
  const ClockedRun r = run_clocked(true, 1'000'000, 2'000'000, true, -40);
  ASSERT_GT(r.result->stats.start_shift_periods, 20U);
  EXPECT_EQ(r.result->stats.ticks, 500U);
  EXPECT_GT(r.result->stats.arrival_ticks, 450U) << r.result->stats.sensor_misses << " misses";
  EXPECT_LT(r.result->stats.sensor_misses, 50U);
  std::uint64_t own = 0;
  for (const CommandSample& c : r.commands) {
    if (c.tick < 500 && c.state_sequence == r.first_sequence + r.result->stats.start_shift_periods + c.tick) ++own;
  }
  EXPECT_GT(own, 450U);
}

// Without it the tick keeps the fixed phase: every tick at its deadline, none on arrival.
TEST(IoPump, WithoutTheTickOnArrivalEveryTickWaitsForItsPhase) {
  const ClockedRun r = run_clocked(false, 500'000);
  EXPECT_EQ(r.result->stats.ticks, 500U);
  EXPECT_EQ(r.result->stats.arrival_ticks, 0U);
  EXPECT_EQ(r.result->stats.wake_latency.count() + r.result->stats.skipped_ticks, 500U);
  EXPECT_LT(r.pump.commands_use.voluntary, 2 * r.pump.commands + 50);
}

TEST(PlantLink, AFastThreadBehindTheRingsRunsTheInProcessRunBitForBit) {
  PlantConfig rig = load_plant("");
  rig.noise.position_std_m = 2e-5;  // noise and a 12-bit card: the measurements' order matters
  rig.noise.adc_bits = 12;
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kLockstep;
  c.loop.ticks = 2000;
  const control::CompensationLaw law{control::CompensationConfig{}};
  const control::Reference reference;

  LocalRig local(rig, reference, c.loop.period_ns);
  const CompensationResult expected = rt::run(local.plant, local.setpoints, law, empty_model(), c);

  plant::Actuator remote(rig.params, rig.drift, rig.noise);
  remote.reset(reference.at(0.0));
  FakeSteppedPlant transport(remote, 1e-3);
  PlantLink link(LinkTiming::kStepped);
  ReferenceSetpoints s2(reference, c.loop.period_ns);
  IoPump pump(link, transport, LinkTiming::kStepped, 1000);
  const CompensationResult got = rt::run(link, s2, law, empty_model(), c);
  pump.join();

  EXPECT_GT(got.stats.snapshots_applied, 5U);
  EXPECT_EQ(got.command_hash, expected.command_hash);
  EXPECT_EQ(got.stats.sensor_misses, 0U);
  EXPECT_EQ(pump.stats().commands, c.loop.ticks + got.stop.tail_ticks);  // the run, then its safe stop
  EXPECT_EQ(link.command_overflows(), 0U);
}

TEST(PlantLink, AStoppedLinkEndsTheRunEarly) {
  PlantLink link(LinkTiming::kStepped);
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kLockstep;
  c.loop.ticks = 1000;
  link.stop();  // no plant: a stepped read would otherwise wait for ever
  const control::Reference reference;
  ReferenceSetpoints s(reference, c.loop.period_ns);
  const CompensationResult r =
      rt::run(link, s, control::CompensationLaw{control::CompensationConfig{}}, empty_model(), c);
  EXPECT_TRUE(r.ended_early);
  // The tick that found it gone, and one more that writes the valve at zero speed.
  EXPECT_EQ(r.stats.ticks, 2U);
  EXPECT_EQ(r.stop.cause, rt::StopCause::kPlantGone);
  EXPECT_EQ(r.stop.final_state, rt::AxisState::kFaulted);
}

// The setpoint topic's ticks: one that comes early is held until its tick, one after it at once
// and counted late; with none the source before it (the scenario's reference, a service's hold).
TEST(SetpointLink, HoldsAnEarlySetpointUntilItsTickAndCountsALateOne) {
  class Constant final : public rt::SetpointSource {
   public:
    control::Setpoint setpoint_from_rt(std::uint64_t) noexcept override { return {0.1, 0.0, 0.0, true, true}; }
  } before;
  SetpointLink link(before);
  EXPECT_DOUBLE_EQ(link.setpoint_from_rt(0).y_m, 0.1);
  ASSERT_TRUE(link.push_from_io({{0.15, 0.0, 0.0, true, true}, 10}));
  ASSERT_TRUE(link.push_from_io({{0.16, 0.0, 0.0, true, true}, 20}));
  EXPECT_DOUBLE_EQ(link.setpoint_from_rt(9).y_m, 0.1);  // not yet
  EXPECT_DOUBLE_EQ(link.setpoint_from_rt(10).y_m, 0.15);
  EXPECT_DOUBLE_EQ(link.setpoint_from_rt(19).y_m, 0.15);
  EXPECT_DOUBLE_EQ(link.setpoint_from_rt(20).y_m, 0.16);
  EXPECT_EQ(link.late(), 0U);
  ASSERT_TRUE(link.push_from_io({{0.17, 0.0, 0.0, true, true}, 25}));  // came at tick 30: late
  ASSERT_TRUE(link.push_from_io({{0.18, 0.0, 0.0, true, true}, 0}));   // at once
  EXPECT_DOUBLE_EQ(link.setpoint_from_rt(30).y_m, 0.18);
  EXPECT_EQ(link.late(), 1U);
  EXPECT_EQ(link.taken(), 4U);
}

}  // namespace
}  // namespace ehlc::io
