// Wake-up latency and jitter of the fast control loop next to cyclictest's on the same
// machine, in the same run, with the same settings: SCHED_FIFO 80 on CPU 1, mlockall, a 1 ms
// period (the 2-core deployment layout). Latency here is relative: on a VM or a kernel
// without PREEMPT_RT both see millisecond tails, so the ratio to cyclictest is the figure to
// read. The loop runs the full controller against the simulated actuator (lockless learner
// on CPU 0). Ends with `figure <name> <value> <unit>` lines.
//
// Usage: ehlc_bench_loop_jitter [--seconds S] (default 10 s for each of the two runs)
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "ehlc/io/compensation_runtime.h"
#include "ehlc/io/simulated_plant.h"

namespace {

using namespace ehlc;

struct Percentiles {
  double p50 = -1, p99 = -1, p999 = -1, max = -1;
  bool ok = false;
};

Percentiles ours(double seconds) {
  plant::Actuator actuator{plant::ActuatorParams{}};
  const control::Reference reference;
  actuator.reset(reference.at(0.0));
  io::SimulatedPlant plant(actuator, 1e-3);
  io::ReferenceSetpoints setpoints(reference, 1'000'000);
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kRealtime;
  c.loop.ticks = static_cast<std::uint64_t>(seconds * 1000.0);
  c.threads = rt::ThreadPlacement::two_core();
  const control::CompensationLaw law{control::CompensationConfig{}};
  const fuzzy::RuleBase h(
      {fuzzy::Partition::uniform("y_ref", 0.0, 0.25, 15), fuzzy::Partition::uniform("v", -0.05, 0.05, 15),
       fuzzy::Partition::uniform("y", 0.0, 0.25, 15)},
      "omega");
  const io::CompensationResult r = rt::run(plant, setpoints, law, h, c);
  for (const auto& n : r.realtime.not_applied) std::printf("note: NOT applied: %s\n", n.c_str());
  const auto& w = r.stats.wake_latency;
  std::printf("ehlc fast loop  wake-up %s; compute %s; %llu overruns\n", w.summary_us().c_str(),
              r.stats.compute.summary_us().c_str(), static_cast<unsigned long long>(r.stats.overruns));
  return {static_cast<double>(w.quantile_ns(0.5)) / 1e3, static_cast<double>(w.quantile_ns(0.99)) / 1e3,
          static_cast<double>(w.quantile_ns(0.999)) / 1e3, static_cast<double>(w.max_ns()) / 1e3, true};
}

Percentiles cyclictest(double seconds) {
  const long loops = static_cast<long>(seconds * 1000.0);
  const std::string cmd = "cyclictest -m -p 80 -a 1 -t 1 -i 1000 -q -h 5000 -l " + std::to_string(loops) + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {};
  std::vector<unsigned long> hist(5001, 0);
  unsigned long overflows = 0;
  unsigned long total = 0;
  double max_us = -1;
  char line[512];
  while (std::fgets(line, sizeof line, p) != nullptr) {
    unsigned long us = 0;
    unsigned long count = 0;
    if (std::sscanf(line, "%lu %lu", &us, &count) == 2 && line[0] != '#' && us < hist.size()) {
      hist[us] = count;
      total += count;
    } else if (std::strncmp(line, "# Max Latencies:", 16) == 0) {
      max_us = std::atof(line + 16);
    } else if (std::strncmp(line, "# Histogram Overflows:", 22) == 0) {
      overflows = std::strtoul(line + 22, nullptr, 10);
    }
  }
  if (pclose(p) != 0 || total == 0) {
    std::printf("note: cyclictest did not run (install rt-tests; ./setup.sh does)\n");
    return {};
  }
  total += overflows;
  auto quantile = [&](double q) {
    const auto target = static_cast<unsigned long>(q * static_cast<double>(total - 1)) + 1;
    unsigned long seen = 0;
    for (std::size_t us = 0; us < hist.size(); ++us) {
      seen += hist[us];
      if (seen >= target) return static_cast<double>(us + 1);  // upper edge of the 1 us bin
    }
    return max_us;
  };
  Percentiles r{quantile(0.5), quantile(0.99), quantile(0.999), max_us, true};
  std::printf("cyclictest      wake-up p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f us (%lu samples)\n", r.p50, r.p99,
              r.p999, r.max, total);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10.0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) seconds = std::atof(argv[++i]);
  }
  if (!(seconds > 0.0)) {
    std::fprintf(stderr, "usage: %s [--seconds S]\n", argv[0]);
    return 2;
  }
  const Percentiles a = ours(seconds);
  const Percentiles b = cyclictest(seconds);
  std::printf("figure loop_wake_p50 %.1f us\n", a.p50);
  std::printf("figure loop_wake_p99 %.1f us\n", a.p99);
  std::printf("figure loop_wake_max %.1f us\n", a.max);
  if (b.ok) {
    std::printf("figure cyclictest_wake_p99 %.1f us\n", b.p99);
    std::printf("figure cyclictest_wake_max %.1f us\n", b.max);
    std::printf("figure loop_over_cyclictest_p99 %.2f x\n", a.p99 / b.p99);
  }
  return 0;
}
