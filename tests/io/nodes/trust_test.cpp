// The DDS trust boundary, both ways (issue 26), against real plant-node processes:
//   - the controller takes states only from the participant that wrote the plant's description:
//     a third participant's plausible or NaN states for the axis, numbered above the plant's, are
//     refused as foreign, named once and counted, stepped and in real time; a plant node that
//     comes back after another has taken its place is refused in the next run;
//   - the plant node keeps its own limits: a controller that runs away is braked inside the
//     drive's window and the load held on the valve; commands that are not finite or out of
//     range are counted, named once, and a run of them holds the drive; the controller trips on
//     DRIVE_HELD.
// EHLC_TEST_STATE_BINDING=off runs the binding tests with the controller's binding off, to show
// that they fail without it (docs/reliability.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/nodes/controller_node.h"
#include "node_run.h"
#include "plant_process.h"
#include "state_intruder.h"

namespace ehlc::io::dds {
namespace {

using test::PlantProcess;
using test::StateIntruder;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

NodeOptions node_options(dds_domainid_t domain, LinkTiming timing) {
  NodeOptions o;
  o.domain = domain;
  o.timing = timing;
  o.max_seconds = 50;
  // NOLINTNEXTLINE(concurrency-mt-unsafe): read before any thread of the test starts
  const char* binding = std::getenv("EHLC_TEST_STATE_BINDING");
  o.bind_states = binding == nullptr || std::string(binding) != "off";
  return o;
}

// A real-time run on a loaded 2-core VM without real-time scheduling: overruns in a row and
// stalls of tens of ms now and then are not what these tests are about (fast_thread_test.cpp).
rt::RuntimeConfig runtime(rt::Mode mode, std::uint64_t ticks) {
  rt::RuntimeConfig c;
  c.loop.mode = mode;
  c.loop.ticks = ticks;
  c.safety.overruns_trip = 100'000;
  c.safety.sensor_timeout_s = 0.1;  // twice the default (fast_thread_test.cpp)
  return c;
}

// The RMS tracking error over the last 40 % of a run's ticks, in mm.
struct Settled {
  std::vector<double> errors;
  [[nodiscard]] double rms_mm() const {
    double sum = 0.0;
    const std::size_t from = errors.size() * 6 / 10;
    for (std::size_t i = from; i < errors.size(); ++i) sum += errors[i] * errors[i];
    return errors.size() > from ? std::sqrt(sum / static_cast<double>(errors.size() - from)) * 1e3 : 0.0;
  }
};

// The plant node's "the piston between A and B mm" of its last run: the drive's own measurement.
std::pair<double, double> piston_range_mm(const std::string& log) {
  const std::regex line(R"(the piston between (-?[0-9.]+) and (-?[0-9.]+) mm)");
  std::pair<double, double> last{NAN, NAN};
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator(); ++it)
    last = {std::stod((*it)[1]), std::stod((*it)[2])};
  return last;
}

constexpr const char* kNamed = "refused: the axis is bound to the plant of run";

// A third participant writes, for each of the plant's states, a plausible one of its own (y =
// 0.01 m, every validity bit) numbered one above, all through a stepped run: refused as foreign,
// the run's commands are the in-process run's, bit for bit.
TEST(DdsStateBinding, PlausibleStatesFromAThirdParticipantAreRefusedAndTheSteppedRunIsTheInProcessOne) {
  constexpr std::uint64_t kTicks = 2000;
  const dds_domainid_t domain = EHLC_TEST_DDS_DOMAIN_STATES_STEPPED;
  PlantProcess plant(std::to_string(domain), "stepped");
  StopFlag stop;
  Controller controller(node_options(domain, LinkTiming::kStepped), stop);
  StateIntruder intruder(domain, {});

  const PlantConfig rig = load_plant("");
  const rt::RuntimeConfig c = runtime(rt::Mode::kLockstep, kTicks);
  const control::CompensationLaw law{control::CompensationConfig{}};
  const fuzzy::RuleBase model = io::default_compensator();
  const control::Reference reference;
  ReferenceSetpoints setpoints(reference, c.loop.period_ns);
  std::ostringstream out;
  const CompensationResult r = controller.run(
      test::node_run("state-intruder-stepped", kTicks, rig), law, model, c, setpoints, [](const CompensationRecord&) {},
      out);
  intruder.stop();
  const CompensationResult local = test::in_process(rig, law, model, c, reference);
  const StateStream& s = controller.last_report().stream;
  std::printf("  the intruder wrote %llu states; %llu refused as foreign; over DDS hash %llx, in process %llx\n",
              static_cast<unsigned long long>(intruder.written()), static_cast<unsigned long long>(s.foreign),
              static_cast<unsigned long long>(r.command_hash), static_cast<unsigned long long>(local.command_hash));
  ASSERT_FALSE(r.ended_early) << out.str();
  EXPECT_GT(intruder.written(), kTicks / 2) << "the intruder hardly wrote: nothing was tried";
  EXPECT_EQ(r.command_hash, local.command_hash) << "a stranger's state reached the controller\n" << out.str();
  EXPECT_GT(s.foreign, kTicks / 2);
  EXPECT_EQ(s.foreign_writers, 1U);
  EXPECT_EQ(occurrences(out.str(), kNamed), 1U) << out.str();
  EXPECT_EQ(s.sequence.lost(), 0U);
}

// The same in real time, against a run without the intruder on the same plant node: the piston
// (as the drive measures it) stays within the controller's soft limits, the stranger is named
// once and counted, and the settled error is printed beside the one without it.
TEST(DdsStateBinding, InRealTimeThePistonStaysWithinTheSoftLimitsAndTheStrangerIsNamedOnce) {
  constexpr std::uint64_t kTicks = 5000;
  const dds_domainid_t domain = EHLC_TEST_DDS_DOMAIN_STATES_REALTIME;
  const std::string log = ::testing::TempDir() + "state-intruder-realtime-plant.log";
  PlantProcess plant(std::to_string(domain), "realtime", log);
  StopFlag stop;
  Controller controller(node_options(domain, LinkTiming::kRealtime), stop);

  const PlantConfig rig = load_plant("");
  rt::RuntimeConfig c = runtime(rt::Mode::kRealtime, kTicks);
  const rt::SafetyConfig limits = safety_for(rig.params);
  c.safety.soft_limits = true;
  c.safety.position_min_m = limits.position_min_m;
  c.safety.position_max_m = limits.position_max_m;
  const control::CompensationLaw law{control::CompensationConfig{}};
  const fuzzy::RuleBase model = io::default_compensator();
  const control::Reference reference;
  const auto run = [&](std::uint32_t index, std::ostringstream& out, Settled& settled) {
    ReferenceSetpoints setpoints(reference, c.loop.period_ns);
    return controller.run(
        test::node_run("state-intruder-realtime", kTicks, rig, index, 2), law, model, c, setpoints,
        [&](const CompensationRecord& rec) {
          if (rec.tick < kTicks) settled.errors.push_back(rec.sample.y_ref_m - rec.sample.y_m);
        },
        out);
  };
  std::ostringstream quiet_out;
  Settled quiet;
  const CompensationResult without = run(0, quiet_out, quiet);
  ASSERT_FALSE(without.ended_early) << quiet_out.str();
  const StateStream first = controller.last_report().stream;

  StateIntruder intruder(domain, {});
  std::ostringstream out;
  Settled intruded;
  const CompensationResult with = run(1, out, intruded);
  intruder.stop();
  const StateStream s = controller.last_report().stream;
  ASSERT_TRUE(plant.wait(std::chrono::seconds(10)).has_value()) << "the plant node did not end with the runs";
  const auto [low, high] = piston_range_mm(read_file(log));
  std::printf(
      "  settled RMS error %.3f mm with a stranger writing states (%llu written, %llu refused), %.3f mm "
      "without; the piston between %.3f and %.3f mm (soft limits %.1f-%.1f mm)\n",
      intruded.rms_mm(), static_cast<unsigned long long>(intruder.written()),
      static_cast<unsigned long long>(s.foreign), quiet.rms_mm(), low, high, limits.position_min_m * 1e3,
      limits.position_max_m * 1e3);
  ASSERT_FALSE(with.ended_early) << out.str();
  EXPECT_GT(intruder.written(), kTicks / 2);
  EXPECT_GT(s.foreign, kTicks / 2);
  EXPECT_EQ(s.foreign_writers, 1U);
  EXPECT_EQ(occurrences(out.str(), kNamed), 1U) << out.str();
  EXPECT_EQ(occurrences(quiet_out.str(), kNamed), 0U);
  EXPECT_GT(low, limits.position_min_m * 1e3);
  EXPECT_LT(high, limits.position_max_m * 1e3);
  // The real plant's stream in sequence in both runs; the second run's start may drop the first's
  // last states (published until the plant saw the stop event), counted apart, not as faults.
  std::printf("  states of the first run dropped at the second's start: %llu\n",
              static_cast<unsigned long long>(s.sequence.earlier_run()));
  EXPECT_EQ(first.sequence.backwards() + first.sequence.ahead(), 0U);
  EXPECT_EQ(s.sequence.backwards() + s.sequence.ahead(), 0U) << out.str();
  EXPECT_LE(s.sequence.earlier_run(), SequenceCheck::kEarlierRunAtMost);
}

// NaN states from a stranger: refused because of whose they are, before anything reads their
// values, so the run never sees an invalid frame and completes.
TEST(DdsStateBinding, NotFiniteStatesFromAStrangerAreRefusedAsForeignNotAsInvalidSensorData) {
  constexpr std::uint64_t kTicks = 3000;
  const dds_domainid_t domain = EHLC_TEST_DDS_DOMAIN_STATES_NAN;
  PlantProcess plant(std::to_string(domain), "realtime");
  StopFlag stop;
  Controller controller(node_options(domain, LinkTiming::kRealtime), stop);
  StateIntruder intruder(domain, {.not_finite = true});

  const PlantConfig rig = load_plant("");
  const rt::RuntimeConfig c = runtime(rt::Mode::kRealtime, kTicks);
  const control::CompensationLaw law{control::CompensationConfig{}};
  const control::Reference reference;
  ReferenceSetpoints setpoints(reference, c.loop.period_ns);
  std::ostringstream out;
  const CompensationResult r = controller.run(
      test::node_run("state-intruder-nan", kTicks, rig), law, io::default_compensator(), c, setpoints,
      [](const CompensationRecord&) {}, out);
  intruder.stop();
  const StateStream& s = controller.last_report().stream;
  std::printf("  the intruder wrote %llu NaN states, %llu refused as foreign; %llu frames refused as invalid\n",
              static_cast<unsigned long long>(intruder.written()), static_cast<unsigned long long>(s.foreign),
              static_cast<unsigned long long>(r.stats.invalid_frames));
  ASSERT_FALSE(r.ended_early) << out.str();
  EXPECT_EQ(r.stop.cause, rt::StopCause::kDone);
  EXPECT_GT(s.foreign, kTicks / 2);
  EXPECT_EQ(r.stats.invalid_frames, 0U) << "a stranger's frame was judged by its values";
  EXPECT_EQ(occurrences(out.str(), kNamed), 1U) << out.str();
}

// A boundary that lets the test act once the run is bound (the handshake done), and stall the
// lockstep loop once at a tick.
class PausingBoundary final : public rt::PlantIo {
 public:
  PausingBoundary(rt::PlantIo& inner, std::uint64_t at, std::chrono::milliseconds pause)
      : inner_(inner), at_(at), pause_(pause) {}
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    if (tick == at_) std::this_thread::sleep_for(pause_);  // lockstep: the plant waits for us
    return inner_.read_from_rt(tick, out);
  }
  void write_from_rt(std::uint64_t tick, const control::Command& c) noexcept override { inner_.write_from_rt(tick, c); }
  [[nodiscard]] bool ended_from_rt() const noexcept override { return inner_.ended_from_rt(); }
  std::int64_t wait_from_rt(std::uint64_t tick, std::int64_t deadline_ns) noexcept override {
    return inner_.wait_from_rt(tick, deadline_ns);
  }

