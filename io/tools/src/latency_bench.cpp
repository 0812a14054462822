// The latency benchmark: the blocks (ours under rt::run, cyclictest as a child process), the
// load (stress-ng as a child process), the merged histograms, latency.json, the tables and the
// figure lines.
#include "ehlc/io/tools/latency_bench.h"

#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <iomanip>
#include <limits>
#include <optional>
#include <ostream>
#include <set>
#include <span>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "ehlc/control/compensation.h"
#include "ehlc/control/reference.h"
#include "ehlc/io/base/config.h"
#include "ehlc/io/base/output_dir.h"
#include "ehlc/io/base/plot_script.h"
#include "ehlc/io/base/process.h"
#include "ehlc/io/base/realtime_report.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/names.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/rt/process_setup.h"

namespace ehlc::io::latency_bench {
namespace {

using Clock = std::chrono::steady_clock;
using Hist = rt::LatencyHistogram;

// The layout both programs run in: ThreadPlacement::two_core()'s fast thread (SCHED_FIFO 80 on
// CPU 1), the rest of ours on CPU 0; cyclictest's measuring thread gets the same.
const rt::ThreadRealtimeConfig kFast = rt::ThreadPlacement::two_core().fast;
constexpr int kSlowCpu = 0;
constexpr double kLearnEverySeconds = 0.2;               // a learning batch, and its activation lag (1 kHz's 200 ticks)
constexpr double kLoadSettleSeconds = 1.0;               // stress-ng's workers running before the first block
constexpr std::uint64_t kBlockWakeupsAt10kHz = 100'000;  // the least per block at 10 kHz
constexpr const char* kLoadProgram = "stress-ng";
constexpr const char* kPeerProgram = "cyclictest";

std::int64_t period_ns_of(std::int64_t rate_hz) { return 1'000'000'000 / rate_hz; }
std::uint64_t ticks_of(std::int64_t rate_hz, double seconds) {
  return static_cast<std::uint64_t>(std::llround(seconds * static_cast<double>(rate_hz)));
}
double us(std::uint64_t ns) { return static_cast<double>(ns) / 1e3; }

// "1khz", "10khz", "500hz": the rate in a figure's name.
std::string rate_tag(std::int64_t rate_hz) {
  return rate_hz % 1000 == 0 ? std::to_string(rate_hz / 1000) + "khz" : std::to_string(rate_hz) + "hz";
}
// "1 kHz", "10 kHz", "500 Hz".
std::string rate_text(std::int64_t rate_hz) {
  return rate_hz % 1000 == 0 ? std::to_string(rate_hz / 1000) + " kHz" : std::to_string(rate_hz) + " Hz";
}
// "10", "2.5": seconds or minutes as given.
std::string seconds_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

const char* program_name(Program p) { return p == Program::kOurs ? "ours" : "cyclictest"; }

double per_million(std::uint64_t n, std::uint64_t of) {
  return of == 0 ? 0.0 : static_cast<double>(n) * 1e6 / static_cast<double>(of);
}
// Ours over cyclictest's; both quantiles are bin edges, 1 us or more.
double ratio(std::uint64_t ours_ns, std::uint64_t peer_ns) {
  return peer_ns == 0 ? 0.0 : static_cast<double>(ours_ns) / static_cast<double>(peer_ns);
}

// ---------------------------------------------------------------- child processes

// A tool run beside the benchmark (cyclictest, stress-ng, a plant node), its output in `log`. It
// gets a process group of its own, so that a terminal's SIGINT reaches this process alone and
// the tool is stopped in order, and SIGINT and SIGTERM unblocked (our threads block them for
// the signal thread, stop_on_signals).
ChildProcess start_tool(std::vector<std::string> argv, const std::filesystem::path& log) {
  ChildOptions c;
  c.argv = std::move(argv);
  c.log = log;
  c.own_group = true;
  c.default_signals = true;
  return ChildProcess(std::move(c));
}

// The last lines of a tool's log, for an error that quotes it.
std::string log_tail(const std::filesystem::path& log) {
  std::string tail;
  for (const std::string& line : last_lines(log, 5)) tail += "\n  " + line;
  return tail.empty() ? " (no output)" : tail;
}

// A temporary directory for the tools' output, removed at the end.
class WorkDir {
 public:
  WorkDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "ehlc-bench-latency-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("cannot create a directory like " + pattern);
    path_ = pattern;
  }
  WorkDir(const WorkDir&) = delete;
  WorkDir& operator=(const WorkDir&) = delete;
  ~WorkDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
};

// The load: two CPU workers of stress-ng on our two CPUs, at normal priority.
std::vector<std::string> load_command() {
  return {kLoadProgram, "--cpu", "2", "--taskset", std::to_string(kSlowCpu) + "," + std::to_string(kFast.cpu)};
}
std::string load_text() {
  std::string s;
  for (const std::string& a : load_command()) s += (s.empty() ? "" : " ") + a;
  return s + " (normal priority)";
}
std::vector<std::string> with_timeout(std::vector<std::string> argv, double seconds) {
  argv.emplace_back("--timeout");
  argv.push_back(std::to_string(static_cast<long>(std::ceil(seconds))) + "s");
  return argv;
}

// The load while it lives, stopped with its workers when it ends; its --timeout (the time the
// blocks need and a minute) a net should this process be killed outright.
class LoadGenerator {
 public:
  LoadGenerator(const std::filesystem::path& work, double seconds_needed)
      : log_(work / "stress-ng.log"), process_(start_tool(with_timeout(load_command(), seconds_needed + 60.0), log_)) {
    std::this_thread::sleep_for(std::chrono::duration<double>(kLoadSettleSeconds));
    if (const std::optional<ExitStatus> status = process_.wait_for(std::chrono::milliseconds(0))) {
      throw std::runtime_error("stress-ng ended at once (exit status " + std::to_string(status->code) +
                               "):" + log_tail(log_));
    }
  }
  LoadGenerator(const LoadGenerator&) = delete;
  LoadGenerator& operator=(const LoadGenerator&) = delete;
  ~LoadGenerator() { (void)process_.stop(SIGTERM, std::chrono::seconds(5)); }
  /// Throws when stress-ng has ended: the blocks after it would not have been loaded.
  void check_running() {
    if (const std::optional<ExitStatus> status = process_.wait_for(std::chrono::milliseconds(0))) {
      throw std::runtime_error("stress-ng ended during the loaded blocks (exit status " + std::to_string(status->code) +
                               "):" + log_tail(log_));
    }
  }

