// Checkpoints of a long run's learning (`--checkpoint PATH`, `--resume PATH`): the last
// published snapshot saved every interval by a low-priority thread of its own, so that a crash
// loses at most one interval of learning, and a later run that starts its compensator from it.
//
//   learner thread (the snapshots observer)     checkpoint thread (SCHED_OTHER, nice 10; CPU 0
//   offer_from_learner: copy the model into     with the slow threads when the run is placed)
//   the free slot of a triple buffer, then      every interval, and once at the end: take the
//   one atomic exchange; never waits, never     newest slot if it is newer than the last saved,
//   locks, no file I/O, no allocation once      save it (fuzzy::save_rule_base: a temporary,
//   the slots have the model's shape           fsync, rename, the directory fsynced, as
//                                               fuzzy::save_rule_base does), with its sidecar
//                                               PATH.json: both temporaries complete first,
//                                               then the two renames back to back
//
// The learner's timing does not depend on the saver: a slow disk makes the saver skip
// snapshots (it saves the newest), never the learner wait. What a checkpoint holds is the model
// and which snapshot it was (the run, its version and activation tick, the versions learnt
// before it by the runs it resumed); not the plant's state: a resumed run starts a fresh run of
// its scenario (from rest, tick 0) with that model as its compensator, and is not bit-identical
// to a run that was never interrupted.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "ehlc/control/compensation.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/result.h"

namespace ehlc::io {

/// The command line's checkpoint options (`ehlc control`, `ehlc run`).
struct CheckpointOptions {
  std::filesystem::path path;    ///< empty: no checkpoints
  double every_s = 10.0;         ///< wall-clock seconds between saves
  std::filesystem::path resume;  ///< empty: the run's own starting model
  [[nodiscard]] bool saving() const noexcept { return !path.empty(); }
  [[nodiscard]] bool resuming() const noexcept { return !resume.empty(); }
};

/// What a checkpoint's sidecar (PATH.json) says of the model beside it.
struct CheckpointInfo {
  std::string run;                    ///< the run that saved it
  std::uint64_t version = 0;          ///< the snapshot's version in that run (0: its starting model)
  std::uint64_t activation_tick = 0;  ///< the tick that run applied it from
  std::uint64_t total_version = 0;    ///< version plus the versions of the runs it resumed
  std::string saved_at;               ///< UTC, ISO 8601
  std::uint32_t model_crc = 0;        ///< the model file's CRC-32 (its last four bytes)
};

/// A model to resume from, and what its sidecar says.
struct ResumedModel {
  fuzzy::RuleBase model;
  std::optional<CheckpointInfo> info;  ///< none: no sidecar, or one that describes another save
  std::string note;                    ///< why `info` is empty, when a sidecar was there
};

/// Loads PATH (the model) and PATH.json (its sidecar, if any). Throws std::runtime_error naming
/// the file when the model cannot be read. The sidecar's record is its own, or, when a save was
/// cut between its two renames (the sidecar's first), its `previous` record, the one with the
/// model's CRC-32; a sidecar with neither (one from elsewhere) is ignored, and `note` says so.
ResumedModel load_checkpoint(const std::filesystem::path& path);

/// Refuses (std::invalid_argument naming `file`) a model that does not fit the run whose
/// starting model is `expected`: another number of inputs, other input or output names, or a
/// rule beyond the law's consequent bound, which would refuse every batch learnt from it.
void check_resumed_model(const fuzzy::RuleBase& model, const fuzzy::RuleBase& expected,
                         const control::CompensationLaw& law, const std::filesystem::path& file);

/// What a saver did, when it finished.
struct CheckpointReport {
  std::filesystem::path path;
  std::uint64_t offered = 0;       ///< snapshots the learner handed over
  std::uint64_t saves = 0;         ///< files written (the starting model's included)
  std::uint64_t failures = 0;      ///< saves that failed
  std::uint64_t last_version = 0;  ///< the snapshot version last saved
  std::string last_error;          ///< the last failure's message
  long saved_on_tid = 0;           ///< the kernel thread id of the last save (tests)
  rt::RealtimeReport thread;       ///< the checkpoint thread's scheduling, as the kernel reads it
};

/// Saves the last snapshot offered every `every_s` seconds, on a thread of its own.
///
/// Thread rules: the constructor, finish() and the destructor on the run's (caller's) thread;
/// offer_from_learner() on one thread at a time (the learner's, through observer()).
class CheckpointSaver {
 public:
  /// Saves `initial` at once as version 0 (on the caller's thread, before the run's first
  /// tick: an unwritable path is an error before anything runs; throws std::runtime_error),
  /// then starts the thread. `cpu` >= 0 pins it there (the slow threads' CPU under --rt).
  CheckpointSaver(const CheckpointOptions& options, std::string run, const fuzzy::RuleBase& initial,
                  std::uint64_t versions_before, int cpu);
  ~CheckpointSaver();
  CheckpointSaver(const CheckpointSaver&) = delete;
  CheckpointSaver& operator=(const CheckpointSaver&) = delete;

