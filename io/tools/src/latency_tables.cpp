// The latency benchmark's tables (latency_bench.h's print_report), its figure lines and the line
// each block prints (latency_tables.h).
#include "latency_tables.h"

#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "ehlc/io/files/names.h"
#include "latency_setup.h"

namespace ehlc::io::latency_bench {
namespace {

constexpr std::uint64_t kBlockWakeupsAt10kHz = 100'000;  // the comparison's least per block at 10 kHz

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

}  // namespace ehlc::io::latency_bench
