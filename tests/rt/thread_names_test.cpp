// Every thread of a run has its name (rt::name_thread): `ps -L`, `top -H` and
// /proc/PID/task/TID/comm tell the fast thread from the learner and the telemetry thread.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/runtime.h"

namespace ehlc::rt {
namespace {

std::vector<std::string> thread_names_now() {
  std::vector<std::string> names;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream comm(task.path() / "comm");
    std::string name;
    if (std::getline(comm, name)) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The rig's plant, which lists the process's threads when the fast thread reads tick 1000: then
// every thread of the run is running (the others end after the fast thread). Listed from a
// record sink at tick 1000, on the telemetry thread, the list was once taken after the fast and
// learner threads had ended (CI, ctest -j2: the telemetry thread polls in lockstep, and the
// 3000 ticks took 18 ms).
class NamesAtTick final : public PlantIo {
 public:
  explicit NamesAtTick(PlantIo& plant) : plant_(plant) {}
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    if (tick == 1000) {
      try {
        seen = thread_names_now();
      } catch (...) {  // seen stays empty: the test fails on it
      }
    }
    return plant_.read_from_rt(tick, out);
  }
  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override {
    plant_.write_from_rt(tick, command);
  }
  [[nodiscard]] bool ended_from_rt() const noexcept override { return plant_.ended_from_rt(); }
  std::vector<std::string> seen;

 private:
  PlantIo& plant_;
};

TEST(ThreadNames, ARunsThreadsAreNamedForPsAndTop) {
  io::LocalRig rig(plant::ActuatorParams{}, {control::Reference::Shape::kSine, 0.125, 0.05, 0.1}, 1'000'000);
  const control::CompensationLaw law(control::CompensationConfig{});
  RuntimeConfig c;
  c.loop.mode = Mode::kLockstep;
  c.loop.ticks = 3000;
  NamesAtTick plant(rig.plant);
  RecordSink<control::CompensationSample> sink = [](const io::CompensationRecord&) {};  // a telemetry thread
  (void)run(plant, rig.setpoints, law, io::default_compensator(), c, sink);
  const std::vector<std::string>& seen = plant.seen;
  for (const char* name : {"ehlc-fast", "ehlc-learner", "ehlc-telemetry"}) {
    EXPECT_NE(std::find(seen.begin(), seen.end(), name), seen.end()) << name << " not among the run's threads";
  }
}

TEST(ThreadNames, ANameLongerThanTheKernelsIsCutNotRefused) {
  std::atomic<bool> release{false};
  std::thread t([&release] {
    while (!release.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  EXPECT_TRUE(name_thread(t, "ehlc-a-name-longer-than-fifteen"));
  const std::vector<std::string> names = thread_names_now();  // the thread runs until released
  release = true;
  t.join();
  EXPECT_NE(std::find(names.begin(), names.end(), "ehlc-a-name-lon"), names.end());
  std::thread ended([] {});
  ended.join();
  EXPECT_FALSE(name_thread(ended, "ehlc-gone"));  // not running
}

}  // namespace
}  // namespace ehlc::rt
