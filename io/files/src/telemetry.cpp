// The telemetry sinks of telemetry.h: gap filling and the two CSV layouts (telemetry.csv written
// to a temporary and renamed, never half-written).
#include "ehlc/io/files/telemetry.h"

#include <cerrno>
#include <iomanip>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "ehlc/io/base/text_file.h"

namespace ehlc::io {

std::vector<CompensationRecord> TelemetryRecorder::take_filled() {
  for (std::size_t k = 0; k < records_.size(); ++k) {  // hold the last record over a gap
    if (received_[k] != 0) continue;
    if (k > 0) records_[k] = records_[k - 1];
    records_[k].tick = k;
  }
  received_.clear();
  return std::exchange(records_, {});
}

void write_telemetry_csv(const std::filesystem::path& path, const std::vector<CompensationRecord>& records,
                         double period_s, std::uint32_t every, const plant::DeadZone& dz) {
  write_file_atomically(path, [&](std::ostream& f) {
    f << "t_s,y_ref_m,y_cmd_m,y_m,e_m,v_m_s,omega_rad_s,omega_ref_rad_s,omega_p_rad_s,omega_comp_rad_s,"
         "load_pressure_pa,null_weight,snapshot,in_dead_zone,v_asked_m_s\n";
    f << std::setprecision(9);
    for (std::size_t i = 0; i < records.size(); i += every) {
      const control::CompensationSample& s = records[i].sample;
      const bool in_dz = dz.contains(s.omega_rad_s);
      f << static_cast<double>(records[i].tick) * period_s << ',' << s.y_ref_m << ',' << s.y_cmd_m << ',' << s.y_m
        << ',' << s.y_ref_m - s.y_m << ',' << s.v_m_s << ',' << s.omega_rad_s << ','
        << records[i].command.omega_ref_rad_s << ',' << s.omega_p_rad_s << ',' << s.omega_comp_rad_s << ','
        << s.load_pressure_pa << ',' << s.null_weight << ',' << records[i].model_version << ',' << (in_dz ? 1 : 0)
        << ',' << s.v_asked_m_s << '\n';
    }
  });
}

TickCsvWriter::TickCsvWriter(const std::filesystem::path& path)
    : path_(path), tmp_(temporary_name_of(path)), out_(tmp_, std::ios::binary | std::ios::trunc) {
  if (!out_) {
    throw std::runtime_error("cannot write " + path.string() + ": creating " + tmp_.string() + ": " +
                             std::generic_category().message(errno));
  }
  out_ << "tick,y_ref_m,y_m,v_m_s,omega_rad_s,omega_p_rad_s,omega_comp_rad_s,omega_ref_rad_s,null_weight,snapshot,"
          "state,mode,v_asked_m_s\n";
  out_ << std::setprecision(9);
}

void TickCsvWriter::write_from_telemetry(const CompensationRecord& record) {
  const control::CompensationSample& s = record.sample;
  out_ << record.tick << ',' << s.y_ref_m << ',' << s.y_m << ',' << s.v_m_s << ',' << s.omega_rad_s << ','
       << s.omega_p_rad_s << ',' << s.omega_comp_rad_s << ',' << record.command.omega_ref_rad_s << ',' << s.null_weight
       << ',' << record.model_version << ',' << rt::axis_state_name(record.state) << ','
       << static_cast<int>(record.command.mode) << ',' << s.v_asked_m_s << '\n';
}

TickCsvWriter::~TickCsvWriter() {
  if (finished_) return;
  out_.close();
  std::error_code ignored;
  std::filesystem::remove(tmp_, ignored);
}

void TickCsvWriter::finish() {
  errno = 0;
  out_.close();  // flushes; a write that failed before or now leaves the stream failed
  if (!out_) {
    const int e = errno;
    std::error_code ignored;
    std::filesystem::remove(tmp_, ignored);
    throw std::runtime_error("cannot write " + path_.string() + ": writing " + tmp_.string() + ": " +
                             (e != 0 ? std::generic_category().message(e) : std::string("a write failed")));
  }
  sync_path(tmp_);
  finished_ = true;
  publish_file(tmp_, path_);
}

}  // namespace ehlc::io
