// The service for a simulated week, in process (io/service/local_axis.h): the default
// scenario's `learning` run served against the simulated plant, stepped as fast as it runs
// (lockstep), with setpoints moving between random targets, the oil temperature and the
// accumulator drifting over the week (the plant's drift), the load changed each morning (0, 80,
// 160, 240, 160, 80, 0 kg: day 7's is day 1's), and an operator who enables and stops three
// times a day, the position sensor failing once on day 4 (a trip, then a reset).
// Checkpoints on, as in service mode. Per simulated day: RSS, heap in use and descriptors (at
// the day's end), the most threads seen while its segments ran (and the most descriptors), the
// settled error (RMS from 60 s into each segment), the model's version and null rules, the
// segments and trips. Ends with figure lines; the days as JSON and a plot.
//
//   ehlc_bench_service [--days 7] [--out DIR]     (a week took 779 s here, beside other work 1494 s)
#include <malloc.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "ehlc/io/base/plot_script.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/service/local_axis.h"
#include "ehlc/io/service/served_run.h"
#include "ehlc/io/service/service.h"

namespace {

using ehlc::io::service::OperatorStep;
using Kind = OperatorStep::Kind;

long status_kib(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0) return std::strtol(line.c_str() + std::string(key).size(), nullptr, 10);
  }
  return -1;
}

long descriptors() {
  long n = 0;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) n += e.is_symlink() ? 1 : 0;
  return n;
}

struct Day {
  int day = 0;
  long rss_kib = 0;
  std::size_t heap_bytes = 0;
  long threads = 0;
  long fds = 0;
  long fds_peak = 0;
  double rms_mm = 0.0;
  double max_mm = 0.0;
  std::uint64_t version = 0;
  std::size_t null_rules = 0;
  int segments = 0;
  int trips = 0;
  double load_kg = 0.0;
};

// The load each day (from 0), put on before its first segment: up to 240 kg (the paper's Fig.
// 31) and back, a week's day 7 as its day 1.
double load_of_day(int d) {
  static constexpr double kLoads[] = {0.0, 80.0, 160.0, 240.0, 160.0, 80.0, 0.0};
  return kLoads[d % 7];
}

}  // namespace

