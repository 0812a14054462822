// The service's rotating recorder (recorder.h).
#include "ehlc/io/service/recorder.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <regex>
#include <stdexcept>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "ehlc/io/base/text_file.h"
#include "ehlc/rt/realtime_setup.h"

namespace ehlc::io::service {
namespace {

constexpr int kRecorderNice = 10;  // below the slow threads, as the checkpoint's

std::vector<std::pair<std::uint64_t, std::filesystem::path>> parts_in(const std::filesystem::path& dir) {
  static const std::regex name(R"(part-([0-9]{6,}))");
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> found;
  std::error_code ec;
  for (const std::filesystem::directory_entry& e : std::filesystem::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string n = e.path().filename().string();
    if (e.is_directory() && std::regex_match(n, m, name)) found.emplace_back(std::stoull(m[1].str()), e.path());
  }
  std::sort(found.begin(), found.end());
  return found;
}

std::filesystem::path part_dir(const std::filesystem::path& dir, std::uint64_t n) {
  char name[32];
  (void)std::snprintf(name, sizeof name, "part-%06llu", static_cast<unsigned long long>(n));
  return dir / name;
}

// The part's figure: what `ehlc plot` draws (io/plots/experiment_figure.py).
nlohmann::json figure_of(std::uint64_t part) {
  const auto series = [](const char* column, const char* label, double scale) {
    return nlohmann::json{{"column", column}, {"label", label}, {"scale", scale}, {"style", "solid"}};
  };
  return {{"title", "ehlc serve: the recording's part " + std::to_string(part)},
          {"csv", "telemetry.csv"},
          {"png", "figure.png"},
          {"events", nlohmann::json::array()},
          {"x", {{"column", "t_s"}, {"label", "service time [s]"}}},
          {"panels",
           {{{"ylabel", "position [mm]"}, {"series", {series("y_ref_m", "y_ref", 1000.0), series("y_m", "y", 1000.0)}}},
            {{"ylabel", "error y_ref - y [mm]"}, {"series", {series("e_m", "error", 1000.0)}}},
            {{"ylabel", "pump speed [rad/s]"},
             {"series", {series("omega_rad_s", "omega", 1.0), series("omega_ref_rad_s", "omega_ref", 1.0)}}}}}};
}

}  // namespace

Recorder::Recorder(const RecordingOptions& o, double period_s)
    : o_(o), period_s_(period_s), ring_(std::make_unique<rt::SpscRing<Row, 8192>>()) {
  if (o_.every_ticks == 0) throw std::invalid_argument("--record-every: at least 1");
  if (o_.parts == 0) throw std::invalid_argument("--record-parts: at least 1");
  std::error_code ec;
  std::filesystem::create_directories(o_.dir, ec);
  if (ec || !std::filesystem::is_directory(o_.dir)) {
    throw std::runtime_error("recording directory " + o_.dir.string() + ": cannot create it" +
                             (ec ? ": " + ec.message() : std::string(" (not a directory)")));
  }
  // Over a file size limit, write() fails with EFBIG instead of the process being killed.
  (void)std::signal(SIGXFSZ, SIG_IGN);
  const auto found = parts_in(o_.dir);
  part_ = found.empty() ? 0 : found.back().first;
  thread_ = std::thread([this] { loop(); });
  (void)rt::name_thread(thread_, "ehlc-recorder");
}

Recorder::~Recorder() { (void)finish(); }

RecorderStats Recorder::finish() {
  stopping_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  return stats();
}

void Recorder::offer_from_telemetry(std::uint32_t segment, std::uint64_t service_tick,
                                    const CompensationRecord& r) noexcept {
  if (service_tick % o_.every_ticks != 0) return;
  const control::CompensationSample& s = r.sample;
  const Row row{service_tick, r.tick,        r.model_version,           segment,           r.state, s.y_ref_m, s.y_m,
                s.v_m_s,      s.omega_rad_s, r.command.omega_ref_rad_s, s.omega_comp_rad_s};
  if (!ring_->try_push(row)) dropped_.fetch_add(1, std::memory_order_relaxed);
}

RecorderStats Recorder::stats() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  RecorderStats s = stats_;
  s.dropped = dropped_.load(std::memory_order_relaxed);
  return s;
}

