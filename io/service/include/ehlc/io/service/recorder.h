// The service's telemetry on disk (`ehlc serve --record DIR`, service.h): every Nth tick of every
// segment, on a thread of its own at low priority, in rotating parts with a size cap and a
// count, the oldest removed. Memory and disk stay bounded however long the service runs.
//
//   DIR/part-NNNNNN/telemetry.csv   t_s (service time), segment, tick, state, y_ref_m, y_m, e_m,
//                                   v_m_s, omega_rad_s, omega_ref_rad_s, omega_comp_rad_s,
//                                   snapshot (the model version it ran)
//   DIR/part-NNNNNN/figure.json     the part's figure (position, error, pump speed), so that
//                                   `ehlc plot DIR` draws every part kept
//
// A part is closed and the next begun once it holds `part_bytes`; with `parts` parts on disk
// the oldest is removed first. The numbers go on across restarts. The telemetry thread hands
// each record over through a ring and never waits: a full ring drops the record (counted). A
// write that fails (a full disk, ENOSPC; a file size limit, EFBIG, with SIGXFSZ ignored) stops
// the recorder, says why once, and leaves the control alone.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "ehlc/io/files/records.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::io::service {

struct RecordingOptions {
  std::filesystem::path dir;             ///< empty: no recording
  std::uint32_t every_ticks = 10;        ///< one record in this many ticks
  std::uint64_t part_bytes = 64U << 20;  ///< a part's size cap
  std::size_t parts = 16;                ///< parts kept
};

/// What the recorder did so far.
struct RecorderStats {
  std::uint64_t written = 0;  ///< rows written
  std::uint64_t dropped = 0;  ///< records the ring had no room for
  std::uint64_t parts_begun = 0;
  std::uint64_t parts_removed = 0;
  bool failed = false;
  std::string error;  ///< why it stopped
};

class Recorder {
 public:
  /// Creates `o.dir` and the first part's folder (throws std::runtime_error naming it when it
  /// cannot), ignores SIGXFSZ, starts the thread.
  Recorder(const RecordingOptions& o, double period_s);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Telemetry thread: the record of `segment` (from 1) at `service_tick`, every_ticks-th only.
  void offer_from_telemetry(std::uint32_t segment, std::uint64_t service_tick, const CompensationRecord& r) noexcept;
  /// Any thread: what it did so far.
  [[nodiscard]] RecorderStats stats() const;
  /// The owner's thread: the rows handed over written, the thread stopped; what it did.
  RecorderStats finish();

 private:
  struct Row {
    std::uint64_t service_tick;
    std::uint64_t tick;
    std::uint64_t snapshot;
    std::uint32_t segment;
    rt::AxisState state;
    double y_ref, y, v, omega, omega_ref, omega_comp;
  };
  void loop();
  bool write(const Row& r);
  bool begin_part();
  void fail(const std::string& why);

  RecordingOptions o_;
  double period_s_;
  std::unique_ptr<rt::SpscRing<Row, 8192>> ring_;
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<bool> stopping_{false};
  std::FILE* file_ = nullptr;  // the recorder thread's
  std::uint64_t part_ = 0;     // its number
  std::uint64_t bytes_ = 0;    // in the part so far
  bool failed_ = false;        // the recorder thread's: stopped
  mutable std::mutex mutex_;   // stats_, between the recorder thread and readers
  RecorderStats stats_;
  std::thread thread_;
};

}  // namespace ehlc::io::service
