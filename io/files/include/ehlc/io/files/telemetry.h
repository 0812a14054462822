// Telemetry sinks for runs of the paper's controllers: the recorder that keeps one record per
// tick for the metrics, and the two CSV layouts, an experiment's telemetry.csv (documented in
// docs/scenarios.md) and the per-tick stream of `ehlc control --csv`.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <vector>

#include "ehlc/io/files/records.h"
#include "ehlc/plant/dead_zone.h"

namespace ehlc::io {

/// One slot per tick of a run, so that the metrics' windows stay on the ticks even when the
/// runtime drops records (only real-time pacing can: the fast thread never waits for telemetry).
class TelemetryRecorder {
 public:
  explicit TelemetryRecorder(std::uint64_t ticks) : ticks_(ticks), records_(ticks), received_(ticks, 0) {}

  /// Called from the runtime's record sink (its telemetry thread, or the caller's thread when
  /// single-threaded). Keeps the record of a tick within the run; returns whether it did.
  bool record_from_telemetry(const CompensationRecord& record) {
    if (record.tick >= ticks_) return false;
    records_[record.tick] = record;
    received_[record.tick] = 1;
    ++count_;
    return true;
  }

  /// Records kept so far: from the sink's thread during the run, from any after it.
  [[nodiscard]] std::uint64_t received() const noexcept { return count_; }
  /// After the run: the ticks whose record never came.
  [[nodiscard]] std::uint64_t lost() const noexcept { return ticks_ - count_; }
  /// After the run: every tick's record, a lost one holding the record before it (with its own
  /// tick number). Leaves no records behind; the counts stay.
  std::vector<CompensationRecord> take_filled();

 private:
  std::uint64_t ticks_;
  std::vector<CompensationRecord> records_;
  std::vector<std::uint8_t> received_;
  std::uint64_t count_ = 0;
};

/// telemetry.csv: every `every`-th record, time in seconds (tick x period_s), the error, and
/// whether the pump is inside the dead-zone `dz`. Throws std::runtime_error naming the file.
void write_telemetry_csv(const std::filesystem::path& path, const std::vector<CompensationRecord>& records,
                         double period_s, std::uint32_t every, const plant::DeadZone& dz);

/// `ehlc control --csv`: one row per record as it arrives, by tick number, into PATH.tmp-PID,
/// which finish() renames to PATH once it is complete and synced (text_file.h); not finished,
/// the temporary is removed and PATH left as it was.
class TickCsvWriter {
 public:
  /// Throws std::runtime_error naming the file when it cannot be written.
  explicit TickCsvWriter(const std::filesystem::path& path);
  TickCsvWriter(const TickCsvWriter&) = delete;
  TickCsvWriter& operator=(const TickCsvWriter&) = delete;
  TickCsvWriter(TickCsvWriter&&) = delete;
  TickCsvWriter& operator=(TickCsvWriter&&) = delete;
  ~TickCsvWriter();
  /// Called from the runtime's record sink, like TelemetryRecorder::record_from_telemetry.
  void write_from_telemetry(const CompensationRecord& record);
  /// After the run, from the thread that made it: flushes, syncs and renames the file; throws
  /// std::runtime_error "cannot write PATH: REASON" when any write failed.
  void finish();

 private:
  std::filesystem::path path_;
  std::filesystem::path tmp_;
  std::ofstream out_;
  bool finished_ = false;
};

}  // namespace ehlc::io
