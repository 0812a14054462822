// The telemetry sinks: one slot per tick with lost records held over, and the CSV layouts.
#include "ehlc/io/files/telemetry.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <fstream>
#include <sstream>
#include <string>

#include "ehlc/io/base/config.h"
#include "ehlc/io/base/text_file.h"

namespace ehlc::io {
namespace {

CompensationRecord record(std::uint64_t tick, double y) {
  CompensationRecord r{};
  r.tick = tick;
  r.sample.y_ref_m = 0.1;
  r.sample.y_m = y;
  r.sample.omega_rad_s = 20.0;
  r.sample.v_asked_m_s = 0.03;
  r.model_version = 7;
  return r;
}

std::filesystem::path scratch(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("ehlc-telemetry-test-" + std::to_string(::getpid()) + "-" + name);
}

TEST(Telemetry, TheRecorderHoldsTheLastRecordOverAGap) {
  TelemetryRecorder recorder(5);
  for (const std::uint64_t t : {0U, 1U, 3U})
    EXPECT_TRUE(recorder.record_from_telemetry(record(t, 0.01 * static_cast<double>(t))));
  EXPECT_FALSE(recorder.record_from_telemetry(record(5, 1.0)));  // beyond the run
  EXPECT_EQ(recorder.received(), 3U);
  EXPECT_EQ(recorder.lost(), 2U);
  const std::vector<CompensationRecord> all = recorder.take_filled();
  ASSERT_EQ(all.size(), 5U);
  for (std::uint64_t t = 0; t < 5; ++t) EXPECT_EQ(all[t].tick, t);
  EXPECT_EQ(all[2].sample.y_m, 0.01);  // tick 1 held
  EXPECT_EQ(all[3].sample.y_m, 0.03);
  EXPECT_EQ(all[4].sample.y_m, 0.03);  // tick 3 held to the end
  EXPECT_EQ(recorder.lost(), 2U);      // the counts stay after the records are taken
}

TEST(Telemetry, ALostFirstTickIsZeroWithItsTickNumber) {
  TelemetryRecorder recorder(2);
  EXPECT_TRUE(recorder.record_from_telemetry(record(1, 0.05)));
  const std::vector<CompensationRecord> all = recorder.take_filled();
  EXPECT_EQ(all[0].tick, 0U);
  EXPECT_EQ(all[0].sample.y_m, 0.0);
  EXPECT_EQ(all[1].sample.y_m, 0.05);
}

TEST(Telemetry, TheCsvFilesHaveTheirColumns) {
  std::vector<CompensationRecord> records;
  for (std::uint64_t t = 0; t < 25; ++t) records.push_back(record(t, 0.09));
  const auto telemetry = scratch("telemetry.csv");
  write_telemetry_csv(telemetry, records, 1e-3, 10, {-5.0, 8.0});
  std::istringstream rows(read_text_file(telemetry, "telemetry"));
  std::string line;
  std::getline(rows, line);
  EXPECT_EQ(line,
            "t_s,y_ref_m,y_cmd_m,y_m,e_m,v_m_s,omega_rad_s,omega_ref_rad_s,omega_p_rad_s,omega_comp_rad_s,"
            "load_pressure_pa,null_weight,snapshot,in_dead_zone,v_asked_m_s");
  std::getline(rows, line);
  EXPECT_EQ(line, "0,0.1,0,0.09,0.01,0,20,0,0,0,0,0,7,0,0.03");
  std::getline(rows, line);
  EXPECT_EQ(line.rfind("0.01,", 0), 0U) << line;  // every 10th tick, in seconds
  std::getline(rows, line);
  EXPECT_FALSE(std::getline(rows, line));  // ticks 0, 10, 20
  std::filesystem::remove(telemetry);

  const auto ticks = scratch("ticks.csv");
  {
    TickCsvWriter unfinished(ticks);  // a run that failed: no file, no temporary
    unfinished.write_from_telemetry(records[3]);
  }
  EXPECT_FALSE(std::filesystem::exists(ticks));
  EXPECT_FALSE(std::filesystem::exists(temporary_name_of(ticks)));
  {
    TickCsvWriter writer(ticks);
    writer.write_from_telemetry(records[3]);
    writer.finish();
  }
  EXPECT_EQ(read_text_file(ticks, "ticks"),
            "tick,y_ref_m,y_m,v_m_s,omega_rad_s,omega_p_rad_s,omega_comp_rad_s,omega_ref_rad_s,null_weight,snapshot,"
            "state,mode,v_asked_m_s\n"
            "3,0.1,0.09,0,20,0,0,0,0,7,running,0,0.03\n");
  std::filesystem::remove(ticks);
  EXPECT_THROW(TickCsvWriter("/nonexistent-dir/x.csv"), std::runtime_error);
}

TEST(TextFile, NamesTheFileItCannotOpen) {
  try {
    (void)read_text_file("/nonexistent-dir/x.toml", "scenario");
    FAIL() << "read a file that does not exist";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "cannot open scenario /nonexistent-dir/x.toml");
  }
}

}  // namespace
}  // namespace ehlc::io
