// The parts of a recording (nodes/recorder.h): a telemetry sample as its tick record, the
// samples counted against the run's ticks, and the runtime's result as far as the recording
// tells it.
#include "ehlc/io/nodes/recorder.h"

#include <algorithm>
#include <cstdint>
#include <optional>
#include <vector>

#include "ehlc/rt/command_hash.h"

namespace ehlc::io::dds {

CompensationRecord to_record(const ehlc_ControllerTelemetry& t) noexcept {
  CompensationRecord r;
  r.tick = t.tick;
  r.model_version = t.model_version;
  r.command.omega_ref_rad_s = t.command_rad_s;
  r.command.mode = static_cast<control::CommandMode>(t.command_mode);
  r.state = static_cast<rt::AxisState>(t.axis_state);
  r.skipped_before = t.skipped_before;
  control::CompensationSample& s = r.sample;
  s.y_ref_m = t.reference_m;
  s.y_cmd_m = t.position_command_m;
  s.y_m = t.position_m;
  s.v_m_s = t.velocity_m_s;
  s.omega_rad_s = t.motor_speed_rad_s;
  s.load_pressure_pa = t.load_pressure_pa;
  s.omega_p_rad_s = t.regulator_rad_s;
  s.omega_comp_rad_s = t.compensation_rad_s;
  s.omega_ref_rad_s = t.command_rad_s;
  s.null_weight = t.null_weight;
  s.v_asked_m_s = t.asked_velocity_m_s;
  return r;
}

SampleCounts count_samples(const std::vector<CompensationRecord>& samples, std::uint64_t ticks) {
  std::vector<std::uint8_t> seen(ticks, 0);
  SampleCounts c;
  std::optional<std::uint64_t> stride;
  std::optional<std::uint64_t> previous;  // the last distinct tick, in tick order
  for (const CompensationRecord& r : samples) {
    if (r.tick >= ticks || seen[r.tick] != 0) continue;
    seen[r.tick] = 1;
    ++c.samples;
  }
  for (std::uint64_t t = 0; t < ticks; ++t) {
    if (seen[t] == 0) continue;
    if (previous && (!stride || t - *previous < *stride)) stride = t - *previous;
    previous = t;
  }
  c.stride = stride.value_or(1);
  c.expected = (ticks + c.stride - 1) / c.stride;
  c.gaps = c.expected > c.samples ? c.expected - c.samples : 0;
  // Gaps before a sample that says ticks were skipped since the one before it: each skipped
  // tick explains at most one missing sample (the skips need not be in one run: ticks 20 and 30
  // skipped apart, with every 10th tick published, are two samples missing and two ticks).
  std::vector<std::uint64_t> skipped_before(ticks, 0);
  for (const CompensationRecord& r : samples) {
    if (r.tick < ticks) skipped_before[r.tick] = r.skipped_before;
  }
  previous.reset();
  for (std::uint64_t t = 0; t < ticks; ++t) {
    if (seen[t] == 0) continue;
    const std::uint64_t from = previous ? *previous : 0;
    const std::uint64_t missing = t > from ? (t - from - 1) / c.stride : 0;
    const std::uint64_t covered = skipped_before[t];
    c.skipped += missing < covered ? missing : covered;
    previous = t;
  }
  if (c.skipped > c.gaps) c.skipped = c.gaps;
  c.lost = c.gaps - c.skipped;
  return c;
}

CompensationResult result_of(const RecordedRun& r, const fuzzy::RuleBase& initial, std::uint64_t ticks) {
  CompensationResult result(initial);
  std::vector<CompensationRecord> by_tick(ticks);
  std::vector<std::uint8_t> seen(ticks, 0);
  for (const CompensationRecord& s : r.samples) {
    if (s.tick < ticks) {
      by_tick[s.tick] = s;
      seen[s.tick] = 1;
    }
  }
  if (std::all_of(seen.begin(), seen.end(), [](std::uint8_t b) { return b != 0; })) {
    // Every tick came, the last one running: the run went to its end (the stop after it is the
    // controller's business; its events tell it).
    if (ticks > 0 && by_tick.back().state == rt::AxisState::kRunning) result.stop.cause = rt::StopCause::kDone;
    rt::CommandHash hash;
    for (const CompensationRecord& s : by_tick) hash.add(s.command.omega_ref_rad_s);
    result.command_hash = hash.value();
  }
  std::uint64_t version = 0;  // the initial model's
  for (const ehlc_RuleBaseInfo& b : r.rule_bases) {
    ++result.snapshots_published;
    if (b.activation_tick < ticks) ++result.stats.snapshots_applied;
    if (b.version == version) ++result.snapshots_rejected;  // a refused batch republishes the last version
    version = b.version;
  }
  if (r.statistics) {
    result.stats.late_snapshots = r.statistics->late_snapshots;
    result.stats.overruns = r.statistics->overruns;
    result.stats.sensor_misses = r.statistics->sensor_misses;
  }
  result.stats.ticks = ticks;
  return result;
}

}  // namespace ehlc::io::dds