  /// Learner thread: hands the snapshot over without waiting. Copies the model into a slot
  /// (no allocation once the slot has the model's shape) and publishes it with one atomic
  /// exchange; a snapshot the saver has not taken yet is replaced by the newer one.
  void offer_from_learner(const rt::SnapshotInfo& info, const fuzzy::RuleBase& model) noexcept;

  /// `next` (may be empty) and then the offer: the runtime's snapshots observer.
  [[nodiscard]] rt::SnapshotSink<fuzzy::RuleBase> observer(rt::SnapshotSink<fuzzy::RuleBase> next = {});

  /// After the run: saves the newest snapshot if not yet saved, stops the thread, and reports.
  CheckpointReport finish();

  /// For tests: the checkpoint thread's kernel thread id (0 before it started).
  [[nodiscard]] long thread_tid() const noexcept { return tid_.load(std::memory_order_acquire); }

 private:
  struct Slot {
    fuzzy::RuleBase model;
    rt::SnapshotInfo info;
  };
  void saver_loop();
  void save_newest();
  void save(const Slot& slot);

  CheckpointOptions options_;
  std::string run_;
  std::uint64_t versions_before_ = 0;
  int cpu_ = -1;
  // A triple buffer: the learner fills slots_[back_] and exchanges it with the middle; the
  // saver exchanges its front with a fresh middle. kFresh marks a middle not yet taken.
  static constexpr std::uint32_t kFresh = 4;
  std::array<Slot, 3> slots_;
  std::uint32_t back_ = 0;                // the learner's
  std::atomic<std::uint32_t> middle_{1};  // index | kFresh
  std::uint32_t front_ = 2;               // the saver's
  std::atomic<std::uint64_t> offered_{0};
  std::uint64_t saved_version_ = 0;  // the saver's (and finish's, once it is joined)
  bool saved_any_ = false;
  std::string on_disk_record_;  // the saver's: the JSON record of the model now at the path, if known
  CheckpointReport report_;
  std::mutex wake_mutex_;  // the caller and the saver only: the learner never takes it
  std::condition_variable wake_;
  bool stopping_ = false;
  std::atomic<long> tid_{0};
  std::thread thread_;
};

/// "from PATH: version V of run 'R' (T in all), saved at S; N of M rules null", or what is
/// not known of it.
std::string describe_resume(const ResumedModel& resumed, const std::filesystem::path& path);

/// "N saves to PATH (every S s), the last snapshot version V", and the failures with the last error.
std::string describe(const CheckpointReport& report, double every_s);

/// The CPU the saver joins: the slow threads' when the run places its threads (kRealtime
/// with a placement, as --rt sets), else -1 (not pinned).
int checkpoint_cpu(const rt::RuntimeConfig& config) noexcept;

/// A checkpoint that failed to save is an error of the command (exit 1), once its other outputs
/// are written: throws std::runtime_error "cannot write checkpoint PATH: REASON".
void throw_if_failed(const CheckpointReport& report);

}  // namespace ehlc::io