 private:
  rt::PlantIo& inner_;
  std::uint64_t at_;
  std::chrono::milliseconds pause_;
};

// Run 1 against plant node P1. P1 is stopped (a node that hangs), P2 takes its place and run 2
// binds to it; P1, resumed once run 2 is bound, answers run 2's description as well and
// publishes its states: the controller refuses them, naming P1, and run 2 is P2's, bit for bit.
TEST(DdsStateBinding, APlantThatComesBackIsBoundAnewAndTheOldOneIsRefused) {
  constexpr std::uint64_t kTicks = 3000;
  const dds_domainid_t domain = EHLC_TEST_DDS_DOMAIN_STATES_REBIND;
  const std::string log1 = ::testing::TempDir() + "rebind-plant-1.log";
  PlantProcess first(std::to_string(domain), "stepped", log1);
  StopFlag stop;
  Controller controller(node_options(domain, LinkTiming::kStepped), stop);

  const PlantConfig rig = load_plant("");
  const rt::RuntimeConfig c = runtime(rt::Mode::kLockstep, kTicks);
  const control::CompensationLaw law{control::CompensationConfig{}};
  const fuzzy::RuleBase model = io::default_compensator();
  const control::Reference reference;
  std::ostringstream out1;
  ReferenceSetpoints s1(reference, c.loop.period_ns);
  const CompensationResult r1 = controller.run(
      test::node_run("rebind", kTicks, rig, 0, 2), law, model, c, s1, [](const CompensationRecord&) {}, out1);
  ASSERT_FALSE(r1.ended_early) << out1.str();
  const StateStream run1 = controller.last_report().stream;

  first.signal(SIGSTOP);
  PlantProcess second(std::to_string(domain), "stepped");
  std::optional<PausingBoundary> pausing;
  std::ostringstream out2;
  ReferenceSetpoints s2(reference, c.loop.period_ns);
  const CompensationResult r2 = controller.run(
      test::node_run("rebind", kTicks, rig, 1, 2), law, model, c, s2, [](const CompensationRecord&) {}, out2,
      [&](rt::PlantIo& link) -> rt::PlantIo& {
        first.signal(SIGCONT);  // bound to the second: the first comes back
        return pausing.emplace(link, 100, std::chrono::milliseconds(500));
      });
  const StateStream run2 = controller.last_report().stream;
  const CompensationResult local = test::in_process(rig, law, model, c, reference);
  std::printf("  run 1: %llu states refused as foreign; run 2: %llu from %u writer(s), hash %llx (in process %llx)\n",
              static_cast<unsigned long long>(run1.foreign), static_cast<unsigned long long>(run2.foreign),
              run2.foreign_writers, static_cast<unsigned long long>(r2.command_hash),
              static_cast<unsigned long long>(local.command_hash));
  ASSERT_FALSE(r2.ended_early) << out2.str();
  EXPECT_EQ(r1.command_hash, local.command_hash);
  EXPECT_EQ(r2.command_hash, local.command_hash) << out2.str();
  EXPECT_EQ(run1.foreign, 0U);
  EXPECT_GT(run2.foreign, 0U) << "the first plant node never came back during run 2:\n" << read_file(log1);
  EXPECT_EQ(run2.foreign_writers, 1U);
  EXPECT_EQ(occurrences(out2.str(), "refused: the axis is bound to the plant of run 2"), 1U) << out2.str();
  EXPECT_EQ(occurrences(out2.str(), "answered run 2 as axis 1's plant too; the run stays bound to its plant"), 1U)
      << out2.str();
}

