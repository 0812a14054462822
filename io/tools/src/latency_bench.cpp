// The latency benchmark's run: the merged histograms, the options, the conditions' interleaved
// blocks (ours in latency_ours.cpp or latency_dds.cpp, cyclictest's in latency_cyclictest.cpp,
// under stress-ng's load of latency_load.cpp), and the command (latency_bench.h).
#include "ehlc/io/tools/latency_bench.h"

#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <optional>
#include <ostream>
#include <set>
#include <span>
#include <stdexcept>

#include "ehlc/io/base/config.h"
#include "ehlc/io/base/output_dir.h"
#include "ehlc/io/base/plot_script.h"
#include "ehlc/io/base/process.h"
#include "ehlc/io/base/realtime_report.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/names.h"
#include "ehlc/rt/process_setup.h"
#include "latency_cyclictest.h"
#include "latency_dds.h"
#include "latency_load.h"
#include "latency_ours.h"
#include "latency_setup.h"
#include "latency_tables.h"
#include "latency_work_dir.h"

namespace ehlc::io::latency_bench {
namespace {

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
