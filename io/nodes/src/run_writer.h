// Private to io/nodes: the recorder's writer thread (`ehlc record`, nodes/recorder.h), which
// turns each ended run into the files the offline run writes, and the report both of the
// recorder's threads print to.
#pragma once

#include <condition_variable>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>

#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/nodes/recorder.h"

namespace ehlc::io::dds::recording {

// The lines of one thread's report, printed whole: the DDS loop and the writer both report.
class Log {
 public:
  explicit Log(std::ostream& out) : out_(out) {}
  void print(const std::string& text) {
    const std::lock_guard<std::mutex> lock(mutex_);
    out_ << text << std::flush;
  }

 private:
  std::ostream& out_;
  std::mutex mutex_;
};

// A description's scenario, read and planned as the controller read it (run_writer.cpp).
struct Scenario;

// Turns the ended runs into their files, one after the other, on a thread of its own.
class RunWriter {
 public:
  /// Writes into `dir`, the staging directory of o.out_dir (output_dir.h); messages name o.out_dir.
  RunWriter(const RecordOptions& o, std::filesystem::path dir, Log& log);
  RunWriter(const RunWriter&) = delete;
  RunWriter& operator=(const RunWriter&) = delete;
  ~RunWriter();

  void push(RecordedRun r);

  /// Writes what is queued and ends the thread; false when a run could not be written.
  bool finish();

 private:
  void loop();
  Scenario& scenario_for(const RunInfo& d, std::ostream& out);
  void write(const RecordedRun& r, std::ostream& out);
  static void report_recording(const RecordedRun& r, const SampleCounts& c, const detail::json& j, std::ostream& out);

  const RecordOptions& o_;
  const std::filesystem::path dir_;
  Log& log_;
  std::unique_ptr<Scenario> scenario_;  // the writer thread's
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<RecordedRun> queue_;
  bool closing_ = false;
  bool failed_ = false;  // the writer thread's until it is joined
  std::thread thread_;   // last: starts once the rest is there
};

}  // namespace ehlc::io::dds::recording
