// The DDS round trip on loopback, for controller designs side by side against a real
// `ehlc plant-node --timing realtime` process, next to ddsperf's ping-pong in the same run, on
// the same loopback configuration (io/dds/loopback.xml) and a domain and discovery tag of the
// bench's own:
//
//   io_thread        ours at the fixed phase (`--tick phase`, io/nodes/controller_node.h): the
//                    fast thread on CPU 1 takes each state from PlantLink's ring, where Cyclone's
//                    receive thread (CPU 0) put it from a listener, and hands its command to the
//                    command thread beside it on CPU 1 (the link's command word) through a second
//                    ring; the real dds::Controller, tick 0 phased by it, each tick the phase
//                    offset after its state's expected arrival.
//   io_thread_on_arrival  the default (`--tick arrival`): the same, each tick started as soon as
//                    its state has been handed on, the phase offset its latest start.
//   io_thread_on_arrival_state_thread, _command_cpu0  the default with each of issue 30's second
//                    stop's changes taken back: the state handed on by the I/O state thread
//                    (woken by a waitset) and the command thread on CPU 0; the command thread
//                    on CPU 0 alone.
//   io_thread_on_arrival_shm  the default with both nodes on Cyclone's shared memory (iceoryx;
//                    the bench starts RouDi): not a configuration the nodes offer (docs/dds.md).
//   ..._under_load, _cyclone_raised, _plant_clock  the default beside a SCHED_FIFO 55 load on CPU
//                    0, with Cyclone's other threads at FIFO 70, against a plant clock 100 ppm
//                    fast and two hours ahead (io_thread_plant_clock: the fixed phase there).
//   fast_thread_dds  reference: the fast thread itself calls dds_take and dds_write (a PlantIo of
//                    this file) under rt::run in real time, tick 0 the phase offset after the
//                    third of three states each taken alone as it arrived (what queued before
//                    is dropped first).
//   waitset          reference: a loop on CPU 1 at the fast thread's priority blocks in
//                    dds_waitset_wait on the state reader and runs one tick per state sample.
//
// Every design runs the same control law and model, `ehlc control`'s default (indirect
// compensation, an empty 15^3 grid, the 50 mm 0.1 Hz sine), at 1 kHz against the embedded lab rig;
// the io_thread designs and fast_thread_dds learn on CPU 0 as rt::run does, waitset does not (the compute is
// microseconds either way). The round trip is the plant node's (--latency-out): state written
// -> the first command answering it delivered to the plant node (stamped by a listener on
// Cyclone's receive thread, where ddsperf's pong takes its sample; a command its loop took before
// the listener ran ends when it was taken), so one instrument measures all four; the plant's
// loop, woken by its waitset, takes each command after that (printed beside it, not in it). The
// controller's own added latency: io_thread, PumpStats::added_latency (the later of state taken
// and tick read -> the command handed to dds_write); fast_thread_dds, the tick's dds_take ->
// dds_write; waitset, the waitset's wake-up -> dds_write. Per tick on the fast (control)
// thread: heap calls and mutex locks (malloc/free and pthread_mutex_lock interposed by
// tests/support/alloc_guard.cpp, counted on that thread only) and voluntary and involuntary
// context switches (getrusage RUSAGE_THREAD), between its first and its last tick.
//
// ddsperf runs first while nothing else of ours runs, where the scheduler puts it (the
// issue's reference); then placed as the nodes are (ping on CPU 0, pong on CPU 1: each hop a
// wake-up across CPUs, as the state's and the command's are); then once more, on the next
// domain id, while the io_thread design runs again. ddsperf prints percentiles per second only; the run's
// are those of the mixture of its per-second distributions, each interpolated linearly between
// the printed min, 50 %, 90 %, 99 % and max (the max is exact).
//
// The io_thread designs also report the controller's DDS I/O threads' own CPU and wake-ups
// (getrusage RUSAGE_THREAD at each thread's start and end, io/dds/io_pump.h).
//
// Usage: ehlc_bench_dds [--seconds S] [--domain D] [--ehlc PATH] [--keep] [--only DESIGN,...]
//                       [--ddsperf-seconds S]
//   S: seconds of each measurement (default 10, at most 900); D: our domain id (default 90,
//   ddsperf on D + 1); PATH: the ehlc program (default: the one built with this bench); --keep:
//   leave the plant nodes' and ddsperf's output in the temporary folder; --only: ddsperf alone
//   and these designs, by the names printed (the others are not run: their figures are missing);
//   --ddsperf-seconds: ddsperf alone's measurement, if not S (a long run of a few designs).
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "alloc_guard.h"
#include "ehlc/control/compensation.h"
#include "ehlc/control/reference.h"
#include "ehlc/io/base/process.h"
#include "ehlc/io/dds/transport.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/detail/fast_tick.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/record.h"

namespace {

using namespace ehlc;
namespace dds = io::dds;

constexpr std::uint16_t kAxis = 1;
constexpr std::int64_t kPeriodNs = 1'000'000;
constexpr double kTargetAddedUs = 20.0;      // the controller's added latency, p99 (issue 30; issue 14 asked 50)
constexpr double kTargetSlackUs = 50.0;      // round trip p99 over ddsperf's p99 plus the phase offset
constexpr double kTargetArrivalUs = 50.0;    // the tick on arrival's round trip p50 over ddsperf's p50
constexpr double kTargetIoCpuPct = 5.0;      // the I/O threads' CPU, % of one core
constexpr double kTargetLoadedGapMs = 20.0;  // the plant's longest wait for a command under the load

struct Options {
  double seconds = 10.0;
  int domain = 90;
  std::string ehlc = EHLC_PROGRAM;
  bool keep = false;
  std::vector<std::string> only;  ///< --only: these designs, not all (empty: all)
  double ddsperf_seconds = 0;     ///< --ddsperf-seconds: ddsperf alone's (0: `seconds`)
  std::filesystem::path dir;      // the temporary folder of the peers' output
};

/// Quantiles in us; ok false when nothing was measured.
struct Quantiles {
  double p50 = -1, p99 = -1, p999 = -1, max = -1;
  std::uint64_t count = 0;
  bool ok = false;
};

Quantiles of(const rt::LatencyHistogram& h) {
  if (h.count() == 0) return {};
  const auto us = [](std::uint64_t ns) { return static_cast<double>(ns) / 1e3; };
  return {us(h.quantile_ns(0.5)), us(h.quantile_ns(0.99)), us(h.quantile_ns(0.999)), us(h.max_ns()), h.count(), true};
}

std::string text(const Quantiles& q) {
  if (!q.ok) return "(not measured)";
  char b[160];
  std::snprintf(b, sizeof b, "p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f us (%llu)", q.p50, q.p99, q.p999, q.max,
                static_cast<unsigned long long>(q.count));
  return b;
}

// ---- child processes

/// A process of ours (a plant node, ddsperf) with its output in `log` and `env` added to our
/// environment; killed and reaped however the bench ends, if it has not ended by itself.
io::ChildProcess start_child(std::vector<std::string> argv, std::vector<std::string> env,
                             const std::filesystem::path& log) {
  io::ChildOptions c;
  c.argv = std::move(argv);
  c.environment = std::move(env);
  c.log = log;
  return io::ChildProcess(std::move(c));
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// ---- ddsperf

/// One of ddsperf's per-second round-trip lines, in us, as round trips. ddsperf's ping prints
/// half of each round trip, a one-way estimate: its pong listener records `(tnow -
/// source_timestamp) / 2`, the ping's write instant to the pong's take back at the ping
/// (src/tools/ddsperf/ddsperf.c, 0.10.2). Every printed figure is doubled here; doubling is
/// exact for the interpolated quantiles too (a scale, no shift).
struct Second {
  double min = 0, p50 = 0, p90 = 0, p99 = 0, max = 0;
  double count = 0;
};

struct Ddsperf {
  std::vector<Second> seconds;
  Quantiles rtt;
  double median_second_p99 = -1;
  double worst_second_p99 = -1;
  unsigned long timeouts = 0;  ///< pings ddsperf gave up waiting for
  std::string note;            ///< why it did not measure, if it did not
};

// The CDF of one second's distribution, linear between its printed quantiles.
double cdf(const Second& s, double x) {
  const std::array<std::array<double, 2>, 5> knots = {
      {{s.min, 0.0}, {s.p50, 0.5}, {s.p90, 0.9}, {s.p99, 0.99}, {s.max, 1.0}}};
  if (x < s.min) return 0.0;
  for (std::size_t i = 1; i < knots.size(); ++i) {
    const auto& [x1, f1] = knots[i];
    if (x < x1) {
      const auto& [x0, f0] = knots[i - 1];
      return x1 > x0 ? f0 + (f1 - f0) * (x - x0) / (x1 - x0) : f1;
    }
  }
  return 1.0;
}

// The q-quantile of the mixture of the seconds' distributions, weighted by their counts.
double pooled_quantile(const std::vector<Second>& seconds, double q) {
  double lo = seconds.front().min;
  double hi = seconds.front().max;
  double total = 0.0;
  for (const Second& s : seconds) {
    lo = std::min(lo, s.min);
    hi = std::max(hi, s.max);
    total += s.count;
  }
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    double f = 0.0;
    for (const Second& s : seconds) f += s.count * cdf(s, mid);
    (f / total < q ? lo : hi) = mid;
  }
  return hi;
}

Ddsperf parse_ddsperf(const std::string& out) {
  Ddsperf r;
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t mean = line.find(" mean ");
    if (mean != std::string::npos) {
      Second s;
      double mean_us = 0;
      if (std::sscanf(line.c_str() + mean, " mean %lfus min %lfus 50%% %lfus 90%% %lfus 99%% %lfus max %lfus cnt %lf",
                      &mean_us, &s.min, &s.p50, &s.p90, &s.p99, &s.max, &s.count) == 7 &&
          s.count > 0) {
        for (double* v : {&s.min, &s.p50, &s.p90, &s.p99, &s.max}) *v *= 2.0;
        r.seconds.push_back(s);
      }
    }
    const std::size_t timed_out = line.find("ping timed out (total ");
    if (timed_out != std::string::npos) r.timeouts = std::strtoul(line.c_str() + timed_out + 22, nullptr, 10);
  }
  if (r.seconds.empty()) {
    r.note = "no round-trip lines in ddsperf's output";
    return r;
  }
  double count = 0;
  double max = 0;
  std::vector<double> p99s;
  for (const Second& s : r.seconds) {
    count += s.count;
    max = std::max(max, s.max);
    p99s.push_back(s.p99);
  }
  std::sort(p99s.begin(), p99s.end());
  r.median_second_p99 = p99s[p99s.size() / 2];
  r.worst_second_p99 = p99s.back();
  r.rtt = {pooled_quantile(r.seconds, 0.5),   pooled_quantile(r.seconds, 0.99),
           pooled_quantile(r.seconds, 0.999), max,
           static_cast<std::uint64_t>(count), true};
  return r;
}