// A participant that answers the run as its plant beside the real plant node (here one that
// answers before it is asked, its description already there when the controller's goes out): the
// controller refuses the run, naming both, rather than binding to either.
TEST(DdsStateBinding, TwoParticipantsAnsweringOneRunAsItsPlantAreRefused) {
  const dds_domainid_t domain = EHLC_TEST_DDS_DOMAIN_STATES_TWO_PLANTS;
  PlantProcess plant(std::to_string(domain), "stepped");
  StopFlag stop;
  Controller controller(node_options(domain, LinkTiming::kStepped), stop);
  const PlantConfig rig = load_plant("");
  const RunInfo d = test::node_run("two-plants", 1000, rig);
  const Participant stranger(domain);
  const Topics topics(stranger.get());
  Writer<ehlc_RunDescription> answers = make_writer<ehlc_RunDescription>(topics, topics.run, "ehlc_run");
  RunInfo mine = d;
  mine.role = ehlc_ROLE_PLANT;
  mine.timing = LinkTiming::kStepped;
  write_run(answers, 1, mine);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // discovered, its answer delivered

  const rt::RuntimeConfig c = runtime(rt::Mode::kLockstep, 1000);
  const control::Reference reference;
  ReferenceSetpoints setpoints(reference, c.loop.period_ns);
  std::ostringstream out;
  try {
    (void)controller.run(
        d, control::CompensationLaw{control::CompensationConfig{}}, io::default_compensator(), c, setpoints,
        [](const CompensationRecord&) {}, out);
    ADD_FAILURE() << "the run started with two plants answering it:\n" << out.str();
  } catch (const std::runtime_error& e) {
    std::printf("  %s\n", e.what());
    EXPECT_NE(std::string(e.what()).find("run 1 refused: two participants answered as axis 1's plant ("),
              std::string::npos)
        << e.what();
  }
}