int week(int argc, char** argv) {
  double days = 7.0;
  std::filesystem::path out_dir = "out/bench-service";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--days")
      days = std::strtod(argv[i + 1], nullptr);
    else if (a == "--out")
      out_dir = argv[i + 1];
    else {
      std::cerr << "usage: ehlc_bench_service [--days D] [--out DIR]\n";
      return 2;
    }
  }
  if (!(days > 0.0) || days > 30.0) {
    std::cerr << "--days: from 0 to 30\n";
    return 2;
  }
  std::filesystem::create_directories(out_dir);
  const std::filesystem::path state = out_dir / "state";
  std::filesystem::remove_all(state);

  std::ostringstream training;
  ehlc::io::service::ServedScenario served = ehlc::io::service::served_scenario(
      ehlc::io::load_scenario({}), "learning", ehlc::io::ExperimentOptions{}, training);
  ehlc::io::service::ServedRun run = served.run;
  run.runtime.loop.mode = ehlc::rt::Mode::kLockstep;
  const double day_s = 86400.0;
  const int whole_days = static_cast<int>(std::ceil(days));
  const double span_s = days * day_s;
  ehlc::io::PlantConfig plant = served.plant;
  plant.drift.enabled = true;  // the oil warms and the accumulator empties over the week
  plant.drift.duration_s = span_s;
  plant.drift.temperature_end_c = plant.params.temperature_c + 15.0;
  plant.drift.accumulator_end_pa = 0.85 * plant.params.accumulator_pa;

  // Three segments a day; day 4's second ends on the position sensor's failure, then a reset.
  const double per_segment_s = std::min(days, 1.0) * day_s / 3.0;
  const auto ticks = [](double s) { return static_cast<std::uint64_t>(std::llround(s * 1000.0)); };
  std::vector<OperatorStep> script;
  for (int d = 0; d < whole_days; ++d) {
    OperatorStep load{Kind::kLoad, 0};
    load.kg = load_of_day(d);
    script.push_back(load);
    for (int k = 0; k < 3; ++k) {
      script.push_back({Kind::kEnable, 0});
      const bool trip = d == 3 && k == 1;
      script.push_back({trip ? Kind::kTrip : Kind::kStop, ticks(per_segment_s)});
      if (trip) script.push_back({Kind::kReset, 0});
    }
  }
  ehlc::io::service::MovesConfig moves;
  moves.start_m = served.start_m;
  ehlc::io::service::LocalServiceAxis axis(plant, moves, run.runtime.loop.period_ns, script);

  std::vector<Day> table;
  Day today;
  double sum_sq = 0.0;
  std::uint64_t counted = 0;
  ehlc::io::service::ServiceOptions o;
  o.state_dir = state;
  o.settle_ticks = 60'000;
  o.max_segments = static_cast<std::uint32_t>(3 * whole_days);
  const auto started = std::chrono::steady_clock::now();
  // Threads and descriptors while the segments run (between them the runtime's threads are
  // joined): the most seen each day, sampled every 200 ms.
  std::atomic<long> most_threads{0}, most_fds{0};
  std::atomic<bool> done{false};
  // One count of the descriptors at a time: each holds a handle on /proc/self/fd while it counts.
  std::mutex counting;
  const auto count_descriptors = [&counting] {
    const std::lock_guard<std::mutex> lock(counting);
    return descriptors();
  };
  const auto raise_to = [](std::atomic<long>& most, long v) {
    long seen = most.load();
    while (v > seen && !most.compare_exchange_weak(seen, v)) {
    }
  };
  std::thread sampler([&] {
    while (!done.load()) {
      raise_to(most_threads, status_kib("Threads:"));
      raise_to(most_fds, count_descriptors());
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  });
  o.on_segment = [&](const ehlc::io::service::SegmentReport& s) {
    sum_sq += s.rms_error_m * s.rms_error_m * static_cast<double>(s.counted);
    counted += s.counted;
    today.max_mm = std::max(today.max_mm, s.max_error_m * 1e3);
    ++today.segments;
    today.trips += ehlc::rt::is_fault(s.stop.cause) ? 1 : 0;
    today.version = s.total_versions;
    today.null_rules = s.null_rules;
    if ((s.index + 1) % 3 != 0) return;
    today.day = static_cast<int>(table.size()) + 1;
    today.load_kg = load_of_day(today.day - 1);
    today.rss_kib = status_kib("VmRSS:");
    today.heap_bytes = mallinfo2().uordblks;
    today.threads = most_threads.exchange(0);
    // Descriptors at the day's end, between segments: the checkpoint written and closed, nothing
    // in flight (the most seen while the segments ran counts a checkpoint being written, or the
    // sampler's own directory handle, now and then: reported beside, as the peak).
    today.fds = count_descriptors();
    today.fds_peak = most_fds.exchange(0);
    today.rms_mm = counted > 0 ? std::sqrt(sum_sq / static_cast<double>(counted)) * 1e3 : 0.0;
    table.push_back(today);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::printf(
        "day %d  load %.0f kg  RSS %ld KiB  heap %zu B  threads %ld  fds %ld (peak %ld)  settled error RMS %.3f mm "
        "(max %.3f)  model version %llu, %zu rules null  segments %d, trips %d  (%.0f s)\n",
        today.day, today.load_kg, today.rss_kib, today.heap_bytes, today.threads, today.fds, today.fds_peak,
        today.rms_mm, today.max_mm, static_cast<unsigned long long>(today.version), today.null_rules, today.segments,
        today.trips, wall);
    std::fflush(stdout);
    today = Day{};
    sum_sq = 0.0;
    counted = 0;
  };
  ehlc::io::StopFlag stop;
  ehlc::io::service::Liveness live;
  ehlc::io::service::ServiceStatus status;
  // The service's lines to a file, as journald would take them (not into memory: the heap's
  // growth is the service's alone).
  std::ofstream log(out_dir / "service.log");
  (void)ehlc::io::service::run_service(run, axis, o, stop, live, status, log);
  log.close();
  done = true;
  sampler.join();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (table.empty()) {
    std::cerr << "no whole day was run (" << (out_dir / "service.log").string() << ")\n";
    return 1;
  }

  nlohmann::json j = {{"days", nlohmann::json::array()},
                      {"simulated_s", static_cast<double>(axis.service_ticks()) * 1e-3},
                      {"wall_s", wall_s}};
  for (const Day& d : table) {
    j["days"].push_back({{"day", d.day},
                         {"load_kg", d.load_kg},
                         {"rss_kib", d.rss_kib},
                         {"heap_bytes", d.heap_bytes},
                         {"threads", d.threads},
                         {"fds", d.fds},
                         {"fds_peak", d.fds_peak},
                         {"settled_rms_mm", d.rms_mm},
                         {"max_mm", d.max_mm},
                         {"version", d.version},
                         {"null_rules", d.null_rules},
                         {"segments", d.segments},
                         {"trips", d.trips}});
  }
  const std::filesystem::path json_path = out_dir / "service-week.json";
  {
    std::ofstream f(out_dir / "service-week.json.tmp");
    f << j.dump(2) << "\n";
  }
  std::filesystem::rename(out_dir / "service-week.json.tmp", json_path);
  try {
    ehlc::io::run_plot_script(std::filesystem::path(EHLC_PLOT_DIR) / "service_week_figure.py", json_path);
  } catch (const std::exception& e) {
    std::cerr << "the plot was not drawn: " << e.what() << "\n";
  }

  const Day& first = table.front();
  const Day& last = table.back();
  bool threads_constant = true, fds_constant = true;
  for (const Day& d : table) {
    threads_constant = threads_constant && d.threads == first.threads;
    fds_constant = fds_constant && d.fds == first.fds;
  }
  std::printf(
      "the last day against the first: RSS %+ld KiB, heap %+lld B, threads %s, descriptors %s, settled error "
      "%+.3f mm\n",
      last.rss_kib - first.rss_kib, static_cast<long long>(last.heap_bytes) - static_cast<long long>(first.heap_bytes),
      threads_constant ? "constant" : "CHANGED", fds_constant ? "constant" : "CHANGED", last.rms_mm - first.rms_mm);
  std::printf("figure service_days %zu days\n", table.size());
  std::printf("figure service_rss_growth %ld KiB\n", last.rss_kib - first.rss_kib);
  std::printf("figure service_heap_growth %lld B\n",
              static_cast<long long>(last.heap_bytes) - static_cast<long long>(first.heap_bytes));
  std::printf("figure service_threads %ld threads\n", last.threads);
  std::printf("figure service_fds_growth %ld fds\n", last.fds - first.fds);
  std::printf("figure service_settled_error_first_day %.4f mm\n", first.rms_mm);
  std::printf("figure service_settled_error_last_day %.4f mm\n", last.rms_mm);
  // In % of the setpoints' half range (the moves' amplitude: the experiments' normalisation).
  const double amplitude_mm = 0.5 * (moves.max_m - moves.min_m) * 1e3;
  std::printf("figure service_settled_error_first_day_pct %.4f %%\n", 100.0 * first.rms_mm / amplitude_mm);
  std::printf("figure service_settled_error_last_day_pct %.4f %%\n", 100.0 * last.rms_mm / amplitude_mm);
  std::printf("figure service_settled_error_change %+.4f pp\n", 100.0 * (last.rms_mm - first.rms_mm) / amplitude_mm);
  std::printf("figure service_wall %.1f s\n", wall_s);
  return 0;
}

int main(int argc, char** argv) {
  try {
    return week(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "ehlc_bench_service: " << e.what() << "\n";
    return 1;
  }
}