/// `ddsperf pong` and `ddsperf ping 1000Hz` for `seconds` on `domain`, on the loopback
/// configuration given explicitly (CYCLONEDDS_URI holds the compiled-in XML). Throws when
/// ddsperf does not start.
class DdsperfPair {
 public:
  /// `placed`: the ping on CPU 0 as the plant node, the pong on CPU 1 as the controller's fast
  /// thread, so that each hop crosses CPUs as the nodes' do; otherwise where the scheduler puts them.
  DdsperfPair(const Options& o, int domain, double seconds, const std::string& name, bool placed = false)
      : log_(o.dir / (name + "-ping.txt")),
        env_{std::string("CYCLONEDDS_URI=") + dds::loopback_configuration()},
        pong_(start_child(
            on_cpu(placed, "1", {"ddsperf", "-i", std::to_string(domain), "-D", seconds_text(seconds + 10), "pong"}),
            env_, o.dir / (name + "-pong.txt"))) {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the pong's participant up first
    ping_.emplace(start_child(
        on_cpu(placed, "0", {"ddsperf", "-i", std::to_string(domain), "-D", seconds_text(seconds), "ping", "1000Hz"}),
        env_, log_));
    seconds_ = seconds;
  }

  /// Waits for the ping to end and parses its output.
  Ddsperf finish() {
    const std::optional<io::ExitStatus> status =
        ping_->wait_for(std::chrono::milliseconds(std::llround(seconds_ * 1e3) + 15000));
    (void)pong_.stop(SIGTERM, std::chrono::seconds(1));
    Ddsperf r = parse_ddsperf(read_text(log_));
    if (!status) r.note = "ddsperf ping did not end";
    if (status && !status->ok()) r.note = "ddsperf ping exited with status " + std::to_string(status->code);
    return r;
  }

 private:
  static std::string seconds_text(double s) { return std::to_string(std::max(1L, std::lround(s))); }
  static std::vector<std::string> on_cpu(bool placed, const char* cpu, std::vector<std::string> argv) {
    if (placed) argv.insert(argv.begin(), {"taskset", "-c", cpu});
    return argv;
  }

  std::filesystem::path log_;
  std::vector<std::string> env_;
  io::ChildProcess pong_;
  std::optional<io::ChildProcess> ping_;
  double seconds_ = 0;
};

// ---- the fast thread's counts

struct ThreadCounts {
  std::uint64_t heap = 0, locks = 0, voluntary = 0, involuntary = 0;
};

ThreadCounts counts_now(const test::AllocationGuard& g) noexcept {
  rusage u{};
  (void)getrusage(RUSAGE_THREAD, &u);
  return {g.calls(), g.lock_calls(), static_cast<std::uint64_t>(u.ru_nvcsw), static_cast<std::uint64_t>(u.ru_nivcsw)};
}

/// The calling thread's guard, from its first tick on (CountingSetpoints starts it); empty
/// before. It ends with the thread: the fast thread is a new one in every run.
std::optional<test::AllocationGuard>& thread_guard() noexcept {
  thread_local std::optional<test::AllocationGuard> guard;
  return guard;
}

/// The run's setpoints, and on the thread that asks for them (the fast or control thread) its
/// counts from its first tick to its last (every 100th, and the run's last).
class CountingSetpoints final : public rt::SetpointSource {
 public:
  CountingSetpoints(const control::Reference& reference, std::uint64_t ticks) noexcept
      : inner_(reference, kPeriodNs), ticks_(ticks) {}

  control::Setpoint setpoint_from_rt(std::uint64_t tick) noexcept override {
    std::optional<test::AllocationGuard>& guard = thread_guard();
    if (!guard) {
      guard.emplace();
      first_ = counts_now(*guard);
      first_tick_ = tick;
    } else if (tick % 100 == 0 || tick + 1 == ticks_) {
      last_ = counts_now(*guard);
      last_tick_ = tick;
    }
    return inner_.setpoint_from_rt(tick);
  }

  /// Per tick, read once the thread is done.
  [[nodiscard]] double per_tick(std::uint64_t ThreadCounts::*field) const noexcept {
    if (last_tick_ <= first_tick_) return -1.0;
    return static_cast<double>(last_.*field - first_.*field) / static_cast<double>(last_tick_ - first_tick_);
  }

 private:
  io::ReferenceSetpoints inner_;
  std::uint64_t ticks_;
  ThreadCounts first_, last_;
  std::uint64_t first_tick_ = 0, last_tick_ = 0;
};

/// Heap calls and mutex locks inside each kind of DDS call a thread makes, from its first tick on.
struct DdsCalls {
  struct Call {
    std::uint64_t calls = 0, heap = 0, locks = 0;
  };
  Call take, write, wait;
  /// The commands' own sequence number, from 0 per run: the plant takes only commands above the
  /// last it took (the trust boundary's check), as from ControllerTransport.
  std::uint64_t next_command = 0;
};

/// `call()`, its heap calls and locks added to `into` once the thread's guard runs.
template <typename Call>
dds_return_t counted(DdsCalls::Call& into, Call call) noexcept {
  const std::optional<test::AllocationGuard>& g = thread_guard();
  if (!g) return call();
  const std::size_t heap = g->calls();
  const std::size_t locks = g->lock_calls();
  const dds_return_t r = call();
  ++into.calls;
  into.heap += g->calls() - heap;
  into.locks += g->lock_calls() - locks;
  return r;
}

// ---- the run every design makes

struct Setup {
  explicit Setup(const Options& o)
      : law(control::CompensationConfig{}),
        model(io::default_compensator()),
        rig(io::load_plant("")),
        ticks(static_cast<std::uint64_t>(std::llround(o.seconds * 1e9 / static_cast<double>(kPeriodNs)))) {
    law.check(model);
  }

  /// What the plant node, without a scenario, serves: our description with its plant's.
  [[nodiscard]] dds::RunInfo info(std::uint32_t index, const std::string& name) const {
    dds::RunInfo d;
    d.run_index = index;
    d.run_count = index + 1;  // the plant node serves this one run and ends
    d.scenario_name = "bench_dds";
    d.run_name = name;
    d.parameter_hash = dds::parameter_hash(rig.params, rig.drift, rig.noise);
    d.seed = 1;
    d.period_ns = kPeriodNs;
    d.substep_s = rig.params.substep_s;
    d.ticks = ticks;
    d.initial_position_m = reference.at(0.0);
    d.timing = io::LinkTiming::kRealtime;
    return d;
  }

  [[nodiscard]] rt::RuntimeConfig runtime() const {
    rt::RuntimeConfig c;
    c.loop.mode = rt::Mode::kRealtime;
    c.loop.ticks = ticks;
    c.loop.period_ns = kPeriodNs;
    c.threads = rt::ThreadPlacement::two_core();
    return c;
  }

