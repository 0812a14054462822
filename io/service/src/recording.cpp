// The reader of a service's recording (recording.h).
#include "ehlc/io/service/recording.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <regex>
#include <sstream>
#include <string_view>
#include <system_error>

#include "ehlc/io/base/config.h"

namespace ehlc::io::service {
namespace {

constexpr const char* kHeader =
    "t_s,segment,tick,state,y_ref_m,y_m,e_m,v_m_s,omega_rad_s,omega_ref_rad_s,omega_comp_rad_s,snapshot";
constexpr std::size_t kColumns = 12;

std::vector<std::pair<std::uint64_t, std::filesystem::path>> recorded_parts(const std::filesystem::path& dir) {
  static const std::regex name(R"(part-([0-9]{6,}))");
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> found;
  std::error_code ec;
  for (const std::filesystem::directory_entry& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (e.is_directory() && std::regex_match(n, name) && std::filesystem::is_regular_file(e.path() / "telemetry.csv"))
      found.emplace_back(std::stoull(n.substr(5)), e.path() / "telemetry.csv");
  }
  std::sort(found.begin(), found.end());
  return found;
}

// One row of the recorder's layout, parsed.
struct Row {
  double t_s = 0.0;
  std::uint32_t segment = 0;
  std::uint64_t tick = 0;
  std::string_view state;
  double e_m = 0.0;
  std::uint64_t snapshot = 0;
};

bool parse_double(std::string_view f, double& v) {
  const std::string s(f);  // strtod: from_chars of doubles is not in every libstdc++ this builds with
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);  // a subnormal's ERANGE is still the value written
  return !s.empty() && end == s.c_str() + s.size();
}

template <typename T>
bool parse_unsigned(std::string_view f, T& v) {
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
  return ec == std::errc() && end == f.data() + f.size();
}

// The row of `line`, or the name of its first field that is not what the layout says.
const char* parse_row(std::string_view line, Row& r) {
  std::array<std::string_view, kColumns> f;
  std::size_t n = 0;
  while (n < kColumns) {
    const std::size_t comma = line.find(',');
    f[n++] = line.substr(0, comma);
    if (comma == std::string_view::npos) break;
    line.remove_prefix(comma + 1);
    if (n == kColumns) return "the columns (more than 12)";
  }
  if (n != kColumns) return "the columns (fewer than 12)";
  double unused = 0.0;
  if (!parse_double(f[0], r.t_s) || !(r.t_s >= 0.0)) return "t_s";
  if (!parse_unsigned(f[1], r.segment) || r.segment == 0) return "segment";
  if (!parse_unsigned(f[2], r.tick)) return "tick";
  r.state = f[3];
  static constexpr std::array<std::string_view, 7> kStates = {"disabled", "enabling", "running", "stopping",
                                                              "holding",  "braking",  "faulted"};
  if (std::find(kStates.begin(), kStates.end(), r.state) == kStates.end()) return "state";
  for (std::size_t i : {4U, 5U, 7U, 8U, 9U, 10U}) {
    if (!parse_double(f[i], unused)) return "a signal (y_ref_m .. omega_comp_rad_s)";
  }
  if (!parse_double(f[6], r.e_m)) return "e_m";
  if (!parse_unsigned(f[11], r.snapshot)) return "snapshot";
  return nullptr;
}

std::string millimetres(double m) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3) << m * 1000.0 << " mm";
  return o.str();
}

}  // namespace

double RecordedSegment::rms_error_m() const noexcept {
  return running == 0 ? 0.0 : std::sqrt(sum_sq_m2 / static_cast<double>(running));
}

double RecordedSegment::settled_rms_m() const noexcept {
  return settled == 0 ? 0.0 : std::sqrt(settled_sum_sq_m2 / static_cast<double>(settled));
}

bool is_recording(const std::filesystem::path& dir) { return !recorded_parts(dir).empty(); }

