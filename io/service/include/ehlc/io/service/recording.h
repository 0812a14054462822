// The reader of a service's recording (recorder.h's DIR/part-NNNNNN/telemetry.csv): every part
// kept, in order, reduced as it is read to one summary per segment (memory in the segments, not
// the rows), and its table. `ehlc results --from DIR` prints it when DIR is a recording.
//
// A segment is known by the service's life and its number: the numbers start at 1 again when
// the service restarts (its time too), so a segment number that goes back, or a time that goes
// back, begins the next life. The error counts the rows recorded while the axis was running
// (a lost sensor's, NaN, left out), as the service's own segment line counts its ticks
// (service.h's SegmentTally; `ehlc serve` counts from the first running tick): recorded every
// tick with none dropped, the two count the same rows. "Settled" counts those from `settle_s`
// after the segment's first running row, as the tally does with ServiceOptions::settle_ticks.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

namespace ehlc::io::service {

struct RecordedSegment {
  std::uint32_t life = 1;     ///< the service's start it was of, from 1
  std::uint32_t segment = 0;  ///< its number in that life, from 1
  double from_s = 0.0;        ///< service time of its first row and its last
  double to_s = 0.0;
  std::uint64_t first_tick = 0;  ///< the segment's ticks of those rows
  std::uint64_t last_tick = 0;
  std::uint64_t rows = 0;
  std::uint64_t running = 0;  ///< rows while the axis ran (the error's)
  double sum_sq_m2 = 0.0;     ///< of those rows' error
  double max_error_m = 0.0;
  std::uint64_t first_running_tick = 0;  ///< the first running row's tick (the settling's start)
  std::uint64_t settled = 0;             ///< running rows from settle_s after the first
  double settled_sum_sq_m2 = 0.0;
  double settled_max_m = 0.0;
  std::uint64_t first_version = 0;  ///< the model versions it ran, first and last
  std::uint64_t last_version = 0;
  std::string last_state;  ///< the state of its last row

  [[nodiscard]] double rms_error_m() const noexcept;
  [[nodiscard]] double settled_rms_m() const noexcept;  ///< 0 when no row settled
};

struct Recording {
  std::filesystem::path dir;
  std::vector<std::uint64_t> parts;  ///< the part numbers read, in order
  std::uint64_t rows = 0;
  double settle_s = 60.0;
  std::vector<RecordedSegment> segments;
  std::vector<std::string> notes;  ///< what was left out, and why (a last line cut short)
};

/// Whether `dir` holds a recording's parts (part-NNNNNN folders with a telemetry.csv).
[[nodiscard]] bool is_recording(const std::filesystem::path& dir);

/// Reads every part of the recording in `dir`. Throws ConfigError naming the file and its line
/// when a line is not a row of the recorder's layout (a last line without its newline, as a stop
/// or a full disk leaves it, is left out and noted instead), or when there is no part.
Recording read_recording(const std::filesystem::path& dir, double settle_s = 60.0);

/// The recording's segments as a Markdown table, with what was left out.
void write_recording_table(const Recording& r, std::ostream& md);

}  // namespace ehlc::io::service