  control::CompensationLaw law;
  fuzzy::RuleBase model;
  control::Reference reference;
  io::PlantConfig rig;
  std::uint64_t ticks;
};

/// `ehlc plant-node --timing realtime --rt` without a scenario, for one run, its round trips to a
/// file; on CPU 0 as the soak places it (the drive's machine stood in for by the controller's
/// other CPU: with --rt but unpinned, or on CPU 1 beside the fast thread, its round trip p50 was
/// 128-133 us in six runs against 96-107 us in three here; at normal priority 67 us, and 50 ms under the synthetic
/// load).
io::ChildProcess start_plant(const Options& o, const Setup& s, const std::string& name,
                             const std::vector<std::string>& extra = {}, const std::vector<std::string>& env = {}) {
  char y0[32];
  std::snprintf(y0, sizeof y0, "%.17g", s.reference.at(0.0));
  std::vector<std::string> argv{"taskset",
                                "-c",
                                "0",
                                o.ehlc,
                                "plant-node",
                                "--timing",
                                "realtime",
                                "--domain",
                                std::to_string(o.domain),
                                "--period-us",
                                std::to_string(kPeriodNs / 1000),
                                "--initial-position-m",
                                y0,
                                "--latency-out",
                                (o.dir / (name + "-round-trip.json")).string(),
                                "--max-seconds",
                                std::to_string(std::lround(o.seconds + 40)),
                                "--peer-timeout",
                                "20",
                                "--rt"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  const std::filesystem::path log = o.dir / (name + "-plant.txt");
  io::ChildProcess plant = start_child(argv, env, log);
  // Its readers up before our writers write: over shared memory, Cyclone 0.10.2 gives a reader
  // that joins late nothing of a transient-local writer's history (the run description), and
  // the handshake waited forever (docs/dds.md). Over UDP it changes nothing but the start.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (read_text(log).find("waiting for a controller") == std::string::npos &&
         std::chrono::steady_clock::now() < until) {
    if (const std::optional<io::ExitStatus> st = plant.wait_for(std::chrono::milliseconds(0))) {
      throw std::runtime_error("the plant node exited with status " + std::to_string(st->code) + ": " + read_text(log));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return plant;
}

double json_number(const std::string& j, const char* key) {
  const std::size_t at = j.find(std::string("\"") + key + "\":");
  return at == std::string::npos ? -1.0 : std::strtod(j.c_str() + at + std::strlen(key) + 3, nullptr);
}

/// The plant node's round-trip histogram, once it has ended.
Quantiles read_round_trip(const Options& o, const std::string& name) {
  const std::string j = read_text(o.dir / (name + "-round-trip.json"));
  const double count = json_number(j, "count");
  if (count <= 0) return {};
  return {json_number(j, "p50_ns") / 1e3, json_number(j, "p99_ns") / 1e3,    json_number(j, "p999_ns") / 1e3,
          json_number(j, "max_ns") / 1e3, static_cast<std::uint64_t>(count), true};
}

/// The plant node's loop: each command's delivery (its listener's stamp) -> taken by the loop.
Quantiles read_loop_wake(const Options& o, const std::string& name) {
  const std::string j = read_text(o.dir / (name + "-round-trip.json"));
  const double count = json_number(j, "loop_wake_count");
  if (count <= 0) return {};
  return {json_number(j, "loop_wake_p50_ns") / 1e3, json_number(j, "loop_wake_p99_ns") / 1e3, -1,
          json_number(j, "loop_wake_max_ns") / 1e3, static_cast<std::uint64_t>(count),        true};
}

/// The plant node's longest wait between two commands it took, in ms (-1: not reported).
double plant_gap_ms(const Options& o, const std::string& name) {
  const std::string t = read_text(o.dir / (name + "-plant.txt"));
  const std::string key = "longest gaps between commands: ";
  const std::size_t at = t.find(key);
  return at == std::string::npos ? -1.0 : std::strtod(t.c_str() + at + key.size(), nullptr);
}

/// A synthetic real-time load on CPU 0, as a neighbour of the nodes' real-time threads there:
/// a SCHED_FIFO 55 thread busy 50 ms of every 125 (40 %), above the IRQ threads (50), below the
/// nodes' DDS paths (docs/deploy.md's plan).
class RealtimeLoad {
 public:
  static constexpr int kPriority = 55;
  static constexpr std::int64_t kBusyNs = 50'000'000;
  static constexpr std::int64_t kCycleNs = 125'000'000;
  RealtimeLoad() : thread_([this] { run(); }) {}
  RealtimeLoad(const RealtimeLoad&) = delete;
  RealtimeLoad& operator=(const RealtimeLoad&) = delete;
  ~RealtimeLoad() {
    done_.store(true, std::memory_order_relaxed);
    thread_.join();
  }
  [[nodiscard]] const rt::RealtimeReport& report() const noexcept { return report_; }

 private:
  void run() {
    report_ = rt::apply_realtime_to_this_thread(
        {.enabled = true, .fifo = true, .priority = kPriority, .cpu = 0, .lock_memory = false}, "synthetic load");
    std::int64_t cycle = rt::now_ns();
    while (!done_.load(std::memory_order_relaxed)) {
      while (rt::now_ns() < cycle + kBusyNs) {
      }
      cycle += kCycleNs;
      rt::sleep_until_ns(cycle);
    }
  }
  std::atomic<bool> done_{false};
  rt::RealtimeReport report_;
  std::thread thread_;
};

/// What one design measured.
struct Design {
  std::string name;
  std::string what;
  double phase_us = 0;  ///< the tick's offset after the state's expected arrival (0: triggered)
  Quantiles round_trip, added, compute;
  Quantiles loop_wake;  ///< the plant node's loop after each command's delivery (not in the round trip)
  double heap = -1, locks = -1, voluntary = -1, involuntary = -1;  ///< per tick
  std::uint64_t ticks = 0, sensor_misses = 0, overruns = 0, errors = 0;
  std::optional<DdsCalls> calls;  ///< the thread's own DDS calls (the reference designs)
  /// The controller's DDS I/O threads (io_thread designs): CPU in % of one core, wake-ups per
  /// second (voluntary context switches), both threads together; -1: not measured.
  double io_cpu_pct = -1, io_wakeups = -1;
  std::string io_split;                                       ///< each thread's
  double plant_gap_ms = -1;                                   ///< the plant node's longest wait between commands
  std::optional<test::LockWaits> command_waits, state_waits;  ///< the I/O threads' contended locks
  std::optional<test::LockWaits> receive_waits;  ///< Cyclone's unicast receive thread's, where the handoff is
  std::vector<std::string> notes;
  bool ok = false;
  bool skipped = false;  ///< not run (--only)
};

void take_counts(Design& d, const CountingSetpoints& sp) {
  d.heap = sp.per_tick(&ThreadCounts::heap);
  d.locks = sp.per_tick(&ThreadCounts::locks);
  d.voluntary = sp.per_tick(&ThreadCounts::voluntary);
  d.involuntary = sp.per_tick(&ThreadCounts::involuntary);
}

/// The plant node ends its run on the controller's stop event; then its round trips are written.
void finish_plant(const Options& o, io::ChildProcess& plant, Design& d) {
  std::optional<io::ExitStatus> status = plant.wait_for(std::chrono::seconds(10));
  if (!status) {
    d.notes.push_back("the plant node did not end within 10 s of the run: stopped with SIGTERM");
    status = plant.stop(SIGTERM, std::chrono::seconds(5));
  }
  if (status && !status->ok()) d.notes.push_back("the plant node exited with status " + std::to_string(status->code));
  d.round_trip = read_round_trip(o, d.name);
  d.loop_wake = read_loop_wake(o, d.name);
  d.plant_gap_ms = plant_gap_ms(o, d.name);
  d.ok = d.round_trip.ok;
  if (!d.ok)
    d.notes.push_back("no round trips from the plant node (see " + (o.dir / (d.name + "-plant.txt")).string() + ")");
}

// ---- (a) the default: the real controller

/// Every thread of this process that Cyclone started and left at normal priority (all but ours,
/// named ehlc-*, and the main thread) at SCHED_FIFO `priority`: to see whether the I/O threads'
/// waits on Cyclone's mutexes shrink when no holder of them can be preempted by them. Returns
/// the names raised.
std::string raise_cyclone_threads(int priority) {
  std::string raised;
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    std::string name = read_text(task.path() / "comm");
    while (!name.empty() && name.back() == '\n') name.pop_back();
    const auto tid = static_cast<pid_t>(std::stol(task.path().filename().string()));
    if (tid == getpid() || name.rfind("ehlc", 0) == 0 || name.rfind("recv", 0) == 0) continue;
    if (sched_getscheduler(tid) != SCHED_OTHER) continue;
    const sched_param p{.sched_priority = priority};
    if (sched_setscheduler(tid, SCHED_FIFO, &p) == 0) raised += (raised.empty() ? "" : ", ") + name;
  }
  return raised;
}

/// The I/O threads' contended waits on mutexes (test::LockWaitProbe), in us.
std::string lock_waits_text(const test::LockWaits& w) {
  char b[120];
  std::snprintf(b, sizeof b, "%zu waits, %.1f us in all, longest %.1f us", w.count,
                static_cast<double>(w.total_ns) / 1e3, static_cast<double>(w.max_ns) / 1e3);
  return b;
}

/// How an io_thread design differs from the product's default.
struct Variant {
  bool on_arrival = false;
  int raise_cyclone = 0;                    ///< Cyclone's other threads at this FIFO priority (0: left)
  std::vector<std::string> plant_args;      ///< added to the plant node's
  std::vector<std::string> plant_env;       ///< added to the plant node's environment
  int command_cpu = -1;                     ///< the I/O command thread on this CPU (-1: the product's, 1)
  std::optional<io::StateHandoff> handoff;  ///< empty: the product's
  std::string what;                         ///< empty: the tick design's own description
};

Variant on_arrival_variant() {
  Variant v;
  v.on_arrival = true;
  return v;
}

/// `base` changed by `change`.
template <typename Change>
Variant with(Variant base, Change change) {
  change(base);
  return base;
}

Design run_io_thread(const Options& o, const Setup& s, std::uint32_t index, const std::string& name,
                     const Variant& v = {}) {
  Design d;
  d.name = name;
  d.what =
      !v.what.empty() ? v.what
      : v.on_arrival
          ? "as io_thread, each tick on its state's arrival, the phase offset its latest start (the default)"
          : "Cyclone's receive thread (CPU 0) -> PlantLink's rings -> fast thread (CPU 1) -> command thread (CPU 1), "
            "the real dds::Controller, the tick at the fixed phase";
  dds::NodeOptions no;
  no.domain = static_cast<dds_domainid_t>(o.domain);
  no.axis = kAxis;
  no.timing = io::LinkTiming::kRealtime;
  no.tick = v.on_arrival ? io::TickStart::kArrival : io::TickStart::kPhase;
  if (v.handoff) no.state_handoff = *v.handoff;
  if (v.command_cpu >= 0) no.io_thread.cpu = v.command_cpu;
  d.phase_us = static_cast<double>(no.phase_offset_ns) / 1e3;
  io::ChildProcess plant = start_plant(o, s, name, v.plant_args, v.plant_env);
  if (!v.plant_args.empty()) {
    std::string args;
    for (const std::string& a : v.plant_args) args += " " + a;
    d.notes.push_back("the plant node with" + args);
  }
  const int raise_cyclone = v.raise_cyclone;
  const bool on_arrival = v.on_arrival;
  io::StopFlag stop;
  dds::Controller controller(no, stop);
  if (raise_cyclone > 0) {
    d.notes.push_back("Cyclone's other threads at SCHED_FIFO " + std::to_string(raise_cyclone) + ": " +
                      raise_cyclone_threads(raise_cyclone));
  }
  CountingSetpoints setpoints(s.reference, s.ticks);
  std::ostringstream out;
  test::LockWaitProbe::watch(0, "ehlc-io");
  test::LockWaitProbe::watch(1, "ehlc-io-state");
  test::LockWaitProbe::watch(2, "recvUC");
  const io::CompensationResult r = controller.run(s.info(index, name), s.law, s.model, s.runtime(), setpoints, {}, out);
  test::LockWaitProbe::stop();
  d.command_waits = test::LockWaitProbe::read(0);
  d.state_waits = test::LockWaitProbe::read(1);
  d.receive_waits = test::LockWaitProbe::read(2);
  finish_plant(o, plant, d);
  const dds::LinkReport& link = controller.last_report();
  const io::ThreadUse& st = link.pump.states_use;
  const io::ThreadUse& cm = link.pump.commands_use;
  const std::int64_t wall = std::max(st.wall_ns, cm.wall_ns);
  if (wall > 0) {
    // the handoff on Cyclone's receive thread counts as the I/O's own CPU (no wake-up of its own)
    const std::int64_t receive = link.pump.receive_cpu_ns;
    d.io_cpu_pct = 100.0 * static_cast<double>(st.cpu_ns + cm.cpu_ns + receive) / static_cast<double>(wall);
    d.io_wakeups = static_cast<double>(st.voluntary + cm.voluntary) * 1e9 / static_cast<double>(wall);
    char b[260];
    std::snprintf(b, sizeof b,
                  "state thread %.2f %% %.0f/s, command thread %.2f %% %.0f/s (%llu preempted), on the receive "
                  "thread %.2f %% in %llu calls",
                  100.0 * st.cpu_share(), st.wakeups_per_s(), 100.0 * cm.cpu_share(), cm.wakeups_per_s(),
                  static_cast<unsigned long long>(st.involuntary) + static_cast<unsigned long long>(cm.involuntary),
                  100.0 * static_cast<double>(receive) / static_cast<double>(wall),
                  static_cast<unsigned long long>(link.pump.receive_calls));
    d.io_split = b;
  }
  if (on_arrival) {
    char b[160];
    std::snprintf(b, sizeof b, "%llu of %llu ticks started on their state's arrival",
                  static_cast<unsigned long long>(r.stats.arrival_ticks),
                  static_cast<unsigned long long>(r.stats.ticks));
    d.notes.emplace_back(b);
  }
  d.added = of(link.pump.added_latency);
  d.compute = of(r.stats.compute);
  d.ticks = r.stats.ticks;
  d.sensor_misses = r.stats.sensor_misses;
  d.overruns = r.stats.overruns;
  take_counts(d, setpoints);
  const Quantiles phase = of(link.pump.phase);
  d.notes.push_back("I/O thread: handoff (ring -> dds_write) " + text(of(link.pump.handoff)));
  d.notes.push_back("phase (state taken -> the tick that read it) " + text(phase));
  if (!on_arrival && phase.ok && std::abs(phase.p50 - d.phase_us) > 100.0) {
    char b[240];
    std::snprintf(b, sizeof b,
                  "the ticks read the states %.0f us after they were taken (median), where the offset asks %.0f us: "
                  "tick 0 was phased on the third state the I/O thread took, which may have queued with others "
                  "before it started",
                  phase.p50, d.phase_us);
    d.notes.emplace_back(b);
  }
  for (const std::string& n : r.realtime.not_applied) d.notes.push_back("NOT applied: " + n);
  if (!out.str().empty()) d.notes.push_back(out.str());
  return d;
}

// ---- shared memory

/// iox-roudi (Debian's iceoryx), started once, its output in the bench's folder; returns once it
/// says it is ready for clients. It outlives the bench by a moment: a shell started with it
/// stops it once the bench's process is gone. Stopped earlier, RouDi terminates every process
/// still registered with it, and iceoryx's runtime stays registered until its process exits:
/// RouDi's SIGTERM ended the bench (iox_runtime_shutdown did not unregister it), and a RouDi
/// killed first left the runtime complaining at the bench's exit, after its figure lines.
void start_roudi(const Options& o) {
  static bool started = false;
  if (started) return;
  const std::filesystem::path log = o.dir / "iox-roudi.txt";
  const std::string script = "iox-roudi -l verbose & r=$!; trap 'kill $r; wait $r' EXIT; while kill -0 " +
                             std::to_string(getpid()) + " 2>/dev/null; do sleep 0.2; done";
  io::ChildOptions c;
  c.argv = {"sh", "-c", script};
  c.log = log;
  c.own_group = true;  // should it not get ready, the kill below reaches RouDi too
  auto watcher = std::make_unique<io::ChildProcess>(std::move(c));
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (read_text(log).find("RouDi is ready for clients") == std::string::npos) {
    if (std::chrono::steady_clock::now() > until) {
      throw std::runtime_error("iox-roudi did not get ready (Debian's iceoryx; ./setup.sh installs it): " +
                               read_text(log));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Never reaped or killed by us (its destructor would kill it): it ends after this process.
  (void)watcher.release();
  started = true;
}

/// The loopback configuration with Cyclone's iceoryx integration on (docs/dds.md, "Shared
/// memory"): every topic whose type and QoS qualify goes by shared memory between the nodes.
std::string shared_memory_configuration() {
  return std::string(dds::loopback_configuration()) +
         ",<Domain Id=\"any\"><SharedMemory><Enable>true</Enable><LogLevel>info</LogLevel></SharedMemory></Domain>";
}

/// io_thread_on_arrival with both nodes on Cyclone's shared memory, RouDi started for it. Not a
/// configuration the nodes offer (docs/dds.md lists why); measured here beside UDP.
Design run_shared_memory(const Options& o, const Setup& s, std::uint32_t index, Variant v) {
  const std::string name = "io_thread_on_arrival_shm";
  start_roudi(o);
  const std::string config = shared_memory_configuration();
  // Our participants read CYCLONEDDS_URI when they are created: set only here, between designs,
  // where no participant of ours exists and no thread but this one runs.
  // NOLINTNEXTLINE(concurrency-mt-unsafe): no other thread of this process runs here
  (void)setenv("CYCLONEDDS_URI", config.c_str(), 1);
  v.plant_env = {"CYCLONEDDS_URI=" + config};
  v.what = "as io_thread_on_arrival, both nodes on Cyclone's shared memory (iceoryx, RouDi started by the bench)";
  Design d;
  try {
    d = run_io_thread(o, s, index, name, v);
  } catch (...) {
    // NOLINTNEXTLINE(concurrency-mt-unsafe): as above, the run's threads have ended
    (void)unsetenv("CYCLONEDDS_URI");
    throw;
  }
  // NOLINTNEXTLINE(concurrency-mt-unsafe): as above, the run's threads have ended
  (void)unsetenv("CYCLONEDDS_URI");
  return d;
}

// ---- the reference designs' endpoints and handshake

std::unique_ptr<dds::Qos> qos_of(const char* topic) {
  auto q = std::make_unique<dds::Qos>();
  dds::topic_qos(topic, *q);
  return q;
}

// The state as the real-time plant node writes it: best-effort (dds::state_qos).
std::unique_ptr<dds::Qos> realtime_state_qos() {
  auto q = std::make_unique<dds::Qos>();
  dds::state_qos(io::LinkTiming::kRealtime, *q);
  return q;
}

struct Endpoints {
  explicit Endpoints(const Options& o)
      : participant(dds::make_node_participant(static_cast<dds_domainid_t>(o.domain))),
        topics(participant.get()),
        run_out(dds::make_writer<ehlc_RunDescription>(topics, topics.run, "ehlc_run")),
        run_in(dds_create_reader(participant.get(), topics.run.get(), qos_of("ehlc_run")->get(), nullptr),
               "dds_create_reader(topic 'ehlc_run')"),
        states(participant.get(), topics.state, *realtime_state_qos(), "ehlc_actuator_state"),
        commands(dds::make_writer<ehlc_ActuatorCommand>(topics, topics.command, "ehlc_actuator_command")),
        events(topics, kAxis, ehlc_ROLE_CONTROLLER),
        waitset(dds_create_waitset(participant.get()), "dds_create_waitset(bench)"),
        state_ready(dds_create_readcondition(states.entity().get(), DDS_ANY_STATE),
                    "dds_create_readcondition(topic 'ehlc_actuator_state')") {
    (void)dds::check(dds_waitset_attach(waitset.get(), state_ready.get(), 0), "dds_waitset_attach(bench)");
  }

  /// Our description out, the plant's in and compared, its endpoints matched: as the controller does.
  void handshake(const dds::RunInfo& d) {
    dds::write_run(run_out, kAxis, d);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    std::optional<dds::ReceivedRun> plant;
    while (!plant) {
      plant = dds::take_run(run_in.get(), kAxis, ehlc_ROLE_PLANT);
      if (plant && plant->info.run_index != d.run_index) plant.reset();
      if (!plant && std::chrono::steady_clock::now() > until) throw std::runtime_error("no plant node answered");
      if (!plant) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const std::vector<std::string> diff = dds::differences(d, plant->info);
    if (!diff.empty()) throw std::runtime_error("the plant node's description differs: " + diff.front());
    dds::wait_matched({commands.entity().get()}, {states.entity().get()}, plant->writer_participant,
                      std::chrono::seconds(20), "bench");
  }

  /// When the third of three states was taken, each alone as it arrived. What queued before
  /// (the plant node starts publishing as soon as it has matched, which may be before we have)
  /// is dropped first: taken together, their take time says nothing of when they arrived.
  std::int64_t third_arrival_ns() {
    while (states.take()) {
    }
    std::uint64_t arrived = 0;
    std::int64_t at = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (arrived < 3) {
      if (std::chrono::steady_clock::now() > until) throw std::runtime_error("no state from the plant node");
      dds_attach_t triggered[1];
      (void)dds::check(dds_waitset_wait(waitset.get(), triggered, 1, DDS_MSECS(100)), "dds_waitset_wait(bench)");
      const std::int64_t woke = rt::now_ns();
      int n = 0;
      while (states.take()) ++n;
      if (n == 1) {
        ++arrived;
        at = woke;
      }
    }
    return at;
  }

  /// Tells the plant node the run is over.
  void stop(std::uint32_t index) { events.write(ehlc_EVENT_STOP, index, "bench run done"); }

  dds::Participant participant;
  dds::Topics topics;
  dds::Writer<ehlc_RunDescription> run_out;
  dds::Entity run_in;
  dds::Reader<ehlc_ActuatorState> states;
  dds::Writer<ehlc_ActuatorCommand> commands;
  dds::EventWriter events;
  dds::Entity waitset;
  dds::Entity state_ready;
};

/// The newest state of our axis newer than `last` that the reader holds, taken with the C API
/// (no wrapper, no error text built): false when none. `errors` counts failed calls.
bool take_newest(dds_entity_t reader, control::SensorFrame& last, bool& have, DdsCalls& calls,
                 std::uint64_t& errors) noexcept {
  bool fresh = false;
  for (int i = 0; i < 64; ++i) {  // bounded: the reader keeps 16
    ehlc_ActuatorState s{};
    void* samples[1] = {&s};
    dds_sample_info_t info;
    const dds_return_t n = counted(calls.take, [&] { return dds_take(reader, samples, &info, 1, 1); });
    if (n < 0) ++errors;
    if (n <= 0) break;
    if (!info.valid_data || s.actuator_id != kAxis || (have && s.sequence_number <= last.sequence)) continue;
    last = dds::to_frame(s);
    have = true;
    fresh = true;
  }
  return fresh;
}

/// Writes the command answering `sequence` with the C API; false when the call failed.
bool write_command(dds_entity_t writer, std::uint64_t sequence, const control::Command& c, DdsCalls& calls) noexcept {
  ehlc_ActuatorCommand cmd = dds::to_command(kAxis, sequence, rt::now_ns(), c);
  cmd.sequence_number = calls.next_command++;
  return counted(calls.write, [&] { return dds_write(writer, &cmd); }) >= 0;
}

// ---- (b) the fast thread calls DDS itself

class FastThreadDds final : public rt::PlantIo {
 public:
  FastThreadDds(dds_entity_t reader, dds_entity_t writer) noexcept : reader_(reader), writer_(writer) {}

  bool read_from_rt(std::uint64_t, control::SensorFrame& out) noexcept override {
    read_ns_ = rt::now_ns();
    const bool fresh = take_newest(reader_, last_, have_, calls_, errors_);
    if (fresh) out = last_;
    return fresh;
  }
  void write_from_rt(std::uint64_t, const control::Command& command) noexcept override {
    added_.record(rt::now_ns() - read_ns_);
    if (!write_command(writer_, have_ ? last_.sequence : 0, command, calls_)) ++errors_;
  }

  [[nodiscard]] const rt::LatencyHistogram& added() const noexcept { return added_; }
  [[nodiscard]] std::uint64_t errors() const noexcept { return errors_; }
  [[nodiscard]] const DdsCalls& calls() const noexcept { return calls_; }

 private:
  dds_entity_t reader_;
  dds_entity_t writer_;
  control::SensorFrame last_{};
  bool have_ = false;
  std::int64_t read_ns_ = 0;
  std::uint64_t errors_ = 0;
  DdsCalls calls_;
  rt::LatencyHistogram added_;
};

Design run_fast_thread_dds(const Options& o, const Setup& s, std::uint32_t index, const std::string& name) {
  Design d;
  d.name = name;
  d.what = "the fast thread on CPU 1 calls dds_take and dds_write itself (rt::run, tick 0 phased after a state)";
  d.phase_us = static_cast<double>(dds::NodeOptions{}.phase_offset_ns) / 1e3;
  io::ChildProcess plant = start_plant(o, s, name);
  Endpoints ep(o);
  const dds::RunInfo info = s.info(index, name);
  ep.handshake(info);
  rt::RuntimeConfig c = s.runtime();
  std::int64_t start = ep.third_arrival_ns() + dds::NodeOptions{}.phase_offset_ns;
  while (start < rt::now_ns() + c.loop.period_ns) start += c.loop.period_ns;  // a tick 0 still to come
  c.loop.start_ns = start;
  auto io = std::make_unique<FastThreadDds>(ep.states.entity().get(), ep.commands.entity().get());
  CountingSetpoints setpoints(s.reference, s.ticks);
  const io::CompensationResult r = rt::run(*io, setpoints, s.law, s.model, c);
  ep.stop(index);
  finish_plant(o, plant, d);
  d.added = of(io->added());
  d.compute = of(r.stats.compute);
  d.ticks = r.stats.ticks;
  d.sensor_misses = r.stats.sensor_misses;
  d.overruns = r.stats.overruns;
  d.errors = io->errors();
  d.calls = io->calls();
  take_counts(d, setpoints);
  for (const std::string& n : r.realtime.not_applied) d.notes.push_back("NOT applied: " + n);
  return d;
}

// ---- (c) a tick per state sample, triggered through a waitset

/// The state the waitset loop took, to the tick; the tick's command, back to the loop.
class TriggeredPlant final : public rt::PlantIo {
 public:
  bool read_from_rt(std::uint64_t, control::SensorFrame& out) noexcept override {
    out = frame;
    return true;
  }
  void write_from_rt(std::uint64_t, const control::Command& c) noexcept override { command = c; }
  control::SensorFrame frame{};
  control::Command command{};
};

struct WaitsetLoop {
  rt::LatencyHistogram added;
  rt::LatencyHistogram compute;
  rt::LoopStats stats;
  std::uint64_t ticks = 0;
  std::uint64_t errors = 0;
  DdsCalls calls;
  rt::RealtimeReport realtime;
};

void waitset_loop(Endpoints& ep, const Setup& s, CountingSetpoints& setpoints, WaitsetLoop& w) {
  w.realtime = rt::apply_realtime_to_this_thread(rt::ThreadPlacement::two_core().fast, "waitset thread");
  TriggeredPlant plant;
  rt::LoopConfig loop;
  loop.mode = rt::Mode::kLockstep;  // the waitset paces it: the supervisor's timing watchdogs off
  rt::detail::Supervisor supervisor(rt::SafetyConfig{}, loop, nullptr, nullptr);
  rt::detail::FastTick<control::CompensationLaw> tick(s.law, plant, setpoints, supervisor);
  const dds_entity_t reader = ep.states.entity().get();
  const dds_entity_t writer = ep.commands.entity().get();
  control::SensorFrame last{};
  rt::TickRecord<control::CompensationSample> record;
  bool have = false;
  // The run's length in plant periods from the first state on: states taken together (the loop
  // was late) are one tick, so the ticks alone could outlast the plant node's run.
  const std::int64_t length = static_cast<std::int64_t>(s.ticks) * kPeriodNs;
  std::int64_t end = rt::now_ns() + length + 5'000'000'000;  // until the first state
  while (w.ticks < s.ticks && rt::now_ns() < end) {
    dds_attach_t triggered[1];
    const dds_entity_t waitset = ep.waitset.get();
    if (counted(w.calls.wait, [&] { return dds_waitset_wait(waitset, triggered, 1, DDS_MSECS(100)); }) < 0) ++w.errors;
    const std::int64_t woke = rt::now_ns();
    if (!take_newest(reader, last, have, w.calls, w.errors)) continue;
    if (w.ticks == 0) end = woke + length;
    plant.frame = last;
    tick.read_from_rt(w.ticks, w.stats);
    tick.write_from_rt(tick.feedforward_from_rt(s.model), s.model, 0, record);
    w.added.record(rt::now_ns() - woke);
    if (!write_command(writer, last.sequence, plant.command, w.calls)) ++w.errors;
    w.compute.record(rt::now_ns() - woke);
    ++w.ticks;
  }
}

Design run_waitset(const Options& o, const Setup& s, std::uint32_t index, const std::string& name) {
  Design d;
  d.name = name;
  d.what = "a loop on CPU 1 (SCHED_FIFO 80) blocks in dds_waitset_wait, one tick per state sample";
  d.phase_us = 0;
  io::ChildProcess plant = start_plant(o, s, name);
  Endpoints ep(o);
  ep.handshake(s.info(index, name));
  CountingSetpoints setpoints(s.reference, s.ticks);
  auto w = std::make_unique<WaitsetLoop>();
  std::exception_ptr failure;
  std::thread loop([&] {
    try {
      waitset_loop(ep, s, setpoints, *w);
    } catch (...) {
      failure = std::current_exception();
    }
  });
  loop.join();
  if (failure) std::rethrow_exception(failure);
  ep.stop(index);
  finish_plant(o, plant, d);
  d.added = of(w->added);
  d.compute = of(w->compute);
  d.ticks = w->ticks;
  d.errors = w->errors;
  d.calls = w->calls;
  take_counts(d, setpoints);
  for (const std::string& n : w->realtime.not_applied) d.notes.push_back("NOT applied: " + n);
  return d;
}

// ---- the report

template <typename Run>
Design measure(const Options& o, const char* label, Run run) {
  if (!o.only.empty() && std::find(o.only.begin(), o.only.end(), label) == o.only.end()) {
    Design d;
    d.name = label;
    d.skipped = true;
    d.notes.emplace_back("not run (--only)");
    return d;
  }
  std::printf("run       %s ...\n", label);
  std::fflush(stdout);
  try {
    return run();
  } catch (const std::exception& e) {
    Design d;
    d.name = label;
    d.notes.emplace_back(std::string("FAILED: ") + e.what());
    return d;
  }
}

bool selected(const Options& o, const char* name) {
  return o.only.empty() || std::find(o.only.begin(), o.only.end(), name) != o.only.end();
}

void print_design(const Design& d) {
  if (d.skipped) {
    std::printf("\n%s: not run (--only)\n", d.name.c_str());
    return;
  }
  std::printf("\n%s: %s\n", d.name.c_str(), d.what.c_str());
  std::printf("  round trip (plant node)  %s\n", text(d.round_trip).c_str());
  if (d.loop_wake.ok) {
    std::printf("  then the plant's loop    p50 %.1f us, p99 %.1f us, max %.1f us after the delivery (%llu commands)\n",
                d.loop_wake.p50, d.loop_wake.p99, d.loop_wake.max, static_cast<unsigned long long>(d.loop_wake.count));
  }
  std::printf("  added latency            %s\n", text(d.added).c_str());
  std::printf("  tick compute             %s\n", text(d.compute).c_str());
  std::printf(
      "  per tick on the thread   %.3f heap calls, %.3f mutex locks, %.3f voluntary + %.3f involuntary "
      "context switches\n",
      d.heap, d.locks, d.voluntary, d.involuntary);
  if (d.io_cpu_pct >= 0) {
    std::printf("  DDS I/O threads          %.2f %% of a core, %.0f wake-ups/s (%s)\n", d.io_cpu_pct, d.io_wakeups,
                d.io_split.c_str());
  }
  if (d.calls && d.ticks > 0) {
    const auto per = [&](const char* what, const DdsCalls::Call& c) {
      const auto t = static_cast<double>(d.ticks);
      std::printf(" %s %.2f calls, %.3f heap calls, %.2f locks;", what, static_cast<double>(c.calls) / t,
                  static_cast<double>(c.heap) / t, static_cast<double>(c.locks) / t);
    };
    std::printf("  of which in DDS per tick");
    if (d.calls->wait.calls > 0) per("dds_waitset_wait", d.calls->wait);
    per("dds_take", d.calls->take);
    per("dds_write", d.calls->write);
    std::printf("\n");
  }
  if (d.plant_gap_ms >= 0) std::printf("  longest wait for a command at the plant %.1f ms\n", d.plant_gap_ms);
  if (d.command_waits && d.state_waits) {
    std::printf("  mutex waits              command thread %s; state thread %s\n",
                lock_waits_text(*d.command_waits).c_str(), lock_waits_text(*d.state_waits).c_str());
  }
  if (d.receive_waits) {
    std::printf("                           Cyclone's recvUC (the handoff's thread) %s\n",
                lock_waits_text(*d.receive_waits).c_str());
  }
  std::printf("  ticks %llu, sensor misses %llu, overruns %llu, DDS call failures %llu\n",
              static_cast<unsigned long long>(d.ticks), static_cast<unsigned long long>(d.sensor_misses),
              static_cast<unsigned long long>(d.overruns), static_cast<unsigned long long>(d.errors));
  for (const std::string& n : d.notes) std::printf("  note: %s\n", n.c_str());
}

void print_ddsperf(const char* label, const Ddsperf& p) {
  std::printf("\nddsperf %s: ping 1000Hz / pong, loopback configuration\n", label);
  if (p.rtt.ok) {
    std::printf("  round trip               %s\n", text(p.rtt).c_str());
    std::printf("  per second               p99 median %.1f us, worst %.1f us over %zu seconds; %lu pings timed out\n",
                p.median_second_p99, p.worst_second_p99, p.seconds.size(), p.timeouts);
  }
  if (!p.note.empty()) std::printf("  note: %s\n", p.note.c_str());
}

void print_side_by_side(const Ddsperf& quiet, const Ddsperf& placed, const Ddsperf& loaded,
                        const std::vector<const Design*>& designs) {
  std::printf("\nside by side: round trip and latencies in us; per tick on the fast (control) thread\n");
  std::printf("  %-24s %8s %8s %8s %9s %9s %9s %7s %7s %6s %6s %7s %8s\n", "", "rtt p50", "p99", "p99.9", "max",
              "added p99", "tick p99", "heap", "locks", "vcsw", "ivcsw", "io cpu%", "io wk/s");
  const auto row = [](const char* name, const Quantiles& q) {
    std::printf("  %-24s %8.1f %8.1f %8.1f %9.1f", name, q.p50, q.p99, q.p999, q.max);
  };
  if (quiet.rtt.ok) {
    row("ddsperf alone", quiet.rtt);
    std::printf("\n");
  }
  if (placed.rtt.ok) {
    row("ddsperf CPU 0 -> 1 -> 0", placed.rtt);
    std::printf("\n");
  }
  if (loaded.rtt.ok) {
    row("ddsperf beside io_thread", loaded.rtt);
    std::printf("\n");
  }
  for (const Design* d : designs) {
    if (!d->ok) continue;
    row(d->name.c_str(), d->round_trip);
    std::printf(" %9.1f %9.1f %7.3f %7.3f %6.3f %6.3f", d->added.p99, d->compute.p99, d->heap, d->locks, d->voluntary,
                d->involuntary);
    if (d->io_cpu_pct >= 0) {
      std::printf(" %7.2f %8.0f\n", d->io_cpu_pct, d->io_wakeups);
    } else {
      std::printf(" %7s %8s\n", "-", "-");
    }
  }
}

const char* holds(bool ok) { return ok ? "holds" : "does NOT hold"; }

void print_targets(const std::vector<const Design*>& designs, const Ddsperf& quiet) {
  std::printf("\ntargets\n");
  for (const Design* d : designs) {
    if (!d->added.ok) continue;
    std::printf("  %-16s added latency p99 %.1f us <= %.0f us: %s\n", d->name.c_str(), d->added.p99, kTargetAddedUs,
                holds(d->added.p99 <= kTargetAddedUs));
  }
  for (const Design* d : designs) {
    if (d->name != "io_thread_on_arrival_under_load" || d->plant_gap_ms < 0) continue;
    std::printf("  %-16s longest wait for a command at the plant %.1f ms <= %.0f ms: %s\n", d->name.c_str(),
                d->plant_gap_ms, kTargetLoadedGapMs, holds(d->plant_gap_ms <= kTargetLoadedGapMs));
  }
  for (const Design* d : designs) {
    if (d->io_cpu_pct < 0) continue;
    std::printf("  %-16s DDS I/O threads' CPU %.2f %% <= %.0f %% of a core: %s\n", d->name.c_str(), d->io_cpu_pct,
                kTargetIoCpuPct, holds(d->io_cpu_pct <= kTargetIoCpuPct));
  }
  if (!quiet.rtt.ok) return;
  for (const Design* d : designs) {
    const bool arrival = d->name.rfind("io_thread_on_arrival", 0) == 0 && d->name != "io_thread_on_arrival_under_load";
    if (!arrival || !d->round_trip.ok) continue;
    const double bound = quiet.rtt.p50 + kTargetArrivalUs;
    std::printf("  %-16s round trip p50 %.1f us <= ddsperf p50 %.1f + %.0f = %.1f us: %s\n", d->name.c_str(),
                d->round_trip.p50, quiet.rtt.p50, kTargetArrivalUs, bound, holds(d->round_trip.p50 <= bound));
  }
  for (const Design* d : designs) {
    if (!d->round_trip.ok) continue;
    const double bound = quiet.rtt.p99 + d->phase_us + kTargetSlackUs;
    std::printf("  %-16s round trip p99 %.1f us <= ddsperf p99 %.1f + phase %.0f + %.0f = %.1f us: %s\n",
                d->name.c_str(), d->round_trip.p99, quiet.rtt.p99, d->phase_us, kTargetSlackUs, bound,
                holds(d->round_trip.p99 <= bound));
  }
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool value = i + 1 < argc;
    if (a == "--seconds" && value) {
      o.seconds = std::atof(argv[++i]);
    } else if (a == "--domain" && value) {
      o.domain = std::atoi(argv[++i]);
    } else if (a == "--ehlc" && value) {
      o.ehlc = argv[++i];
    } else if (a == "--keep") {
      o.keep = true;
    } else if (a == "--ddsperf-seconds" && value) {
      o.ddsperf_seconds = std::atof(argv[++i]);
    } else if (a == "--only" && value) {
      std::stringstream names(argv[++i]);
      for (std::string n; std::getline(names, n, ',');) o.only.push_back(n);
    } else {
      return false;
    }
  }
  if (o.ddsperf_seconds == 0) o.ddsperf_seconds = o.seconds;
  return o.seconds >= 1.0 && o.seconds <= 900.0 && o.ddsperf_seconds >= 1.0 && o.ddsperf_seconds <= 900.0 &&
         o.domain >= 0 && o.domain <= 230;
}

int bench(const Options& o) {
  utsname u{};
  (void)uname(&u);
  std::printf("ehlc_bench_dds: %.0f s per measurement, domain %d (ddsperf %d), %u CPUs, %s %s %s\n", o.seconds,
              o.domain, o.domain + 1, std::thread::hardware_concurrency(), u.sysname, u.release, u.version);
  std::printf("peers' output in %s\n", o.dir.c_str());
  const Setup s(o);

  std::printf("run       ddsperf alone ...\n");
  std::fflush(stdout);
  const auto no_ddsperf = [](const std::exception& e) {
    Ddsperf r;
    r.note = std::string(e.what()) + " (ddsperf is in cyclonedds-tools; ./setup.sh installs it)";
    return r;
  };
  Ddsperf quiet;
  try {
    quiet = DdsperfPair(o, o.domain + 1, o.ddsperf_seconds, "ddsperf-alone").finish();
  } catch (const std::exception& e) {
    quiet = no_ddsperf(e);
  }
  Ddsperf placed;
  try {
    placed = DdsperfPair(o, o.domain + 1, o.ddsperf_seconds, "ddsperf-placed", true).finish();
  } catch (const std::exception& e) {
    placed = no_ddsperf(e);
  }
  const Design a = measure(o, "io_thread", [&] { return run_io_thread(o, s, 0, "io_thread"); });
  const Variant arrival = on_arrival_variant();
  const Design e =
      measure(o, "io_thread_on_arrival", [&] { return run_io_thread(o, s, 4, "io_thread_on_arrival", arrival); });
  const Design b = measure(o, "fast_thread_dds", [&] { return run_fast_thread_dds(o, s, 1, "fast_thread_dds"); });
  const Design c = measure(o, "waitset", [&] { return run_waitset(o, s, 2, "waitset"); });
  // The two changes of issue 30's second stop, each taken back alone: the state thread's
  // handoff (a wake-up more), and the command thread on CPU 0 (a wake-up across CPUs).
  const Design by_thread = measure(o, "io_thread_on_arrival_state_thread", [&] {
    return run_io_thread(o, s, 9, "io_thread_on_arrival_state_thread", with(arrival, [](Variant& v) {
                           v.handoff = io::StateHandoff::kStateThread;
                           v.command_cpu = 0;
                           v.what =
                               "as io_thread_on_arrival, each state handed on by the I/O state thread (woken by "
                               "the waitset), the command thread on CPU 0: the design before (--handoff "
                               "state-thread)";
                         }));
  });
  const Design command_cpu0 = measure(o, "io_thread_on_arrival_command_cpu0", [&] {
    return run_io_thread(o, s, 11, "io_thread_on_arrival_command_cpu0", with(arrival, [](Variant& v) {
                           v.command_cpu = 0;
                           v.what =
                               "as io_thread_on_arrival, the command thread on CPU 0 (the fast thread's wake-up "
                               "of it crosses CPUs)";
                         }));
  });
  const Design shm = measure(o, "io_thread_on_arrival_shm", [&] { return run_shared_memory(o, s, 10, arrival); });
  Design loaded_design;
  loaded_design.name = "io_thread_on_arrival_under_load";
  loaded_design.skipped = true;
  if (selected(o, "io_thread_on_arrival_under_load")) {
    std::printf("run       io_thread_on_arrival beside a SCHED_FIFO %d load on CPU 0 (%lld of every %lld ms) ...\n",
                RealtimeLoad::kPriority, static_cast<long long>(RealtimeLoad::kBusyNs / 1'000'000),
                static_cast<long long>(RealtimeLoad::kCycleNs / 1'000'000));
    const RealtimeLoad load;
    loaded_design = measure(o, "io_thread_on_arrival_under_load",
                            [&] { return run_io_thread(o, s, 5, "io_thread_on_arrival_under_load", arrival); });
    for (const std::string& n : load.report().not_applied) loaded_design.notes.push_back("load NOT applied: " + n);
  }
  const Design raised = measure(o, "io_thread_on_arrival_cyclone_raised", [&] {
    return run_io_thread(o, s, 6, "io_thread_on_arrival_cyclone_raised",
                         with(arrival, [](Variant& v) { v.raise_cyclone = 70; }));
  });
  // Another machine's clock: 100 ppm fast and two hours ahead. The tick on arrival follows it;
  // the fixed phase, set once, slides through the period (1 ms in 10 s).
  const std::vector<std::string> clock{"--clock-ppm", "100", "--clock-offset-s", "7200"};
  const Design arrival_clock = measure(o, "io_thread_on_arrival_plant_clock", [&] {
    return run_io_thread(o, s, 7, "io_thread_on_arrival_plant_clock",
                         with(arrival, [&](Variant& v) { v.plant_args = clock; }));
  });
  const Design phase_clock = measure(o, "io_thread_plant_clock", [&] {
    return run_io_thread(o, s, 8, "io_thread_plant_clock", with(Variant{}, [&](Variant& v) { v.plant_args = clock; }));
  });
  Ddsperf loaded;
  loaded.note = "not run (--only)";
  Design a2;
  a2.name = "io_thread_beside_ddsperf";
  a2.skipped = true;
  if (selected(o, "io_thread_beside_ddsperf")) {
    std::printf("run       io_thread again, ddsperf beside it ...\n");
    std::fflush(stdout);
    std::unique_ptr<DdsperfPair> beside;
    try {
      beside = std::make_unique<DdsperfPair>(o, o.domain + 1, o.seconds + 2, "ddsperf-beside");
    } catch (const std::exception& ex) {
      loaded = no_ddsperf(ex);
    }
    a2 = measure(o, "io_thread_beside_ddsperf", [&] { return run_io_thread(o, s, 3, "io_thread_beside_ddsperf"); });
    if (beside) loaded = beside->finish();
  }

  print_ddsperf("alone", quiet);
  print_ddsperf("placed as the nodes (ping on CPU 0, pong on CPU 1)", placed);
  print_design(a);
  print_design(e);
  print_design(b);
  print_design(c);
  print_ddsperf("beside io_thread_beside_ddsperf", loaded);
  print_design(a2);
  print_design(loaded_design);
  print_design(raised);
  print_design(arrival_clock);
  print_design(phase_clock);
  print_design(by_thread);
  print_design(command_cpu0);
  print_design(shm);
  print_side_by_side(
      quiet, placed, loaded,
      {&a, &e, &b, &c, &a2, &loaded_design, &raised, &arrival_clock, &phase_clock, &by_thread, &command_cpu0, &shm});
  print_targets({&a, &e, &by_thread, &command_cpu0, &shm, &b, &c, &loaded_design}, quiet);
  if (a.round_trip.ok && quiet.rtt.ok) {
    std::printf("  io_thread's round trip p99 is %.2f x ddsperf's\n", a.round_trip.p99 / quiet.rtt.p99);
  }
  if (placed.rtt.ok && quiet.rtt.ok) {
    // The nodes' placement costs the transport itself this much (two wake-ups across CPUs).
    std::printf("  ddsperf placed as the nodes: p50 %.1f us, %.1f us over ddsperf where the scheduler puts it\n",
                placed.rtt.p50, placed.rtt.p50 - quiet.rtt.p50);
    if (e.round_trip.ok)
      std::printf("  %s round trip p50 over ddsperf placed as the nodes: %.1f us\n", e.name.c_str(),
                  e.round_trip.p50 - placed.rtt.p50);
  }
  std::printf("\n");

  bool all = true;
  for (const Design* d : std::initializer_list<const Design*>{&a, &e, &b, &c, &loaded_design})
    all = all && (d->ok || d->skipped);
  if (quiet.rtt.ok) std::printf("figure dds_ddsperf_rtt_p50 %.1f us\n", quiet.rtt.p50);
  if (quiet.rtt.ok) std::printf("figure dds_ddsperf_rtt_p99 %.1f us\n", quiet.rtt.p99);
  if (placed.rtt.ok) std::printf("figure dds_ddsperf_rtt_p50_placed %.1f us\n", placed.rtt.p50);
  for (const Design* d : {&a, &e, &by_thread, &command_cpu0, &shm}) {
    if (!d->ok) continue;
    std::printf("figure dds_roundtrip_p50_%s %.1f us\n", d->name.c_str(), d->round_trip.p50);
    std::printf("figure dds_roundtrip_p99_%s %.1f us\n", d->name.c_str(), d->round_trip.p99);
    std::printf("figure dds_roundtrip_p999_%s %.1f us\n", d->name.c_str(), d->round_trip.p999);
    if (d->added.ok) std::printf("figure dds_added_latency_p99_%s %.1f us\n", d->name.c_str(), d->added.p99);
    if (d->io_cpu_pct >= 0) {
      std::printf("figure dds_io_cpu_%s %.2f %%\n", d->name.c_str(), d->io_cpu_pct);
      std::printf("figure dds_io_wakeups_%s %.0f /s\n", d->name.c_str(), d->io_wakeups);
    }
  }
  for (const Design* d : std::initializer_list<const Design*>{&a, &e, &loaded_design}) {
    if (d->plant_gap_ms >= 0) std::printf("figure dds_plant_gap_max_%s %.1f ms\n", d->name.c_str(), d->plant_gap_ms);
  }
  for (const Design* d : std::initializer_list<const Design*>{&e, &arrival_clock, &a, &phase_clock}) {
    if (!d->ok) continue;
    std::printf("figure dds_sensor_misses_%s %llu ticks\n", d->name.c_str(),
                static_cast<unsigned long long>(d->sensor_misses));
  }
  for (const Design* d : std::initializer_list<const Design*>{&arrival_clock, &phase_clock}) {
    if (d->ok) std::printf("figure dds_roundtrip_p50_%s %.1f us\n", d->name.c_str(), d->round_trip.p50);
  }
  for (const Design* d : std::initializer_list<const Design*>{&e, &raised}) {
    if (!d->command_waits || !d->state_waits) continue;
    std::size_t longest = std::max(d->command_waits->max_ns, d->state_waits->max_ns);
    if (d->receive_waits) longest = std::max(longest, d->receive_waits->max_ns);
    std::printf("figure dds_io_lock_wait_max_%s %.1f us\n", d->name.c_str(), static_cast<double>(longest) / 1e3);
  }
  if (b.ok) std::printf("figure dds_roundtrip_p99_fast_thread_dds %.1f us\n", b.round_trip.p99);
  if (c.ok) std::printf("figure dds_roundtrip_p99_waitset %.1f us\n", c.round_trip.p99);
  if (a.added.ok) std::printf("figure dds_added_latency_p99 %.1f us\n", a.added.p99);
  if (e.loop_wake.ok) std::printf("figure dds_plant_loop_wake_p50_%s %.1f us\n", e.name.c_str(), e.loop_wake.p50);
  if (a.ok && quiet.rtt.ok)
    std::printf("figure dds_roundtrip_over_ddsperf_p99 %.2f x\n", a.round_trip.p99 / quiet.rtt.p99);
  for (const Design* d : {&a, &e, &b, &c}) {
    if (!d->ok || d->heap < 0) continue;
    std::printf("figure dds_fast_thread_heap_calls_per_tick_%s %.3f calls\n", d->name.c_str(), d->heap);
    std::printf("figure dds_fast_thread_locks_per_tick_%s %.3f locks\n", d->name.c_str(), d->locks);
  }
  return all && quiet.rtt.ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) {
    std::fprintf(stderr,
                 "usage: %s [--seconds S (1-900)] [--domain D (0-230)] [--ehlc PATH] [--keep] [--only DESIGN,...] "
                 "[--ddsperf-seconds S]\n",
                 argv[0]);
    return 2;
  }
  if (!test::AllocationGuard::available()) {
    std::fprintf(stderr, "%s: the heap and lock counts need a build without sanitizers\n", argv[0]);
    return 2;
  }
  // Before any thread starts. Our participants (and the plant nodes) on the compiled-in loopback
  // default; a discovery tag of this run's, so that nothing else on the host joins in.
  // NOLINTNEXTLINE(concurrency-mt-unsafe): no other thread exists yet
  (void)unsetenv("CYCLONEDDS_URI");
  // NOLINTNEXTLINE(concurrency-mt-unsafe): no other thread exists yet
  (void)setenv("EHLC_DDS_TAG", ("ehlc-bench-dds-" + std::to_string(getpid())).c_str(), 1);
  char dir[] = "/tmp/ehlc_bench_dds.XXXXXX";
  if (mkdtemp(dir) == nullptr) {
    std::perror("mkdtemp");
    return 1;
  }
  o.dir = dir;
  int status = 1;
  try {
    status = bench(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ehlc_bench_dds: %s\n", e.what());
  }
  if (!o.keep && status == 0) {
    std::error_code ignored;
    std::filesystem::remove_all(o.dir, ignored);
  }
  return status;
}
