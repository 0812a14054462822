// CheckpointSaver: the learner's latest snapshot through a triple buffer to a thread of normal
// priority that saves it, with its sidecar, every interval; load_checkpoint and check_resumed_model for --resume.
#include "ehlc/io/files/checkpoint.h"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/base/text_file.h"

namespace ehlc::io {
namespace {

constexpr int kSaverNice = 10;  // below the slow threads (nice 0): the disk waits, they do not

std::filesystem::path sidecar_of(const std::filesystem::path& path) {
  std::filesystem::path s = path;
  s += ".json";
  return s;
}

// The CRC-32 the format ends with (docs/rule-base-format.md), little-endian.
std::uint32_t crc_of(const std::vector<std::byte>& bytes) {
  std::uint32_t crc = 0;
  if (bytes.size() < 4) return crc;
  for (std::size_t i = 0; i < 4; ++i) {
    crc |= static_cast<std::uint32_t>(std::to_integer<std::uint8_t>(bytes[bytes.size() - 4 + i])) << (8 * i);
  }
  return crc;
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  (void)gmtime_r(&now, &tm);
  std::array<char, 32> buf{};
  const std::size_t n = std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return {buf.data(), n};
}

// The checkpoint thread's scheduling: normal (SCHED_OTHER, whatever its creator had), nice'd,
// pinned to `cpu` when given; each read back from the kernel.
rt::RealtimeReport lower_this_thread(int cpu) {
  rt::RealtimeReport r;
  const std::string who = "checkpoint thread: ";
  (void)pthread_setname_np(pthread_self(), "ehlc-checkpoint");
  sched_param normal{};
  normal.sched_priority = 0;
  const int err = pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  const int policy = sched_getscheduler(0);
  if (err == 0 && policy == SCHED_OTHER) {
    r.applied.push_back(who + "SCHED_OTHER (sched_getscheduler)");
  } else {
    r.not_applied.push_back(who + "SCHED_OTHER: the kernel reports policy " + std::to_string(policy));
  }
  const auto tid = static_cast<id_t>(::gettid());
  errno = 0;
  const int set = ::setpriority(PRIO_PROCESS, tid, kSaverNice);
  const int nice = ::getpriority(PRIO_PROCESS, tid);
  if (set == 0 && nice == kSaverNice) {
    r.applied.push_back(who + "nice " + std::to_string(kSaverNice) + " (getpriority)");
  } else {
    r.not_applied.push_back(who + "nice " + std::to_string(kSaverNice) + ": the kernel reports " +
                            std::to_string(nice));
  }
  if (cpu >= 0) {
    const rt::RealtimeReport pinned = rt::apply_realtime_to_this_thread(
        {.enabled = true, .fifo = false, .cpu = cpu, .prefault_stack_bytes = 0}, "checkpoint thread");
    r.applied.insert(r.applied.end(), pinned.applied.begin(), pinned.applied.end());
    r.not_applied.insert(r.not_applied.end(), pinned.not_applied.begin(), pinned.not_applied.end());
  }
  return r;
}

// Writes `bytes` to `tmp` and fsyncs it (as fuzzy::save_rule_base does); throws
// std::runtime_error "cannot write PATH: REASON".
void write_synced(const std::filesystem::path& tmp, const void* data, std::size_t size) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + tmp.string() + ": " + std::generic_category().message(errno));
  const auto* p = static_cast<const char*>(data);
  std::size_t done = 0;
  int error = 0;
  while (done < size && error == 0) {
    const ssize_t n = ::write(fd, p + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = n < 0 ? errno : ENOSPC;
    } else {
      done += static_cast<std::size_t>(n);
    }
  }
  if (error == 0 && ::fsync(fd) != 0) error = errno;
  if (::close(fd) != 0 && error == 0) error = errno;
  if (error != 0) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error("cannot write " + tmp.string() + ": " + std::generic_category().message(error));
  }
}

