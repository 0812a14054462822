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

TEST(ThreadNames, ARunsThreadsAreNamedForPsAndTop) {
  io::LocalRig rig(plant::ActuatorParams{}, {control::Reference::Shape::kSine, 0.125, 0.05, 0.1}, 1'000'000);
  const control::CompensationLaw law(control::CompensationConfig{});
  RuntimeConfig c;
  c.loop.mode = Mode::kLockstep;
  c.loop.ticks = 3000;
  std::vector<std::string> seen;
  RecordSink<control::CompensationSample> sink = [&](const io::CompensationRecord& r) {
    if (r.tick == 1000) seen = thread_names_now();  // on the telemetry thread, mid-run
  };
  (void)run(rig.plant, rig.setpoints, law, io::default_compensator(), c, sink);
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