// The plant file of the lab rig lifting +60 kg, written for a plant node's --params.
std::string lab_rig_60kg() {
  std::string text = read_file(std::string(EHLC_SOURCE_DIR) + "/scenarios/plant/lab-rig.toml");
  const std::string from = "load_mass_kg = 0.0 ";
  const std::size_t at = text.find(from);
  if (at == std::string::npos) return {};
  text.replace(at, from.size(), "load_mass_kg = 60.0");
  const std::string path = ::testing::TempDir() + "lab-rig-60kg.toml";
  std::ofstream(path) << text;
  return path;
}

// A bound controller that runs away: from tick `from`, every command the law makes is replaced
// by `omega` (COMMAND_RUN), or, for the ticks in [bad_from, bad_to), by `bad`. Below the runtime's
// own checks, as a faulty controller or a bad gateway would.
class RunawayBoundary final : public rt::PlantIo {
 public:
  struct Plan {
    std::uint64_t from = UINT64_MAX;
    double omega = 0.0;
    std::vector<std::pair<std::uint64_t, double>> bad;  ///< tick, command
  };
  RunawayBoundary(rt::PlantIo& inner, Plan plan) : inner_(inner), plan_(std::move(plan)) {}
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    return inner_.read_from_rt(tick, out);
  }
  void write_from_rt(std::uint64_t tick, const control::Command& c) noexcept override {
    control::Command sent = c;
    if (tick >= plan_.from) sent = {plan_.omega, control::CommandMode::kRun};
    for (const auto& [t, omega] : plan_.bad) {
      if (t == tick) sent = {omega, control::CommandMode::kRun};
    }
    inner_.write_from_rt(tick, sent);
  }
  [[nodiscard]] bool ended_from_rt() const noexcept override { return inner_.ended_from_rt(); }
  std::int64_t wait_from_rt(std::uint64_t tick, std::int64_t deadline_ns) noexcept override {
    return inner_.wait_from_rt(tick, deadline_ns);
  }

 private:
  rt::PlantIo& inner_;
  Plan plan_;
};

