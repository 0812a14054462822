// latency.json (latency_bench.h's to_json): the machine, the settings, and per condition both
// programs' summaries, the ratios, the misses, every block and the merged wake-up histograms.
#include <algorithm>
#include <string>
#include <vector>

#include "ehlc/io/files/names.h"
#include "ehlc/io/tools/latency_bench.h"
#include "latency_dds.h"
#include "latency_load.h"
#include "latency_setup.h"

namespace ehlc::io::latency_bench {
namespace {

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

}  // namespace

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

}  // namespace ehlc::io::latency_bench