void Recorder::fail(const std::string& why) {
  failed_ = true;
  const std::lock_guard<std::mutex> lock(mutex_);
  stats_.failed = true;
  stats_.error = why;
}

bool Recorder::begin_part() {
  if (file_ != nullptr) {
    const bool bad = std::fflush(file_) != 0 || std::ferror(file_) != 0;
    const int err = errno;
    (void)std::fclose(file_);
    file_ = nullptr;
    if (bad) {
      fail("part " + std::to_string(part_) + ": " + std::generic_category().message(err));
      return false;
    }
  }
  // Room first: the oldest parts removed until one more fits the count.
  auto found = parts_in(o_.dir);
  while (found.size() + 1 > o_.parts) {
    std::error_code ec;
    std::filesystem::remove_all(found.front().second, ec);
    found.erase(found.begin());
    const std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.parts_removed;
  }
  ++part_;
  const std::filesystem::path dir = part_dir(o_.dir, part_);
  try {
    std::filesystem::create_directories(dir);
    write_file_atomically(dir / "figure.json", [&](std::ostream& f) { f << figure_of(part_).dump(2) << "\n"; });
  } catch (const std::exception& e) {
    fail(std::string("part ") + std::to_string(part_) + ": " + e.what());
    return false;
  }
  const std::filesystem::path csv = dir / "telemetry.csv";
  file_ = std::fopen(csv.c_str(), "w");
  if (file_ == nullptr) {
    fail(csv.string() + ": " + std::generic_category().message(errno));
    return false;
  }
  const int n = std::fprintf(file_,
                             "t_s,segment,tick,state,y_ref_m,y_m,e_m,v_m_s,omega_rad_s,omega_ref_rad_s,"
                             "omega_comp_rad_s,snapshot\n");
  bytes_ = n > 0 ? static_cast<std::uint64_t>(n) : 0;
  const std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.parts_begun;
  return true;
}

bool Recorder::write(const Row& r) {
  if (file_ == nullptr || bytes_ >= o_.part_bytes) {
    if (!begin_part()) return false;
  }
  const int n =
      std::fprintf(file_, "%.6f,%u,%llu,%s,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%llu\n",
                   static_cast<double>(r.service_tick) * period_s_, r.segment, static_cast<unsigned long long>(r.tick),
                   rt::axis_state_name(r.state), r.y_ref, r.y, r.y_ref - r.y, r.v, r.omega, r.omega_ref, r.omega_comp,
                   static_cast<unsigned long long>(r.snapshot));
  if (n < 0 || std::ferror(file_) != 0) {
    fail("part " + std::to_string(part_) + ": " + std::generic_category().message(errno));
    return false;
  }
  bytes_ += static_cast<std::uint64_t>(n);
  const std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.written;
  return true;
}

void Recorder::loop() {
  (void)setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), kRecorderNice);
  for (;;) {
    const bool stopping = stopping_.load(std::memory_order_acquire);  // before the last drain
    bool any = false;
    while (const std::optional<Row> r = ring_->try_pop()) {
      any = true;
      if (!failed_) (void)write(*r);  // failed: the rest are dropped, the ring drained
    }
    if (file_ != nullptr && !failed_ && (any || stopping)) {
      // Each batch on disk: a full disk is found here at the latest.
      if (std::fflush(file_) != 0) {
        fail("part " + std::to_string(part_) + ": " + std::generic_category().message(errno));
        (void)std::fclose(file_);
        file_ = nullptr;
      }
    }
    if (stopping) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (file_ != nullptr) (void)std::fclose(file_);
  file_ = nullptr;
}

}  // namespace ehlc::io::service