// The model and its sidecar, each the way fuzzy::save_rule_base writes a model (a temporary
// beside it, fsynced, renamed over it, the directory fsynced), with both temporaries complete
// before the first rename and the two renames back to back, the sidecar's first. A crash
// between those two system calls leaves the new sidecar beside the previous model, which the
// sidecar's `previous` record describes (CheckpointSaver::save): the pair describes itself
// whenever it is cut.
void write_pair(const std::filesystem::path& path, const std::vector<std::byte>& model, const std::string& side) {
  const std::filesystem::path side_path = sidecar_of(path);
  const std::filesystem::path model_tmp = temporary_name_of(path);
  const std::filesystem::path side_tmp = temporary_name_of(side_path);
  std::error_code ignored;
  write_synced(model_tmp, model.data(), model.size());
  try {
    write_synced(side_tmp, side.data(), side.size());
  } catch (...) {
    std::filesystem::remove(model_tmp, ignored);
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(side_tmp, side_path, ec);
  if (!ec) std::filesystem::rename(model_tmp, path, ec);
  if (ec) {
    std::filesystem::remove(model_tmp, ignored);
    std::filesystem::remove(side_tmp, ignored);
    throw std::runtime_error("cannot replace " + path.string() + ": " + ec.message());
  }
  sync_path(path.has_parent_path() ? path.parent_path() : std::filesystem::path("."));
}

// The file's bytes; empty when it cannot be read.
std::vector<std::byte> bytes_of(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::byte> bytes;
  for (std::istreambuf_iterator<char> it(in), end; it != end; ++it) bytes.push_back(static_cast<std::byte>(*it));
  return bytes;
}

// The sidecar's record of the model beside it: the sidecar itself (less its `previous`), or,
// after a save cut between its two renames, its `previous` record. Null when neither has the
// model's CRC-32 (a sidecar from elsewhere); throws nlohmann's exceptions for one unreadable.
nlohmann::json record_of(const nlohmann::json& side, std::uint32_t model_crc) {
  nlohmann::json current = side;
  current.erase("previous");
  if (current.at("model_crc32").get<std::uint32_t>() == model_crc) return current;
  if (side.contains("previous") && side.at("previous").at("model_crc32").get<std::uint32_t>() == model_crc) {
    return side.at("previous");
  }
  return nullptr;
}

}  // namespace

// ---------------------------------------------------------------- resuming

ResumedModel load_checkpoint(const std::filesystem::path& path) {
  ResumedModel r{fuzzy::load_rule_base(path), std::nullopt, {}};
  const std::filesystem::path side = sidecar_of(path);
  std::error_code ec;
  if (!std::filesystem::exists(side, ec)) return r;
  const std::vector<std::byte> bytes = bytes_of(path);
  try {
    const nlohmann::json side_json = nlohmann::json::parse(read_text_file(side, "checkpoint sidecar"));
    const nlohmann::json j = record_of(side_json, crc_of(bytes));
    if (j.is_null()) {
      r.note = side.string() + " describes another save of the model (its CRC-32 differs): ignored";
      return r;
    }
    CheckpointInfo info;
    info.run = j.at("run").get<std::string>();
    info.version = j.at("version").get<std::uint64_t>();
    info.activation_tick = j.at("activation_tick").get<std::uint64_t>();
    info.total_version = j.at("total_version").get<std::uint64_t>();
    info.saved_at = j.at("saved_at").get<std::string>();
    info.model_crc = j.at("model_crc32").get<std::uint32_t>();
    r.info = info;
  } catch (const std::exception& e) {
    r.note = side.string() + " unreadable, ignored: " + e.what();
  }
  return r;
}

