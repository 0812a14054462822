// The fast thread's handoff to the I/O thread (io/dds/io_pump.h) with an in-process fake
// transport, so that TSan sees every access between the two threads (Debian's Cyclone DDS is
// not built with it): a stepped plant behind the fake gives the in-process run bit for bit.
#include "ehlc/io/dds/io_pump.h"

#include <gtest/gtest.h>

#include <deque>

#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/io/rig/simulated_plant.h"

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

fuzzy::RuleBase empty_model() { return default_compensator(9); }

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
  IoPump pump(link, transport, 1000);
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
