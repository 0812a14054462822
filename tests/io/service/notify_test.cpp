// systemd's notify protocol (io/service/notify.h) against a datagram socket the test owns
// (NOTIFY_SOCKET): READY only once the plant is there, STATUS lines as the axis changes,
// WATCHDOG=1 while the service waits and while its fast thread ticks, none while it is stalled.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/io/service/notify.h"
#include "ehlc/io/service/served_run.h"
#include "ehlc/io/service/service.h"

namespace ehlc::io::service {
namespace {

using namespace std::chrono_literals;

// The socket systemd would own: every datagram the service sends.
class NotifySocket {
 public:
  NotifySocket() : path_(std::filesystem::path(testing::TempDir()) / ("ehlc-notify-" + std::to_string(getpid()))) {
    std::filesystem::remove(path_);
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    path_.string().copy(a.sun_path, sizeof a.sun_path - 1);
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): bind takes the sockaddr_un as a sockaddr
    const int bound = bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    EXPECT_EQ(bound, 0);
    timeval tv{0, 10'000};
    (void)setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~NotifySocket() {
    close(fd_);
    std::filesystem::remove(path_);
  }
  [[nodiscard]] std::string path() const { return path_.string(); }
  // Every datagram that comes within `span`, one string each.
  std::vector<std::string> during(std::chrono::milliseconds span) {
    std::vector<std::string> got;
    const auto until = std::chrono::steady_clock::now() + span;
    while (std::chrono::steady_clock::now() < until) {
      char buf[512];
      const ssize_t n = recv(fd_, buf, sizeof buf, 0);
      if (n > 0) got.emplace_back(buf, static_cast<std::size_t>(n));
    }
    return got;
  }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

int count(const std::vector<std::string>& lines, const std::string& text) {
  int n = 0;
  for (const std::string& l : lines) n += l.find(text) != std::string::npos ? 1 : 0;
  return n;
}

// An axis the test drives: the plant there when `plant_up`, one enable when `enable`, a segment
// whose fast thread stalls while `stall` is set, and that stops when `stop_segment` is.
class TestAxis final : public ServiceAxis {
 public:
  explicit TestAxis(const ServedScenario& s) : actuator_(s.plant.params), setpoints_(reference_, 1'000'000) {
    actuator_.reset(s.start_m);
  }
  bool await_plant(const std::function<void()>& beat, std::ostream&) override {
    while (!plant_up.load()) {
      beat();
      std::this_thread::sleep_for(5ms);
    }
    return true;
  }
  bool await_enable(const std::function<void()>& beat, std::ostream&) override {
    while (!enable.load()) {
      if (end.load()) return false;
      beat();
      std::this_thread::sleep_for(5ms);
    }
    enable = false;
    return true;
  }
  CompensationResult run_segment(const Segment& s, std::ostream&) override {
    SimulatedPlant plant(actuator_, 1e-3);
    Stalling stalling(plant, *this, *s.axis);
    rt::RuntimeConfig c = s.config;
    c.loop.mode = rt::Mode::kRealtime;  // paced: a second of the plant is a second
    return rt::run(stalling, setpoints_, *s.law, *s.model, c, s.observers, s.axis);
  }
  [[nodiscard]] std::string state_text() const override { return "disabled"; }
  [[nodiscard]] rt::AxisState state() const override { return rt::AxisState::kDisabled; }

  std::atomic<bool> plant_up{false}, enable{false}, stall{false}, stop_segment{false}, end{false};

 private:
  class Stalling final : public rt::PlantIo {
   public:
    Stalling(SimulatedPlant& p, TestAxis& t, rt::AxisControl& a) : p_(p), t_(t), a_(a) {}
    bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
      while (t_.stall.load()) std::this_thread::sleep_for(1ms);  // a hung fast thread (a test's)
      if (t_.stop_segment.load()) a_.request_stop();
      return p_.read_from_rt(tick, out);
    }
    void write_from_rt(std::uint64_t tick, const control::Command& c) noexcept override { p_.write_from_rt(tick, c); }

   private:
    SimulatedPlant& p_;
    TestAxis& t_;
    rt::AxisControl& a_;
  };
  plant::Actuator actuator_;
  control::Reference reference_ = [] {
    control::Reference r;
    r.amplitude_m = 0.02;  // a slow sine about the centre
    return r;
  }();
  ReferenceSetpoints setpoints_;
};

TEST(SystemdNotify, ReadyOnceThePlantIsThereAndTheWatchdogOnlyWhileAlive) {
  NotifySocket sock;
  ASSERT_EQ(setenv("NOTIFY_SOCKET", sock.path().c_str(), 1), 0);
  ASSERT_EQ(setenv("WATCHDOG_USEC", "100000", 1), 0);  // 100 ms: a ping every 50 ms while alive
  (void)unsetenv("WATCHDOG_PID");
  std::ostringstream training;
  ExperimentOptions quick;  // the training stage at a tenth of its length
  quick.time_scale = 0.1;
  const ServedScenario served = served_scenario(load_scenario({}), "learning", quick, training);
  ServedRun run = served.run;
  TestAxis axis(served);
  Liveness live;
  std::optional<SystemdNotifier> notifier(std::in_place, live);
  EXPECT_EQ(notifier->watchdog_usec(), 100000U);
  StopFlag stop;
  ServiceOptions o;
  o.segment_ticks = 600'000;
  std::ostringstream out;
  std::thread service([&] { (void)run_service(run, axis, o, stop, live, *notifier, out); });

  // Before the plant: a STATUS, no READY, no WATCHDOG (the pings start with READY).
  const std::vector<std::string> before = sock.during(300ms);
  EXPECT_EQ(count(before, "READY=1"), 0);
  EXPECT_EQ(count(before, "WATCHDOG=1"), 0);
  EXPECT_EQ(count(before, "STATUS=starting: waiting for the plant"), 1);

  // The plant there: READY, the axis's state, and pings while it waits disabled.
  axis.plant_up = true;
  const std::vector<std::string> idle = sock.during(400ms);
  EXPECT_EQ(count(idle, "READY=1"), 1);
  EXPECT_EQ(count(idle, "STATUS=disabled, waiting for an enable; 0 segments run"), 1);
  EXPECT_GE(count(idle, "WATCHDOG=1"), 4);  // 8 due in 400 ms

  // Enabled and ticking: pings go on.
  axis.enable = true;
  const std::vector<std::string> running = sock.during(400ms);
  EXPECT_EQ(count(running, "STATUS=running segment 1"), 1);
  EXPECT_GE(count(running, "WATCHDOG=1"), 4);

  // The fast thread stalled: no ping once the last one in flight is in.
  axis.stall = true;
  (void)sock.during(150ms);
  const std::vector<std::string> stalled = sock.during(500ms);
  EXPECT_EQ(count(stalled, "WATCHDOG=1"), 0);
  EXPECT_GT(notifier->withheld(), 0U);

  // Released: pings again, then the segment stopped and the service ended.
  axis.stall = false;
  const std::vector<std::string> again = sock.during(400ms);
  EXPECT_GE(count(again, "WATCHDOG=1"), 4);
  axis.stop_segment = true;
  axis.end = true;
  service.join();
  notifier.reset();
  const std::vector<std::string> last = sock.during(100ms);
  EXPECT_EQ(count(last, "STOPPING=1"), 1);
  (void)unsetenv("NOTIFY_SOCKET");
  (void)unsetenv("WATCHDOG_USEC");
}

}  // namespace
}  // namespace ehlc::io::service