Recording read_recording(const std::filesystem::path& dir, double settle_s) {
  Recording rec;
  rec.dir = dir;
  rec.settle_s = settle_s;
  const auto parts = recorded_parts(dir);
  if (parts.empty()) throw ConfigError(dir.string() + ": no part-NNNNNN/telemetry.csv (`ehlc serve --record DIR`)");
  std::uint32_t life = 1;
  RecordedSegment* seg = nullptr;
  double last_t = -1.0;
  // The segment's own: whether the axis ran yet (its first running row, NaN or not, starts the
  // settling, as SegmentTally's first running record does), and its period, from the span of
  // its rows (t_s is rounded to the microsecond; over a span the rounding vanishes).
  bool began = false;
  double period_s = 1.0e-3;  // until a segment's rows give theirs
  for (const auto& [number, file] : parts) {
    rec.parts.push_back(number);
    std::ifstream in(file, std::ios::binary);
    if (!in) throw ConfigError(file.string() + ": cannot read it");
    std::string line;
    std::uint64_t line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (in.eof()) {  // no newline after it: the recorder stopped while writing it (it ends each row with one)
        rec.notes.push_back(file.string() + ":" + std::to_string(line_no) +
                            ": its last line is cut short (the recorder stopped while writing it); left out");
        break;
      }
      if (line_no == 1) {
        if (line != kHeader) throw ConfigError(file.string() + ":1: not the recorder's header (" + kHeader + ")");
        continue;
      }
      Row r;
      if (const char* bad = parse_row(line, r)) {
        throw ConfigError(file.string() + ":" + std::to_string(line_no) + ": " + bad + " is not as the recorder " +
                          "writes it (" + kHeader + ")");
      }
      // Within a segment the ticks rise and the time does: a number, a tick or a time that goes
      // back is the next life's (the service restarted).
      const bool next_life = seg != nullptr && (r.t_s < last_t || r.segment < seg->segment ||
                                                (r.segment == seg->segment && r.tick <= seg->last_tick));
      if (next_life) ++life;
      if (seg == nullptr || next_life || r.segment != seg->segment) {
        rec.segments.push_back({});
        seg = &rec.segments.back();
        seg->life = life;
        seg->segment = r.segment;
        seg->from_s = r.t_s;
        seg->first_tick = r.tick;
        seg->first_version = r.snapshot;
        began = false;
      } else {
        period_s = (r.t_s - seg->from_s) / static_cast<double>(r.tick - seg->first_tick);
      }
      last_t = r.t_s;
      ++rec.rows;
      ++seg->rows;
      seg->to_s = r.t_s;
      seg->last_tick = r.tick;
      seg->last_version = r.snapshot;
      seg->last_state = std::string(r.state);
      if (r.state != "running") continue;
      if (!began) {
        began = true;
        seg->first_running_tick = r.tick;
      }
      if (!std::isfinite(r.e_m)) continue;  // a lost sensor's rows count for nothing
      const double sq = r.e_m * r.e_m;
      ++seg->running;
      seg->sum_sq_m2 += sq;
      seg->max_error_m = std::max(seg->max_error_m, std::abs(r.e_m));
      if (static_cast<double>(r.tick - seg->first_running_tick) * period_s >= settle_s - 0.5 * period_s) {
        ++seg->settled;
        seg->settled_sum_sq_m2 += sq;
        seg->settled_max_m = std::max(seg->settled_max_m, std::abs(r.e_m));
      }
    }
  }
  if (!rec.segments.empty() && rec.parts.front() > 1 && rec.segments.front().first_tick > 0) {
    rec.notes.push_back("the parts before part " + std::to_string(rec.parts.front()) +
                        " were removed (the recording keeps its newest): segment " +
                        std::to_string(rec.segments.front().segment) + "'s rows from tick " +
                        std::to_string(rec.segments.front().first_tick) + " on, its settling counted from there");
  }
  return rec;
}

void write_recording_table(const Recording& r, std::ostream& md) {
  md << "# The service's recording\n\n"
     << "`" << r.dir.string() << "`: " << r.parts.size() << (r.parts.size() == 1 ? " part (" : " parts (")
     << r.parts.front() << " to " << r.parts.back() << "), " << r.rows << " rows, " << r.segments.size()
     << (r.segments.size() == 1 ? " segment" : " segments") << ". Error y_ref - y over the rows while the "
     << "axis ran; settled from " << r.settle_s
     << " s after each segment began to run; the snapshots are the model versions the rows ran, counted from 0 in each "
        "segment (generated by `ehlc results --from`).\n\n"
     << "| life | segment | service time | ticks | rows | error RMS | error max | settled RMS | settled max | "
        "snapshots | last state recorded |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const RecordedSegment& s : r.segments) {
    md << "| " << s.life << " | " << s.segment << " | " << std::fixed << std::setprecision(3) << s.from_s << " - "
       << s.to_s << " s | " << s.first_tick << " - " << s.last_tick << " | " << s.rows << " | "
       << (s.running == 0 ? "-" : millimetres(s.rms_error_m())) << " | "
       << (s.running == 0 ? "-" : millimetres(s.max_error_m)) << " | "
       << (s.settled == 0 ? "-" : millimetres(s.settled_rms_m())) << " | "
       << (s.settled == 0 ? "-" : millimetres(s.settled_max_m)) << " | " << s.first_version << " - " << s.last_version
       << " | " << s.last_state << " |\n";
  }
  md.unsetf(std::ios::fixed);
  for (const std::string& n : r.notes) md << "\n- " << n;
  if (!r.notes.empty()) md << "\n";
}

}  // namespace ehlc::io::service