// The controller, its own soft limits off, commands full speed outward from tick 300 while the
// drive lifts +60 kg: the drive's braking check holds it inside its own window, the load stays
// on the valve (< 1 mm in the 10 s after it stood), and the controller trips on DRIVE_HELD.
TEST(DdsDrive, ARunawayControllerIsBrakedInsideTheDrivesWindowAndTheLoadHeldOnTheValve) {
  constexpr std::uint64_t kTicks = 14000;  // the plant holds to the run's planned end: > 10 s after
  const dds_domainid_t domain = EHLC_TEST_DDS_DOMAIN_DRIVE_RUNAWAY;
  const std::string params = lab_rig_60kg();
  ASSERT_FALSE(params.empty());
  const std::string log = ::testing::TempDir() + "drive-runaway-plant.log";
  PlantProcess plant(std::to_string(domain), "realtime", log, {"--params", params});
  StopFlag stop;
  Controller controller(node_options(domain, LinkTiming::kRealtime), stop);

  const PlantConfig rig = load_plant(params);
  const rt::RuntimeConfig c = runtime(rt::Mode::kRealtime, kTicks);  // no soft limits: rt's default
  const control::CompensationLaw law{control::CompensationConfig{}};
  const control::Reference reference;
  ReferenceSetpoints setpoints(reference, c.loop.period_ns);
  std::optional<RunawayBoundary> runaway;
  std::ostringstream out;
  const CompensationResult r = controller.run(
      test::node_run("drive-runaway", kTicks, rig), law, io::default_compensator(), c, setpoints,
      [](const CompensationRecord&) {}, out,
      [&](rt::PlantIo& link) -> rt::PlantIo& {
        RunawayBoundary::Plan plan;
        plan.from = 300;
        plan.omega = rig.params.max_speed_rad_s;
        return runaway.emplace(link, plan);
      });
  ASSERT_TRUE(plant.wait(std::chrono::seconds(30)).has_value()) << "the plant node did not end its held run";
  const std::string said = read_file(log);
  EXPECT_EQ(r.stop.cause, rt::StopCause::kDriveHeld) << out.str();
  const std::regex hold(
      R"(braking hold from step ([0-9]+) at y = ([0-9.]+) mm: moved (-?[0-9.]+) mm in ([0-9.]+) s, valve (\w+); )"
      R"(between ([0-9.]+) and ([0-9.]+) mm since \(the window ([0-9.]+)-([0-9.]+) mm\); it stood at y = ([0-9.]+) )"
      R"(mm ([0-9.]+) s after, and moved (-?[0-9.]+) mm in the ([0-9.]+) s since)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(said, m, hold)) << said;
  const double held_at = std::stod(m[2]), highest = std::stod(m[7]), window_max = std::stod(m[9]);
  const double stood_at = std::stod(m[10]), drift = std::stod(m[12]), drift_s = std::stod(m[13]);
  std::printf(
      "  held at %.3f mm, the highest %.3f mm (the window's edge %.3f mm), stood at %.3f mm, then moved "
      "%.3f mm in %.1f s, valve %s\n",
      held_at, highest, window_max, stood_at, drift, drift_s, std::string(m[5]).c_str());
  EXPECT_EQ(m[5], "closed");
  EXPECT_LT(highest, window_max) << "the drive did not stop inside its window";
  EXPECT_GE(drift_s, 10.0);
  EXPECT_LT(std::abs(drift), 1.0) << "the +60 kg load was not held";
  EXPECT_NE(said.find("DRIVE_HELD"), std::string::npos) << said;
}

// Commands that are not finite or out of range, from the bound controller in a stepped run:
// three NaN and two 1e300 among good ones are counted and named once each; a run of five
// infinities holds the drive, and the controller trips on DRIVE_HELD.
TEST(DdsDrive, CommandsNotFiniteOrOutOfRangeAreNamedOnceAndARunOfThemHoldsTheDrive) {
  constexpr std::uint64_t kTicks = 3000;
  const dds_domainid_t domain = EHLC_TEST_DDS_DOMAIN_DRIVE_COMMANDS;
  const std::string log = ::testing::TempDir() + "drive-commands-plant.log";
  PlantProcess plant(std::to_string(domain), "stepped", log);
  StopFlag stop;
  Controller controller(node_options(domain, LinkTiming::kStepped), stop);

  const PlantConfig rig = load_plant("");
  const rt::RuntimeConfig c = runtime(rt::Mode::kLockstep, kTicks);
  const control::CompensationLaw law{control::CompensationConfig{}};
  const control::Reference reference;
  ReferenceSetpoints setpoints(reference, c.loop.period_ns);
  RunawayBoundary::Plan plan;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  plan.bad = {{500, nan}, {501, nan}, {600, nan}, {700, 1e300}, {701, -1e300}};
  for (std::uint64_t t = 1000; t < 1010; ++t) plan.bad.emplace_back(t, inf);
  std::optional<RunawayBoundary> faulty;
  std::ostringstream out;
  const CompensationResult r = controller.run(
      test::node_run("drive-commands", kTicks, rig), law, io::default_compensator(), c, setpoints,
      [](const CompensationRecord&) {}, out,
      [&](rt::PlantIo& link) -> rt::PlantIo& { return faulty.emplace(link, plan); });
  ASSERT_TRUE(plant.wait(std::chrono::seconds(10)).has_value()) << "the plant node did not end with the run";
  const std::string said = read_file(log);
  std::printf("%s", said.c_str());
  EXPECT_EQ(r.stop.cause, rt::StopCause::kDriveHeld) << out.str();
  EXPECT_EQ(occurrences(said, ": not finite ("), 1U) << said;
  EXPECT_EQ(occurrences(said, ": out of range ("), 1U) << said;
  EXPECT_NE(said.find("step 1004: 5 commands in a row not finite"), std::string::npos) << said;
  EXPECT_NE(said.find("; 13 not finite, 2 out of range)"), std::string::npos) << said;
  EXPECT_NE(said.find("command hold from step 1004"), std::string::npos) << said;
}

// A controller that numbers its commands beyond the run (as one that numbers them across runs
// would, from 10^6): the plant drops the first 64 as an earlier run's, refuses the rest out of
// sequence, naming it, and its command watchdog, armed by them, holds the drive: not a drive left
// unheeded with nothing said.
TEST(DdsDrive, AControllerWhoseEveryCommandIsOutOfSequenceHoldsTheDrive) {
  const dds_domainid_t domain = EHLC_TEST_DDS_DOMAIN_DRIVE_SEQUENCE;
  const std::string log = ::testing::TempDir() + "drive-sequence-plant.log";
  PlantProcess plant(std::to_string(domain), "realtime", log);
  const Participant fake(domain);
  const Topics topics(fake.get());
  Writer<ehlc_RunDescription> runs = make_writer<ehlc_RunDescription>(topics, topics.run, "ehlc_run");
  Writer<ehlc_ActuatorCommand> commands =
      make_writer<ehlc_ActuatorCommand>(topics, topics.command, "ehlc_actuator_command");
  Qos q;
  state_qos(LinkTiming::kRealtime, q);
  Reader<ehlc_ActuatorState> states(fake.get(), topics.state, q, "ehlc_actuator_state");
  RunInfo d = test::node_run("drive-sequence", 1000, load_plant(""));
  d.timing = LinkTiming::kRealtime;
  write_run(runs, 1, d);
  // One command a period, answering the newest state, for 2 s.
  std::uint64_t newest = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  for (std::uint64_t k = 0; std::chrono::steady_clock::now() < until; ++k) {
    while (const std::optional<ehlc_ActuatorState> st = states.take()) newest = st->sequence_number;
    ehlc_ActuatorCommand c = to_command(1, newest, rt::now_ns(), {0.0, control::CommandMode::kRun});
    c.sequence_number = 1'000'000 + k;
    commands.write(c);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(plant.wait(std::chrono::seconds(10)).has_value()) << "the plant node did not end the run";
  const std::string said = read_file(log);
  std::printf("%s", said.c_str());
  EXPECT_NE(said.find("is more than the controller can have sent by now"), std::string::npos) << said;
  EXPECT_NE(said.find("command watchdog: no command for 500 periods"), std::string::npos) << said;
  EXPECT_NE(said.find("; 64 of its earlier run dropped"), std::string::npos) << said;
  EXPECT_NE(said.find(", 1 watchdog holds"), std::string::npos) << said;
}

// A controller that ends its run slowly: its safe stop's last command (COMMAND_BRAKE at speed
// 0) comes on time, and its stop event three watchdogs later (the hour's soak saw 439 ms). The
// drive is at rest as the watchdog would leave it: not held, said once. A command to move after
// such a silence is held, as one after any silence longer than the watchdog is.
class SlowRunEnd {
 public:
  SlowRunEnd(dds_domainid_t domain, const std::string& log)
      : plant_(std::to_string(domain), "realtime", log, {"--watchdog-periods", "50"}),
        fake_(domain),
        topics_(fake_.get()),
        runs_(make_writer<ehlc_RunDescription>(topics_, topics_.run, "ehlc_run")),
        commands_(make_writer<ehlc_ActuatorCommand>(topics_, topics_.command, "ehlc_actuator_command")),
        events_(topics_, 1, ehlc_ROLE_CONTROLLER),
        states_(fake_.get(), topics_.state, qos_, "ehlc_actuator_state") {
    RunInfo d = test::node_run("slow-end", 100'000, load_plant(""));
    d.timing = LinkTiming::kRealtime;
    write_run(runs_, 1, d);
  }
  // One command a period for `ms`, answering the newest state; the first once the plant's first
  // state has come (its run started: no command numbered before it).
  void commands(int ms, double omega, control::CommandMode mode) {
    const auto started = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (newest_ == 0 && std::chrono::steady_clock::now() < started) {
      while (const std::optional<ehlc_ActuatorState> st = states_.take()) newest_ = st->sequence_number + 1;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < until) {
      while (const std::optional<ehlc_ActuatorState> st = states_.take()) newest_ = st->sequence_number + 1;
      ehlc_ActuatorCommand c = to_command(1, newest_ - 1, rt::now_ns(), {omega, mode});
      c.sequence_number = sequence_++;
      commands_.write(c);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  void stop() { events_.write(ehlc_EVENT_STOP, 0, "run 'run' done"); }
  std::optional<int> wait() { return plant_.wait(std::chrono::seconds(10)); }

 private:
  struct StateQos : Qos {
    StateQos() { state_qos(LinkTiming::kRealtime, *this); }
  };
  PlantProcess plant_;
  Participant fake_;
  Topics topics_;
  Writer<ehlc_RunDescription> runs_;
  Writer<ehlc_ActuatorCommand> commands_;
  EventWriter events_;
  StateQos qos_;
  Reader<ehlc_ActuatorState> states_;
  std::uint64_t newest_ = 0;
  std::uint64_t sequence_ = 0;
};

TEST(DdsDrive, ARunEndedSlowlyAtRestIsNotHeld) {
  const std::string log = ::testing::TempDir() + "drive-slow-end-plant.log";
  SlowRunEnd run(EHLC_TEST_DDS_DOMAIN_DRIVE_SLOW_END, log);
  run.commands(1000, 20.0, control::CommandMode::kRun);
  run.commands(100, 0.0, control::CommandMode::kBrake);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));  // three watchdogs
  run.stop();
  ASSERT_TRUE(run.wait().has_value()) << "the plant node did not end the run on its stop event";
  const std::string said = read_file(log);
  std::printf("%s", said.c_str());
  EXPECT_NE(said.find("periods, the drive at rest as its controller left it"), std::string::npos) << said;
  EXPECT_EQ(said.find("command watchdog"), std::string::npos) << said;
  EXPECT_NE(said.find(", 0 watchdog holds"), std::string::npos) << said;
}

TEST(DdsDrive, ACommandToMoveAfterASilenceAtRestHoldsTheDrive) {
  const std::string log = ::testing::TempDir() + "drive-rest-move-plant.log";
  SlowRunEnd run(EHLC_TEST_DDS_DOMAIN_DRIVE_REST_MOVE, log);
  run.commands(1000, 20.0, control::CommandMode::kRun);
  run.commands(100, 0.0, control::CommandMode::kBrake);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  run.commands(100, 0.0, control::CommandMode::kBrake);  // at rest again: still not held
  run.commands(200, 20.0, control::CommandMode::kRun);
  // Held: said at once (the held run's end comes 30 s after the stop event, kHeldAfterStop).
  const std::string hold = "command watchdog: a command to move after more than 50 periods without one";
  std::string said;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while ((said = read_file(log)).find(hold) == std::string::npos && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::printf("%s", said.c_str());
  EXPECT_NE(said.find(hold), std::string::npos) << said;
  EXPECT_EQ(occurrences(said, "the drive at rest as its controller left it"), 1U) << said;  // said once
  EXPECT_EQ(occurrences(said, "command watchdog"), 1U) << said;
}

// A stepped run's state that no command answers (lost on its way: a foreign writer on the
// axis's instance can push it out of the controller's history) is written again after 100 ms,
// the same sample: its sensors are not read again, so the run stays the run.
TEST(DdsDrive, AnUnansweredSteppedStateIsWrittenAgainTheSame) {
  const dds_domainid_t domain = EHLC_TEST_DDS_DOMAIN_STEPPED_AGAIN;
  const std::string log = ::testing::TempDir() + "stepped-again-plant.log";
  PlantProcess plant(std::to_string(domain), "stepped", log);
  const Participant fake(domain);
  const Topics topics(fake.get());
  Writer<ehlc_RunDescription> runs = make_writer<ehlc_RunDescription>(topics, topics.run, "ehlc_run");
  Writer<ehlc_ActuatorCommand> commands =
      make_writer<ehlc_ActuatorCommand>(topics, topics.command, "ehlc_actuator_command");
  EventWriter events(topics, 1, ehlc_ROLE_CONTROLLER);
  Qos q;
  state_qos(LinkTiming::kStepped, q);
  Reader<ehlc_ActuatorState> states(fake.get(), topics.state, q, "ehlc_actuator_state");
  RunInfo d = test::node_run("stepped-again", 1000, load_plant(""));
  d.timing = LinkTiming::kStepped;
  write_run(runs, 1, d);
  const auto next_state = [&](std::chrono::milliseconds within) -> std::optional<ehlc_ActuatorState> {
    const auto until = std::chrono::steady_clock::now() + within;
    while (std::chrono::steady_clock::now() < until) {
      if (std::optional<ehlc_ActuatorState> st = states.take()) return st;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return std::nullopt;
  };
  const auto answer = [&](const ehlc_ActuatorState& st) {
    ehlc_ActuatorCommand c = to_command(1, st.sequence_number, rt::now_ns(), {20.0, control::CommandMode::kRun});
    c.sequence_number = st.sequence_number;
    commands.write(c);
  };
  for (std::uint64_t k = 0; k < 5; ++k) {
    const std::optional<ehlc_ActuatorState> st = next_state(std::chrono::seconds(10));
    ASSERT_TRUE(st.has_value()) << "no state " << k;
    ASSERT_EQ(st->sequence_number, k);
    answer(*st);
  }
  const std::optional<ehlc_ActuatorState> first = next_state(std::chrono::seconds(5));
  ASSERT_TRUE(first.has_value());
  ASSERT_EQ(first->sequence_number, 5U);
  const auto asked = std::chrono::steady_clock::now();
  const std::optional<ehlc_ActuatorState> again = next_state(std::chrono::seconds(2));  // left unanswered
  ASSERT_TRUE(again.has_value()) << "state 5 was not written again";
  const double after_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - asked).count();
  EXPECT_GE(after_ms, 90.0);
  EXPECT_EQ(std::memcmp(&*again, &*first, sizeof *first), 0) << "a different sample: its sensors read again";
  answer(*again);
  const std::optional<ehlc_ActuatorState> six = next_state(std::chrono::seconds(5));
  ASSERT_TRUE(six.has_value());
  EXPECT_EQ(six->sequence_number, 6U);
  answer(*six);
  events.write(ehlc_EVENT_STOP, 0, "run 'run' done");
  ASSERT_TRUE(plant.wait(std::chrono::seconds(10)).has_value()) << "the plant node did not end on the stop event";
  const std::string said = read_file(log);
  std::printf("%s", said.c_str());
  EXPECT_NE(said.find(", 1 states written again (unanswered for 100 ms)"), std::string::npos) << said;
}

}  // namespace
}  // namespace ehlc::io::dds