void check_resumed_model(const fuzzy::RuleBase& model, const fuzzy::RuleBase& expected,
                         const control::CompensationLaw& law, const std::filesystem::path& file) {
  const auto refuse = [&](const std::string& why) {
    throw std::invalid_argument("--resume " + file.string() + ": " + why);
  };
  const auto names = [](const fuzzy::RuleBase& rb) {
    std::string s;
    for (const fuzzy::Partition& p : rb.inputs()) s += (s.empty() ? "" : ", ") + p.name();
    return rb.output_name() + "(" + s + ")";
  };
  if (model.input_count() != expected.input_count() || model.output_name() != expected.output_name()) {
    refuse("the model is " + names(model) + "; the run's compensator " + law.compensator_name() + " is " +
           names(expected));
  }
  for (std::size_t i = 0; i < model.input_count(); ++i) {
    if (model.input(i).name() != expected.input(i).name()) {
      refuse("the model is " + names(model) + "; the run's compensator " + law.compensator_name() + " is " +
             names(expected));
    }
  }
  try {
    law.check(model);
  } catch (const std::invalid_argument& e) {
    refuse(e.what());
  }
  const double bound = law.config().consequent_bound;
  for (const fuzzy::Rule& rule : model.rules()) {
    if (!rule.is_null() && !(std::abs(rule.consequent) <= bound)) {
      refuse("a rule concludes " + std::to_string(rule.consequent) + ", beyond the law's bound +-" +
             std::to_string(bound) + " (no batch learnt from it would be accepted)");
    }
  }
}

std::string describe_resume(const ResumedModel& r, const std::filesystem::path& path) {
  std::string s = "from " + path.string();
  if (r.info) {
    s += ": version " + std::to_string(r.info->version) + " of run '" + r.info->run + "' (" +
         std::to_string(r.info->total_version) + " in all), saved at " + r.info->saved_at;
  } else {
    s += r.note.empty() ? " (no sidecar: its version is not known)" : " (" + r.note + ")";
  }
  s += "; " + std::to_string(r.model.null_count()) + " of " + std::to_string(r.model.cell_count()) + " rules null";
  return s;
}

std::string describe(const CheckpointReport& r, double every_s) {
  std::ostringstream s;
  s << r.saves << " saves to " << r.path.string() << " (every " << every_s << " s), the last snapshot version "
    << r.last_version << ", " << r.offered << " offered";
  if (r.failures > 0) s << "; " << r.failures << " FAILED, the last: " << r.last_error;
  return s.str();
}

int checkpoint_cpu(const rt::RuntimeConfig& c) noexcept {
  return c.loop.mode == rt::Mode::kRealtime && c.threads.slow.enabled ? c.threads.slow.cpu : -1;
}

void throw_if_failed(const CheckpointReport& r) {
  if (r.failures > 0) throw std::runtime_error("cannot write checkpoint " + r.path.string() + ": " + r.last_error);
}

// ---------------------------------------------------------------- saving

CheckpointSaver::CheckpointSaver(const CheckpointOptions& options, std::string run, const fuzzy::RuleBase& initial,
                                 std::uint64_t versions_before, int cpu)
    : options_(options),
      run_(std::move(run)),
      versions_before_(versions_before),
      cpu_(cpu),
      slots_{{{initial, {}}, {initial, {}}, {initial, {}}}} {
  if (!(options_.every_s > 0) || !std::isfinite(options_.every_s)) {
    throw std::invalid_argument("--checkpoint-every must be a positive number of seconds");
  }
  report_.path = options_.path;
  // A pair already there (a --resume from the same path, a run before): the record of its model,
  // the `previous` of the first save.
  try {
    std::error_code ec;
    if (std::filesystem::exists(sidecar_of(options_.path), ec)) {
      const nlohmann::json side =
          nlohmann::json::parse(read_text_file(sidecar_of(options_.path), "checkpoint sidecar"));
      const nlohmann::json record = record_of(side, crc_of(bytes_of(options_.path)));
      if (!record.is_null()) on_disk_record_ = record.dump();
    }
  } catch (const std::exception&) {
    // unreadable: the first save has no `previous`, and only a crash within it shows that
  }
  slots_[front_].info.version = 0;
  save(slots_[front_]);  // the starting model: the path proven writable before the first tick
  if (report_.failures > 0) throw std::runtime_error("cannot write checkpoint: " + report_.last_error);
  thread_ = std::thread([this] { saver_loop(); });
}