 private:
  std::filesystem::path log_;
  ChildProcess process_;
};

// ---------------------------------------------------------------- ours

// As `ehlc control --rt` runs, at `rate_hz` for `ticks` ticks: the learner learning a batch
// every 0.2 s whatever the rate (200 ticks at 1 kHz, 2000 at 10 kHz), its snapshot active 0.2 s
// later, each capped to fit the rings (config.h); a refused real-time setting is an error. One
// safety setting differs from `ehlc control`'s: overruns in a row never trip the axis (a
// scenario's overruns_trip may be raised as well): a trip would end the block early, its later
// misses uncounted and fewer wake-ups ours than cyclictest's. Each overrun is a miss instead.
rt::RuntimeConfig our_runtime(std::int64_t rate_hz, std::uint64_t ticks, const plant::ActuatorParams& params) {
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kRealtime;
  c.loop.period_ns = period_ns_of(rate_hz);
  c.loop.ticks = ticks;
  const std::uint64_t learn_ticks =
      std::clamp<std::uint64_t>(ticks_of(rate_hz, kLearnEverySeconds), 1, rt::kRingCapacity / 4);
  c.schedule.batch_ticks = static_cast<std::uint32_t>(learn_ticks);
  c.schedule.activation_lag_ticks = static_cast<std::uint32_t>(learn_ticks);
  c.safety = safety_for(params);
  c.safety.overruns_trip = std::numeric_limits<std::uint32_t>::max();
  c.threads = rt::ThreadPlacement::two_core();
  c.threads.require = true;
  return c;
}

// What both kinds of our blocks run, as `ehlc control` does: its law and empty compensator on
// the embedded lab rig, tracking the default reference, on our_runtime's settings.
struct OurSetup {
  OurSetup(std::int64_t rate_hz, std::uint64_t ticks) : runtime(our_runtime(rate_hz, ticks, rig.params)) {
    law.check(initial);
  }
  PlantConfig rig = load_plant("");
  rt::RuntimeConfig runtime;
  control::CompensationLaw law{control::CompensationConfig{}};
  fuzzy::RuleBase initial = default_compensator();
  control::Reference reference;
};

// What every block of ours measures, from the runtime's result.
Block our_block(const CompensationResult& r, std::uint64_t ticks, const TrackingError& tracking) {
  Block b;
  b.program = Program::kOurs;
  b.ticks = ticks;
  b.wake.add(r.stats.wake_latency);
  b.compute.add(r.stats.compute);
  b.wakeups = r.stats.wake_latency.count();
  b.misses = r.stats.overruns;
  b.skipped_ticks = r.stats.skipped_ticks;
  b.snapshots_applied = r.stats.snapshots_applied;
  b.late_snapshots = r.stats.late_snapshots;
  b.ring_overflows = r.learner_ring_overflows + r.telemetry_ring_overflows;
  b.records = tracking.records();
  b.tracking_rms_m = tracking.rms_m();
  b.stop = rt::stop_cause_name(r.stop.cause);
  b.sensor_misses = r.stats.sensor_misses;
  b.start_shift_periods = r.stats.start_shift_periods;
  return b;
}

// One block of ours against the simulated plant in this process; nothing when a stop request
// ended it.
std::optional<Block> run_our_block(std::int64_t rate_hz, std::uint64_t ticks, StopFlag* stop,
                                   std::vector<std::string>& applied) {
  const OurSetup s(rate_hz, ticks);
  LocalRig rig(s.rig, s.reference, s.runtime.loop.period_ns);
  TrackingError tracking;
  rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> observers;
  observers.records = [&tracking](const CompensationRecord& rec) { tracking.add_from_telemetry(rec); };
  rt::AxisControl axis;
  const AttachedAxis attached(stop, axis);
  const CompensationResult r = rt::run(rig.plant, rig.setpoints, s.law, s.initial, s.runtime, observers, &axis);
  if (stop != nullptr && stop->requested()) return std::nullopt;
  if (applied.empty()) applied = r.realtime.applied;
  return our_block(r, ticks, tracking);
}

// ---------------------------------------------------------------- ours over DDS

// The plant node's place: CPU 0 at SCHED_FIFO 50, where PREEMPT_RT puts a NIC's IRQ threads,
// the path a real actuator's states would come in by: below our DDS I/O thread (70) and the
// fast thread (80, CPU 1), above Cyclone's, the learner's and telemetry's normal threads.
constexpr int kPlantNodePriority = 50;
// Its command watchdog: 200 ms without a command, at least 200 periods (dds.Nodes.realtime's).
constexpr double kPlantWatchdogSeconds = 0.2;
constexpr std::uint32_t kPlantWatchdogPeriods = 200;
const char* const kChrt = "chrt";
const char* const kTaskset = "taskset";

// `chrt -f 50 taskset -c 0 ehlc plant-node --timing realtime ...`: the embedded lab rig, any
// run at the period from y0, ending by itself a minute after the block should have.
std::vector<std::string> plant_node_command(const Options& o, std::int64_t rate_hz, double y0, double seconds) {
  std::ostringstream y;
  y << std::setprecision(17) << y0;
  return {kChrt,
          "-f",
          std::to_string(kPlantNodePriority),
          kTaskset,
          "-c",
          std::to_string(kSlowCpu),
          o.ehlc_program.string(),
          "plant-node",
          "--timing",
          "realtime",
          "--domain",
          std::to_string(o.domain),
          "--period-us",
          std::to_string(period_ns_of(rate_hz) / 1000),
          "--initial-position-m",
          y.str(),
          "--watchdog-periods",
          std::to_string(std::max<std::uint64_t>(kPlantWatchdogPeriods, ticks_of(rate_hz, kPlantWatchdogSeconds))),
          "--max-seconds",
          std::to_string(static_cast<long>(std::ceil(seconds)) + 60)};
}

std::string dds_text() {
  return "ours against ehlc plant-node --timing realtime (a fresh one per block, CPU " + std::to_string(kSlowCpu) +
         ", SCHED_FIFO " + std::to_string(kPlantNodePriority) +
         ") over DDS on the loopback interface: our DDS I/O thread at SCHED_FIFO 70 on CPU 0, Cyclone's threads, "
         "telemetry published";
}

// Our side of a block over DDS: as `ehlc run --dds --timing realtime --rt` describes a run.
dds::RunInfo dds_run(const PlantConfig& rig, const rt::RuntimeConfig& c, double y0, std::size_t index) {
  dds::RunInfo d;
  d.run_index = static_cast<std::uint32_t>(index);
  d.run_count = 1;
  d.scenario_name = "ehlc bench latency";
  d.run_name = "block " + std::to_string(index + 1);
  d.parameter_hash = dds::parameter_hash(rig.params, rig.drift, rig.noise);
  d.seed = 1;
  d.period_ns = c.loop.period_ns;
  d.substep_s = rig.params.substep_s;
  d.ticks = c.loop.ticks;
  d.initial_position_m = y0;
  return d;
}

// One block of ours against a fresh plant node over DDS, the controller's output in a log;
// nothing when a stop request ended it. Throws std::runtime_error, quoting both logs, when the
// plant node fails or the link does.
std::optional<Block> run_our_block_over_dds(const Options& o, std::int64_t rate_hz, std::uint64_t ticks, double seconds,
                                            std::size_t index, const std::filesystem::path& work,
                                            std::vector<std::string>& applied) {
  StopFlag unstoppable;  // without a stop request's source
  StopFlag& stop = o.stop != nullptr ? *o.stop : unstoppable;
  const OurSetup s(rate_hz, ticks);
  const double y0 = s.reference.at(0.0);
  ReferenceSetpoints setpoints(s.reference, s.runtime.loop.period_ns);
  const std::filesystem::path plant_log = work / "plant-node.log";
  const std::filesystem::path controller_log = work / "controller.log";
  ChildProcess plant = start_tool(plant_node_command(o, rate_hz, y0, seconds), plant_log);
  const auto failed = [&](const std::string& what) {
    return std::runtime_error("block " + std::to_string(index + 1) + " over DDS: " + what + "\nthe plant node's log:" +
                              log_tail(plant_log) + "\nthe controller's log:" + log_tail(controller_log));
  };
  TrackingError tracking;
  std::optional<CompensationResult> r;
  dds::LinkReport link;
  {
    std::ofstream log(controller_log);
    dds::NodeOptions n;
    n.domain = static_cast<dds_domainid_t>(o.domain);
    n.timing = LinkTiming::kRealtime;
    n.peer_timeout = std::chrono::seconds(20);
    dds::Controller controller(n, stop);
    controller.await_enable("latency block", log);
    if (stop.requested()) return std::nullopt;
    try {
      r.emplace(controller.run(
          dds_run(s.rig, s.runtime, y0, index), s.law, s.initial, s.runtime, setpoints,
          [&tracking](const CompensationRecord& rec) { tracking.add_from_telemetry(rec); }, log));
    } catch (const rt::RealtimeRefused&) {
      throw;
    } catch (const std::exception& e) {
      log.flush();
      throw failed(e.what());
    }
    link = controller.last_report();
  }
  const std::optional<ExitStatus> status = plant.wait_for(std::chrono::seconds(10));
  if (stop.requested()) return std::nullopt;
  if (!status) throw failed("the plant node did not end within 10 s of the run");
  if (!status->ok()) throw failed("the plant node exited with status " + std::to_string(status->code));
  if (applied.empty()) applied = r->realtime.applied;
  Block b = our_block(*r, ticks, tracking);
  b.dds_states = link.pump.states;
  b.dds_commands = link.pump.commands;
  b.dds_added.add(link.pump.added_latency);
  return b;
}

// ---------------------------------------------------------------- cyclictest

// cyclictest with our fast thread's settings: one thread, SCHED_FIFO 80, on CPU 1, its main
// thread on CPU 0, mlockall, the same period, `loops` wake-ups, a 1 us histogram to 5 ms as
// ours, the results as JSON.
std::vector<std::string> peer_command(std::int64_t rate_hz, std::uint64_t loops, const std::filesystem::path& json) {
  return {kPeerProgram,
          "-q",
          "-m",
          "-t",
          "1",
          "-p",
          std::to_string(kFast.priority),
          "-a",
          std::to_string(kFast.cpu),
          "--mainaffinity=" + std::to_string(kSlowCpu),
          "-i",
          std::to_string(period_ns_of(rate_hz) / 1000),
          "-h",
          std::to_string(Hist::kBins),
          "-l",
          std::to_string(loops),
          "--json=" + json.string()};
}

// cyclictest's --json: thread 0's histogram {"us": count} (up to -h), cycles, min and max in us,
// and the CPU it measured on, which must be our fast thread's.
Block read_peer_results(const std::filesystem::path& json) {
  Block b;
  b.program = Program::kCyclictest;
  try {
    const nlohmann::json doc = nlohmann::json::parse(read_text_file(json, "cyclictest's results", kDataFileMaxBytes));
    const nlohmann::json& thread = doc.at("thread").at("0");
    std::uint64_t binned = 0;
    for (const auto& [bin_us, count] : thread.at("histogram").items()) {
      const auto n = count.get<std::uint64_t>();
      b.wake.add_bin(std::stoul(bin_us), n);
      binned += n;
    }
    b.wakeups = thread.at("cycles").get<std::uint64_t>();
    if (b.wakeups < binned) {
      throw std::runtime_error("cannot read cyclictest's results " + json.string() + ": " + std::to_string(binned) +
                               " in the histogram, more than its " + std::to_string(b.wakeups) + " cycles");
    }
    b.wake.add_bin(Hist::kBins, b.wakeups - binned);  // the overflows: 5 ms and beyond
    b.wake.add_extremes(thread.at("min").get<std::uint64_t>() * 1000, thread.at("max").get<std::uint64_t>() * 1000);
    if (const int cpu = thread.at("cpu").get<int>(); cpu != kFast.cpu) {
      throw std::runtime_error("cyclictest measured on CPU " + std::to_string(cpu) + ", not on our fast thread's " +
                               std::to_string(kFast.cpu) + " (" + json.string() + ")");
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("cannot read cyclictest's results " + json.string() + ": " + e.what());
  } catch (const std::logic_error& e) {  // std::stoul
    throw std::runtime_error("cannot read cyclictest's results " + json.string() + ": " + e.what());
  }
  return b;
}

// One block of cyclictest's; nothing when a stop request ended it.
std::optional<Block> run_peer_block(std::int64_t rate_hz, std::uint64_t loops, double seconds,
                                    const std::filesystem::path& work, StopFlag* stop) {
  const std::filesystem::path json = work / "cyclictest.json";
  const std::filesystem::path log = work / "cyclictest.log";
  std::filesystem::remove(json);
  ChildProcess peer = start_tool(peer_command(rate_hz, loops, json), log);
  const auto limit = std::chrono::milliseconds(static_cast<long>(seconds * 2000.0) + 30'000);
  const std::optional<ExitStatus> status = peer.wait_for(limit, stop);
  if (!status && stop != nullptr && stop->requested()) {
    (void)peer.stop(SIGINT, std::chrono::seconds(2));
    return std::nullopt;
  }
  if (!status) throw std::runtime_error("cyclictest did not finish within " + std::to_string(limit.count()) + " ms");
  if (!status->ok())
    throw std::runtime_error("cyclictest exited with status " + std::to_string(status->code) + ":" + log_tail(log));
  Block b = read_peer_results(json);
  b.ticks = loops;
  // A wake-up at least one period late missed its deadline: one period and more, in whole us.
  b.misses = b.wake.at_least(static_cast<std::uint64_t>(period_ns_of(rate_hz)));
  return b;
}

// ---------------------------------------------------------------- the run

Machine probe_machine() {
  Machine m;
  utsname u{};
  if (uname(&u) == 0) {
    m.kernel_release = u.release;
    m.kernel_version = u.version;
  }
  std::ifstream rt_file("/sys/kernel/realtime");
  if (rt_file) std::getline(rt_file, m.realtime);
  if (rt_file && m.realtime.empty()) m.realtime = "(empty)";
  m.cpus = sysconf(_SC_NPROCESSORS_ONLN);
  return m;
}

void print_block(const Block& b, std::size_t total, const Condition& c, std::ostream& out) {
  out << "block " << std::setw(3) << b.index + 1 << "/" << total << "  " << std::setw(6) << rate_text(c.rate_hz) << " "
      << std::setw(6) << name_of(kLoadNames, c.load) << "  " << std::setw(10) << program_name(b.program) << " "
      << std::setw(8) << b.wakeups << " wake-ups  p99 " << std::setw(7) << us(b.wake.quantile_ns(0.99)) << "  p99.9 "
      << std::setw(7) << us(b.wake.quantile_ns(0.999)) << "  max " << std::setw(8) << us(b.wake.max_ns())
      << " us  misses " << b.misses;
  if (b.skipped_ticks > 0) out << ", " << b.skipped_ticks << " ticks skipped after them";
  if (b.program == Program::kOurs && b.stop != "done") out << "  (the axis ended: " << b.stop << ")";
  out << "\n";
  if (c.rate_hz == 10'000 && b.ticks < kBlockWakeupsAt10kHz) {
    out << "      (fewer than " << kBlockWakeupsAt10kHz
        << " periods: the comparison asks for at least that many per 10 kHz block, --block-seconds 10)\n";
  }
  out << std::flush;
}

void merge(Condition& c, Block b) {
  if (b.program == Program::kOurs) {
    c.ours_wake.merge(b.wake);
    c.ours_compute.merge(b.compute);
    c.ours_misses += b.misses;
    c.ours_dds_added.merge(b.dds_added);
  } else {
    c.cyclictest_wake.merge(b.wake);
    c.cyclictest_misses += b.misses;
  }
  c.blocks.push_back(std::move(b));
}

struct RunState {
  const Options& options;
  Result& result;
  const WorkDir& work;
  Clock::time_point start;
  std::size_t next = 0;
  std::size_t total = 0;
};

// A condition's pairs: ours, then cyclictest's, `pairs` times. False when a stop request ended it.
bool run_condition(RunState& s, Condition& c, std::ostream& progress) {
  const double seconds = c.block_seconds;
  const std::uint64_t ticks = ticks_of(c.rate_hz, seconds);
  std::optional<LoadGenerator> load;
  if (c.load == Load::kLoaded) load.emplace(s.work.path(), 2.0 * seconds * s.result.pairs);
  for (int pair = 0; pair < s.result.pairs; ++pair) {
    for (const Program p : {Program::kOurs, Program::kCyclictest}) {
      const double started_s = std::chrono::duration<double>(Clock::now() - s.start).count();
      std::optional<Block> b;
      if (p == Program::kCyclictest) {
        b = run_peer_block(c.rate_hz, ticks, seconds, s.work.path(), s.options.stop);
      } else if (s.options.dds) {
        b = run_our_block_over_dds(s.options, c.rate_hz, ticks, seconds, s.next, s.work.path(),
                                   s.result.realtime_applied);
      } else {
        b = run_our_block(c.rate_hz, ticks, s.options.stop, s.result.realtime_applied);
      }
      if (!b) return false;
      if (load) load->check_running();
      b->index = s.next++;
      b->started_s = started_s;
      print_block(*b, s.total, c, progress);
      merge(c, std::move(*b));
    }
  }
  return true;
}

// ---------------------------------------------------------------- the report

nlohmann::ordered_json summary_json(const Histogram& h) {
  return {{"min_us", us(h.min_ns())},          {"p50_us", us(h.quantile_ns(0.5))},
          {"p99_us", us(h.quantile_ns(0.99))}, {"p999_us", us(h.quantile_ns(0.999))},
          {"max_us", us(h.max_ns())},          {"count", h.count()}};
}

// The non-empty bins, [[bin_us, count], ...]; the last one (5 ms and beyond) apart.
nlohmann::ordered_json histogram_json(const Histogram& h) {
  nlohmann::ordered_json bins = nlohmann::ordered_json::array();
  for (std::size_t b = 0; b < Hist::kBins; ++b) {
    if (h.bins()[b] > 0) bins.push_back({b, h.bins()[b]});
  }
  return {{"bins", std::move(bins)}, {"overflow", h.bins()[Hist::kBins]}};
}

nlohmann::ordered_json block_json(const Block& b) {
  nlohmann::ordered_json j = {{"index", b.index},
                              {"program", program_name(b.program)},
                              {"started_s", b.started_s},
                              {"ticks", b.ticks},
                              {"wakeups", b.wakeups},
                              {"p99_us", us(b.wake.quantile_ns(0.99))},
                              {"p999_us", us(b.wake.quantile_ns(0.999))},
                              {"max_us", us(b.wake.max_ns())},
                              {"misses", b.misses}};
  if (b.program == Program::kOurs) {
    j["compute_p99_us"] = us(b.compute.quantile_ns(0.99));
    j["skipped_ticks"] = b.skipped_ticks;
    j["snapshots_applied"] = b.snapshots_applied;
    j["late_snapshots"] = b.late_snapshots;
    j["ring_overflows"] = b.ring_overflows;
    j["records"] = b.records;
    j["tracking_rms_mm"] = 1000.0 * b.tracking_rms_m;
    j["stop"] = b.stop;
    j["sensor_misses"] = b.sensor_misses;
    j["start_shift_periods"] = b.start_shift_periods;
    if (b.dds_states > 0 || b.dds_commands > 0) {
      j["dds"] = {{"states", b.dds_states},
                  {"commands", b.dds_commands},
                  {"added_latency_p99_us", us(b.dds_added.quantile_ns(0.99))}};
    }
  }
  return j;
}

nlohmann::ordered_json condition_json(const Condition& c, bool dds) {
  nlohmann::ordered_json blocks = nlohmann::ordered_json::array();
  for (const Block& b : c.blocks) blocks.push_back(block_json(b));
  nlohmann::ordered_json ours = {{"wake", summary_json(c.ours_wake)},
                                 {"compute", summary_json(c.ours_compute)},
                                 {"misses", c.ours_misses},
                                 {"misses_per_million", per_million(c.ours_misses, c.ours_wake.count())}};
  if (dds) ours["dds_added_latency"] = summary_json(c.ours_dds_added);
  return {{"rate_hz", c.rate_hz},
          {"block_seconds", c.block_seconds},
          {"period_us", us(static_cast<std::uint64_t>(period_ns_of(c.rate_hz)))},
          {"load", name_of(kLoadNames, c.load)},
          {"ours", std::move(ours)},
          {"cyclictest",
           {{"wake", summary_json(c.cyclictest_wake)},
            {"misses", c.cyclictest_misses},
            {"misses_per_million", per_million(c.cyclictest_misses, c.cyclictest_wake.count())}}},
          {"ratios",
           {{"p99", ratio(c.ours_wake.quantile_ns(0.99), c.cyclictest_wake.quantile_ns(0.99))},
            {"p999", ratio(c.ours_wake.quantile_ns(0.999), c.cyclictest_wake.quantile_ns(0.999))}}},
          {"blocks", std::move(blocks)},
          {"histograms",
           {{"bin_us", us(Hist::kBinNs)},
            {"ours_wake", histogram_json(c.ours_wake)},
            {"cyclictest_wake", histogram_json(c.cyclictest_wake)}}}};
}

void print_row(const char* what, const Histogram& h, std::ostream& out) {
  out << "  " << std::left << std::setw(20) << what << std::right;
  for (const std::uint64_t ns : {h.min_ns(), h.quantile_ns(0.5), h.quantile_ns(0.99), h.quantile_ns(0.999), h.max_ns()})
    out << std::setw(10) << us(ns);
  out << std::setw(10) << h.count();
}

void print_condition(const Condition& c, const Result& r, std::ostream& out) {
  out << "\n"
      << rate_text(c.rate_hz) << " (period " << us(static_cast<std::uint64_t>(period_ns_of(c.rate_hz))) << " us), "
      << name_of(kLoadNames, c.load) << ": " << r.pairs << (r.pairs == 1 ? " pair" : " pairs") << " of "
      << seconds_text(c.block_seconds) << " s blocks\n";
  out << "  " << std::left << std::setw(20) << "[us]" << std::right;
  for (const char* h : {"min", "p50", "p99", "p99.9", "max", "count"}) out << std::setw(10) << h;
  out << "   misses\n";
  print_row("ours wake-up", c.ours_wake, out);
  out << "   " << c.ours_misses << " (" << per_million(c.ours_misses, c.ours_wake.count()) << " ppm)\n";
  print_row("cyclictest wake-up", c.cyclictest_wake, out);
  out << "   " << c.cyclictest_misses << " (" << per_million(c.cyclictest_misses, c.cyclictest_wake.count())
      << " ppm)\n";
  print_row("ours compute", c.ours_compute, out);
  if (r.dds) {
    out << "\n";
    print_row("ours DDS added", c.ours_dds_added, out);
  }
  out << "\n  " << std::left << std::setw(40) << "ratio ours/cyclictest" << std::right << std::setprecision(2)
      << std::setw(10) << ratio(c.ours_wake.quantile_ns(0.99), c.cyclictest_wake.quantile_ns(0.99)) << std::setw(10)
      << ratio(c.ours_wake.quantile_ns(0.999), c.cyclictest_wake.quantile_ns(0.999)) << std::setprecision(1) << "\n";
  for (const Program p : {Program::kOurs, Program::kCyclictest}) {
    out << "  p99 per block, " << std::left << std::setw(11) << program_name(p) << std::right;
    for (const Block& b : c.blocks) {
      if (b.program == p) out << " " << us(b.wake.quantile_ns(0.99));
    }
    out << "\n";
  }
}

constexpr const char* kHowToRead =
    "\nHow to read it:\n"
    "- The ratios are our loop's wake-up latency over cyclictest's, in the same run, with the same period,\n"
    "  priority (SCHED_FIFO 80) and CPU (1), in interleaved blocks so that the machine's noise falls on both.\n"
    "  Near 1: our loop adds nothing to what the kernel and the machine give any SCHED_FIFO thread. Well above\n"
    "  1: something of ours (the tick, the learner or telemetry on CPU 0, memory) delays the wake-up.\n"
    "- On a VM or a kernel without PREEMPT_RT, the absolute figures have millisecond tails that are the host's\n"
    "  and the kernel's, not the loop's: read the ratios. On a PREEMPT_RT machine set up as docs/deploy.md says,\n"
    "  read the absolute figures against the period as well.\n"
    "- Misses, per million wake-ups: ours are ticks that ended after the next deadline (wake-up latency plus\n"
    "  compute beyond one period); cyclictest's, wake-ups at least one period late (it computes nothing).\n"
    "  The target is none at 1 kHz quiet.\n"
    "- The per-block p99s show the spread: one bad block among close ones is the machine; ours above\n"
    "  cyclictest's block after block is ours.\n"
    "- Run `ehlc doctor` first: it says what of the machine (isolation, governor, IRQs, throttling) stands in\n"
    "  the way.\n";

// "1.07", "0", "12.5": a figure's value, without trailing zeros of an integer.
std::string figure_value(double v, int decimals) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(v == std::floor(v) ? 0 : decimals) << v;
  return s.str();
}

}  // namespace

// ---------------------------------------------------------------- Histogram

Histogram::Histogram() : bins_(Hist::kBins + 1, 0) {}

void Histogram::add(const rt::LatencyHistogram& h) {
  const std::span<const std::uint64_t> b = h.bins();
  for (std::size_t i = 0; i < bins_.size() && i < b.size(); ++i) bins_[i] += b[i];
  count_ += h.count();
  if (h.count() > 0) add_extremes(h.min_ns(), h.max_ns());
}

void Histogram::add_bin(std::size_t bin, std::uint64_t count) {
  bins_[std::min(bin, Hist::kBins)] += count;
  count_ += count;
}

void Histogram::add_extremes(std::uint64_t min_ns, std::uint64_t max_ns) {
  min_ns_ = std::min(min_ns_, min_ns);
  max_ns_ = std::max(max_ns_, max_ns);
}

void Histogram::merge(const Histogram& other) {
  for (std::size_t i = 0; i < bins_.size(); ++i) bins_[i] += other.bins_[i];
  count_ += other.count_;
  if (other.count_ > 0) add_extremes(other.min_ns_, other.max_ns_);
}

std::uint64_t Histogram::quantile_ns(double q) const noexcept {
  if (count_ == 0) return 0;
  const auto target = static_cast<std::uint64_t>(q * static_cast<double>(count_ - 1)) + 1;
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < Hist::kBins; ++b) {
    seen += bins_[b];
    if (seen >= target) return (b + 1) * Hist::kBinNs;
  }
  return max_ns_;
}

std::uint64_t Histogram::at_least(std::uint64_t ns) const noexcept {
  std::uint64_t n = 0;
  for (std::size_t b = std::min<std::size_t>(ns / Hist::kBinNs, Hist::kBins); b <= Hist::kBins; ++b) n += bins_[b];
  return n;
}

// ---------------------------------------------------------------- the options

void validate(const Options& o) {
  if (o.rates_hz.empty()) throw ConfigError("--rates: no rate");
  if (o.loads.empty()) throw ConfigError("--loads: no load");
  std::set<std::int64_t> rates;
  for (const std::int64_t r : o.rates_hz) {
    if (r < 200 || r > 100'000 || 1'000'000 % r != 0) {
      throw ConfigError("--rates: " + std::to_string(r) +
                        " Hz: the period must be a whole number of microseconds (cyclictest's -i) between 10 us "
                        "and the histograms' 5 ms (200 Hz to 100 kHz, e.g. 1000 or 10000)");
    }
    if (!rates.insert(r).second) throw ConfigError("--rates: " + std::to_string(r) + " Hz is given twice");
  }
  std::set<Load> loads;
  for (const Load l : o.loads) {
    if (!loads.insert(l).second)
      throw ConfigError(std::string("--loads: ") + name_of(kLoadNames, l) + " is given twice");
  }
  if (o.block_seconds.size() != 1 && o.block_seconds.size() != o.rates_hz.size()) {
    throw ConfigError("--block-seconds: " + std::to_string(o.block_seconds.size()) + " lengths for " +
                      std::to_string(o.rates_hz.size()) + " rates (one for all, or one per rate)");
  }
  for (const double b : o.block_seconds) {
    if (!(b >= 1.0)) throw ConfigError("--block-seconds must be at least 1");
  }
  if (o.pairs < 0) throw ConfigError("--pairs must be at least 1");
  if (o.pairs == 0 && !(o.minutes > 0.0)) throw ConfigError("--minutes must be more than 0");
  if (o.domain < 0 || o.domain > 232) {
    throw ConfigError("--domain " + std::to_string(o.domain) + ": a DDS domain id is 0 to 232");
  }
  if (o.dds && o.ehlc_program.empty()) throw ConfigError("--dds: the ehlc program (for ehlc plant-node) is not known");
}

double block_seconds_at(const Options& o, std::size_t rate_index) {
  return o.block_seconds.size() == 1 ? o.block_seconds.front() : o.block_seconds.at(rate_index);
}

namespace {
// The seconds one pair of every condition takes.
double seconds_per_round(const Options& o) {
  double s = 0.0;
  for (std::size_t i = 0; i < o.rates_hz.size(); ++i) s += 2.0 * block_seconds_at(o, i);
  return s * static_cast<double>(o.loads.size());
}
}  // namespace

int pairs_per_condition(const Options& o) {
  if (o.pairs > 0) return o.pairs;
  const double pairs = std::floor(o.minutes * 60.0 / seconds_per_round(o));
  return pairs < 1.0 ? 1 : static_cast<int>(std::min(pairs, 1e6));
}

// ---------------------------------------------------------------- the run

Result run(const Options& o, std::ostream& progress) {
  validate(o);
  Result result;
  result.dds = o.dds;
  result.machine = probe_machine();
  result.pairs = pairs_per_condition(o);
  const WorkDir work;
  RunState s{o,    result,
             work, Clock::now(),
             0,    o.rates_hz.size() * o.loads.size() * 2 * static_cast<std::size_t>(result.pairs)};
  progress << std::fixed << std::setprecision(1);
  for (std::size_t i = 0; i < o.rates_hz.size(); ++i) {
    for (const Load load : o.loads) {
      Condition& c = result.conditions.emplace_back();
      c.rate_hz = o.rates_hz[i];
      c.block_seconds = block_seconds_at(o, i);
      c.load = load;
      if (!run_condition(s, c, progress)) {
        result.stopped = true;
        result.stop_reason = o.stop != nullptr && o.stop->why() != nullptr ? o.stop->why() : "a stop request";
        return result;
      }
    }
  }
  return result;
}

nlohmann::ordered_json to_json(const Result& r) {
  nlohmann::ordered_json conditions = nlohmann::ordered_json::array();
  for (const Condition& c : r.conditions) conditions.push_back(condition_json(c, r.dds));
  std::vector<std::int64_t> rates;
  std::vector<std::string> loads;
  for (const Condition& c : r.conditions) {
    if (std::find(rates.begin(), rates.end(), c.rate_hz) == rates.end()) rates.push_back(c.rate_hz);
    const std::string load = name_of(kLoadNames, c.load);
    if (std::find(loads.begin(), loads.end(), load) == loads.end()) loads.push_back(load);
  }
  return {{"benchmark", "ehlc bench latency: the real loop beside cyclictest, in interleaved blocks"},
          {"machine",
           {{"kernel_release", r.machine.kernel_release},
            {"kernel_version", r.machine.kernel_version},
            {"sys_kernel_realtime",
             r.machine.realtime.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(r.machine.realtime)},
            {"cpus", r.machine.cpus}}},
          {"settings",
           {{"priority", kFast.priority},
            {"cpu", kFast.cpu},
            {"other_cpu", kSlowCpu},
            {"rates_hz", rates},
            {"loads", loads},
            {"load", load_text()},
            {"pairs", r.pairs},
            {"order", "per rate, per load: ours, cyclictest, repeated pairs times"},
            {"quantiles", "upper edge of the 1 us bin that holds them; min and max as measured"},
            {"misses",
             "ours: ticks that ended after the next deadline (overruns); cyclictest: wake-ups at least one "
             "period late"},
            {"overruns_trip", "off: overruns in a row do not stop our axis, each is counted as a miss"},
            {"dds", r.dds ? nlohmann::ordered_json(dds_text()) : nlohmann::ordered_json()},
            {"realtime_applied", r.realtime_applied}}},
          {"conditions", std::move(conditions)}};
}

void print_report(const Result& r, std::ostream& out) {
  const auto flags = out.flags();
  out << std::fixed << std::setprecision(1);
  out << "\nmachine     " << r.machine.kernel_release << " (" << r.machine.kernel_version << "), " << r.machine.cpus
      << " CPUs, "
      << (r.machine.realtime.empty() ? "no /sys/kernel/realtime" : "/sys/kernel/realtime " + r.machine.realtime)
      << "\n";
  for (const Condition& c : r.conditions) print_condition(c, r, out);
  out << kHowToRead;
  out.flags(flags);
}

std::vector<std::string> figure_lines(const Result& r) {
  std::vector<std::string> lines;
  for (const Condition& c : r.conditions) {
    const std::string tag = rate_tag(c.rate_hz) + "_" + name_of(kLoadNames, c.load) + (r.dds ? "_dds" : "");
    const double p99 = ratio(c.ours_wake.quantile_ns(0.99), c.cyclictest_wake.quantile_ns(0.99));
    const double p999 = ratio(c.ours_wake.quantile_ns(0.999), c.cyclictest_wake.quantile_ns(0.999));
    std::ostringstream s;
    s << std::fixed << std::setprecision(2);
    s << "figure loop_p99_over_cyclictest_" << tag << " " << p99 << " x";
    lines.push_back(s.str());
    s.str("");
    s << "figure loop_p999_over_cyclictest_" << tag << " " << p999 << " x";
    lines.push_back(s.str());
    lines.push_back("figure loop_misses_per_million_" + tag + " " +
                    figure_value(per_million(c.ours_misses, c.ours_wake.count()), 1) + " ppm");
  }
  return lines;
}

// ---------------------------------------------------------------- the command

namespace {

// Refused before anything runs: a tool missing, fewer than two CPUs, an --out that is a file,
// no figure script.
void check_prerequisites(const Options& o) {
  std::string missing;
  if (find_on_path(kPeerProgram).empty()) missing += " cyclictest (Debian's rt-tests: the peer)";
  const bool loaded = std::find(o.loads.begin(), o.loads.end(), Load::kLoaded) != o.loads.end();
  if (loaded && find_on_path(kLoadProgram).empty()) {
    missing += std::string(missing.empty() ? " " : ", ") + "stress-ng (the load)";
  }
  if (o.dds) {
    for (const char* tool : {kChrt, kTaskset}) {
      if (find_on_path(tool).empty()) {
        missing += std::string(missing.empty() ? " " : ", ") + tool + " (util-linux: the plant node's placement)";
      }
    }
    if (access(o.ehlc_program.c_str(), X_OK) != 0) {
      throw std::runtime_error("--dds: cannot run " + o.ehlc_program.string() + " (the plant node)");
    }
  }
  if (!missing.empty()) {
    throw std::runtime_error("not found on PATH:" + missing +
                             "; the latency benchmark runs them beside our loop (./setup.sh installs them)");
  }
  if (sysconf(_SC_NPROCESSORS_ONLN) < 2) {
    throw std::runtime_error("the latency benchmark needs 2 CPUs (the fast thread alone on CPU 1), this machine has 1");
  }
  if (std::filesystem::exists(o.out_dir) && !std::filesystem::is_directory(o.out_dir)) {
    throw ConfigError("--out " + o.out_dir.string() + " exists and is not a directory");
  }
  const std::filesystem::path script = o.plot_dir / "latency_figure.py";
  if (!std::filesystem::is_regular_file(script)) {
    throw std::runtime_error("no figure script " + script.string() + " (EHLC_PLOT_DIR names the folder of io/plots)");
  }
}

// The process's real-time setup (rt/process_setup.h), first, before any thread exists, and our
// main thread (the blocks' bookkeeping, the waits for cyclictest) on CPU 0 beside the slow
// threads; printed as `ehlc control --rt` prints it. A refused setting throws: a latency
// benchmark without them measures nothing worth comparing.
rt::ProcessRealtimeResult setup_realtime(std::ostream& out) {
  rt::ProcessRealtimeResult r = rt::apply_realtime_to_process(rt::ProcessRealtimeConfig{});
  const rt::RealtimeReport pinned = rt::apply_realtime_to_this_thread(
      {.enabled = true, .fifo = false, .cpu = kSlowCpu, .prefault_stack_bytes = 0}, "main thread");
  r.report.applied.insert(r.report.applied.end(), pinned.applied.begin(), pinned.applied.end());
  r.report.not_applied.insert(r.report.not_applied.end(), pinned.not_applied.begin(), pinned.not_applied.end());
  print_realtime_report(r.report, out);
  refuse_unless_applied(r.report,
                        "the latency benchmark needs the real-time setup (as root; `ehlc doctor` says what else),");
  return r;
}

void describe_plan(const Options& o, int pairs, std::ostream& out) {
  const std::size_t conditions = o.rates_hz.size() * o.loads.size();
  const std::size_t blocks = conditions * 2 * static_cast<std::size_t>(pairs);
  out << "ehlc bench latency: our fast loop (the tick, the learner and telemetry; SCHED_FIFO " << kFast.priority
      << " on CPU " << kFast.cpu << ") beside cyclictest with the same period, priority and CPU, in interleaved "
      << "blocks (ours, cyclictest, ...)\n";
  if (o.dds) out << "dds         " << dds_text() << ", domain " << o.domain << "\n";
  out << "plan        " << conditions << (conditions == 1 ? " condition" : " conditions") << " (rates";
  for (const std::int64_t r : o.rates_hz) out << " " << rate_text(r);
  out << "; loads";
  for (const Load l : o.loads) out << " " << name_of(kLoadNames, l);
  out << "), " << pairs << (pairs == 1 ? " pair" : " pairs") << " of ";
  for (std::size_t i = 0; i < o.rates_hz.size(); ++i) {
    out << (i == 0 ? "" : ", ") << seconds_text(block_seconds_at(o, i)) << " s blocks at " << rate_text(o.rates_hz[i]);
  }
  out << " each";
  if (o.pairs == 0) out << " (" << seconds_text(o.minutes) << " minutes split evenly, at least one pair each)";
  out << ": " << blocks << " blocks, about " << std::setprecision(1) << seconds_per_round(o) * pairs / 60.0 << " min\n"
      << std::flush;
}

}  // namespace

int run_command(Options o, std::ostream& out) {
  validate(o);
  check_prerequisites(o);
  const auto flags = out.flags();
  const auto precision = out.precision();
  out << std::fixed;
  const rt::ProcessRealtimeResult process = setup_realtime(out);  // kept: it holds cpu_dma_latency
  OutputDir output(o.out_dir, "bench latency");                   // before measuring: one it cannot make
  static StopFlag stop;                                           // the signal thread's, for the process's life
  stop_on_signals(stop);
  o.stop = &stop;
  describe_plan(o, pairs_per_condition(o), out);
  Result r = run(o, out);
  if (r.stopped) {
    out << "stopped     on " << r.stop_reason << " before the last block: nothing written\n";
    return kExitStopped;
  }
  r.realtime_applied.insert(r.realtime_applied.begin(), process.report.applied.begin(), process.report.applied.end());
  const std::filesystem::path json = output.staging() / "latency.json";
  write_text_file_atomically(json, to_json(r).dump(2) + "\n");
  std::string plot_error;
  try {
    run_plot_script(o.plot_dir / "latency_figure.py", json);
  } catch (const std::runtime_error& e) {
    plot_error = e.what();
  }
  output.commit();  // the figures with the histograms, or without when they could not be drawn
  out << "\nwrote       " << (o.out_dir / "latency.json").string() << "\n";
  if (plot_error.empty()) {
    out << "wrote       " << (o.out_dir / "latency.png").string() << "\n";
  } else {
    out << "error       the histograms were not drawn: " << plot_error << "\n";
  }
  print_report(r, out);
  out << "\n";
  for (const std::string& line : figure_lines(r)) out << line << "\n";
  out << std::flush;
  out.flags(flags);
  out.precision(precision);
  return plot_error.empty() ? 0 : 1;
}

}  // namespace ehlc::io::latency_bench