CheckpointSaver::~CheckpointSaver() {
  if (thread_.joinable()) (void)finish();
}

void CheckpointSaver::offer_from_learner(const rt::SnapshotInfo& info, const fuzzy::RuleBase& model) noexcept {
  Slot& slot = slots_[back_];
  slot.model = model;  // same shape as the slot's: a copy into its storage, no allocation
  slot.info = info;
  // acq_rel: release the slot's contents to the saver's acquire in save_newest; acquire the
  // slot handed back, which the saver released when it exchanged it away.
  back_ = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & 3U;
  offered_.fetch_add(1, std::memory_order_relaxed);  // a count for the report only
}

rt::SnapshotSink<fuzzy::RuleBase> CheckpointSaver::observer(rt::SnapshotSink<fuzzy::RuleBase> next) {
  return [this, next = std::move(next)](const rt::SnapshotInfo& info, const fuzzy::RuleBase& model) {
    if (next) next(info, model);
    offer_from_learner(info, model);
  };
}

void CheckpointSaver::saver_loop() {
  report_.thread = lower_this_thread(cpu_);
  tid_.store(static_cast<long>(::gettid()), std::memory_order_release);  // release: for thread_tid()
  const auto interval =
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(options_.every_s));
  auto deadline = std::chrono::steady_clock::now() + interval;
  std::unique_lock lock(wake_mutex_);
  while (!stopping_) {
    if (wake_.wait_until(lock, deadline, [this] { return stopping_; })) break;
    lock.unlock();
    save_newest();
    lock.lock();
    // A save longer than the interval: the next one an interval after it, not a burst.
    deadline = std::max(deadline + interval, std::chrono::steady_clock::now());
  }
  lock.unlock();
  save_newest();  // the run has ended: its last snapshot
}

void CheckpointSaver::save_newest() {
  // acquire: the learner's slot contents (its acq_rel exchange); release: our old front, read.
  if ((middle_.load(std::memory_order_acquire) & kFresh) != 0) {
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & 3U;
  }
  const Slot& slot = slots_[front_];
  if (saved_any_ && slot.info.version == saved_version_) return;  // nothing new since
  if (!saved_any_ && slot.info.version == 0) return;              // the starting model, saved
  save(slot);
  saved_any_ = true;
  saved_version_ = slot.info.version;
}

void CheckpointSaver::save(const Slot& slot) {
  try {
    const std::vector<std::byte> bytes = fuzzy::serialize(slot.model);
    const nlohmann::json record = {
        {"format", "ehlc checkpoint 1"},         {"model", options_.path.filename().string()},
        {"model_crc32", crc_of(bytes)},          {"run", run_},
        {"version", slot.info.version},          {"activation_tick", slot.info.activation_tick},
        {"accepted", slot.info.accepted},        {"total_version", versions_before_ + slot.info.version},
        {"null_rules", slot.model.null_count()}, {"cells", slot.model.cell_count()},
        {"saved_at", utc_now_iso8601()}};
    nlohmann::json side = record;
    if (!on_disk_record_.empty()) side["previous"] = nlohmann::json::parse(on_disk_record_);
    write_pair(options_.path, bytes, side.dump(2) + "\n");
    on_disk_record_ = record.dump();
    ++report_.saves;
    report_.last_version = slot.info.version;
    report_.saved_on_tid = static_cast<long>(::gettid());
  } catch (const std::exception& e) {
    ++report_.failures;
    report_.last_error = e.what();
  }
}

CheckpointReport CheckpointSaver::finish() {
  {
    const std::lock_guard lock(wake_mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
  report_.offered = offered_.load(std::memory_order_relaxed);
  return report_;
}

}  // namespace ehlc::io
