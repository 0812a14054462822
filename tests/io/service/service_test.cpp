// The service in process (io/service/service.h, local_axis.h): segments on a scripted
// operator's enables, the model carried across them, a stop, a trip and a reset as documented,
// the same commands on a second run, and the checkpoints kept and resumed from.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "ehlc/io/base/config.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/files/checkpoint.h"
#include "ehlc/io/service/checkpoint_dir.h"
#include "ehlc/io/service/local_axis.h"
#include "ehlc/io/service/recording.h"
#include "ehlc/io/service/served_run.h"
#include "ehlc/io/service/service.h"

namespace ehlc::io::service {
namespace {

using Kind = OperatorStep::Kind;

// A simulated hour in release; sanitizers a simulated six minutes (the same script, scaled).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr double kScale = 0.1;
#else
constexpr double kScale = 1.0;
#endif

std::uint64_t ticks_of(double seconds) { return static_cast<std::uint64_t>(seconds * kScale * 1000.0); }

// The script of acceptance: enable; stop at 10 min; enable; the position sensor failed at 15 min (a trip);
// an enable refused while faulted; reset; enable; the last segment runs to the hour.
std::vector<OperatorStep> hour_script() {
  return {{Kind::kEnable, 0}, {Kind::kStop, ticks_of(600)},
          {Kind::kEnable, 0}, {Kind::kTrip, ticks_of(900)},
          {Kind::kEnable, 0}, {Kind::kReset, 0},
          {Kind::kEnable, 0}};
}

class NullStatus final : public ServiceStatus {
 public:
  void ready() override { ++readies; }
  void status(const std::string& text) override { lines.push_back(text); }
  int readies = 0;
  std::vector<std::string> lines;
};

struct Served {
  ServiceReport report;
  std::string out;
  std::uint64_t service_ticks = 0;
};

const ServedScenario& default_learning() {
  static const ServedScenario s = [] {
    std::ostringstream out;
    ExperimentOptions quick;  // the training stage at a tenth of its length: each test process trains its own
    quick.time_scale = 0.1;
    return served_scenario(load_scenario({}), "learning", quick, out);
  }();
  return s;
}

Served serve(const std::vector<OperatorStep>& script, const std::filesystem::path& state_dir = {},
             std::uint64_t last_segment_ticks = ticks_of(2100), const RecordingOptions& recording = {}) {
  const ServedScenario& sc = default_learning();
  ServedRun run = sc.run;
  run.runtime.loop.mode = rt::Mode::kLockstep;
  MovesConfig moves;
  moves.start_m = sc.start_m;
  LocalServiceAxis axis(sc.plant, moves, run.runtime.loop.period_ns, script);
  ServiceOptions o;
  o.state_dir = state_dir;
  o.segment_ticks = last_segment_ticks;
  o.settle_ticks = 5000;
  o.recording = recording;
  StopFlag stop;
  Liveness live;
  NullStatus status;
  std::ostringstream out;
  Served s;
  s.report = run_service(run, axis, o, stop, live, status, out);
  s.out = out.str();
  s.service_ticks = axis.service_ticks();
  EXPECT_EQ(status.readies, 1);
  return s;
}

TEST(Service, AnHourOfSegmentsStopTripResetAndTheModelCarriedAcross) {
  const Served s = serve(hour_script());
  SCOPED_TRACE(s.out);
  ASSERT_EQ(s.report.segments.size(), 3U);
  const SegmentReport& a = s.report.segments[0];
  const SegmentReport& b = s.report.segments[1];
  const SegmentReport& c = s.report.segments[2];
  // The stop on request: an orderly stop, disabled; the trip: faulted on the lost sensors.
  EXPECT_EQ(a.stop.cause, rt::StopCause::kRequested);
  EXPECT_EQ(a.stop.final_state, rt::AxisState::kDisabled);
  EXPECT_EQ(a.stop.stop_tick, ticks_of(600));
  EXPECT_EQ(b.stop.cause, rt::StopCause::kSensorInvalid);
  EXPECT_EQ(b.stop.final_state, rt::AxisState::kFaulted);
  EXPECT_EQ(c.stop.cause, rt::StopCause::kDone);
  // The enable while faulted was refused, said so, and started nothing.
  EXPECT_NE(s.out.find("enable: refused: the axis is faulted"), std::string::npos);
  // The whole hour ran, one segment after the other.
  EXPECT_GE(s.service_ticks, ticks_of(3600));
  // Learning carried across: every segment learnt, and each started where the last ended.
  EXPECT_GT(a.versions, 0U);
  EXPECT_GT(b.versions, 0U);
  EXPECT_GT(c.versions, 0U);
  EXPECT_EQ(b.total_versions, a.total_versions + b.versions);
  EXPECT_EQ(c.total_versions, b.total_versions + c.versions);
  EXPECT_LE(c.null_rules, a.null_rules);
  EXPECT_NE(s.out.find("segment 2 starts from model version " + std::to_string(a.total_versions)), std::string::npos);
  // Tracking with the model learnt so far: the last segment's settled error within a few mm.
  EXPECT_GT(c.rms_error_m, 0.0);
  EXPECT_LT(c.rms_error_m, 0.01);
  EXPECT_EQ(s.report.exit_code, 0);
  // The whole hour again: the same commands, segment by segment.
  const Served again = serve(hour_script());
  ASSERT_EQ(again.report.segments.size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(again.report.segments[i].command_hash, s.report.segments[i].command_hash) << "segment " << i + 1;
  }
}

TEST(Service, TheSameScriptCommandsTheSameTickForTick) {
  const std::vector<OperatorStep> script = {{Kind::kEnable, 0}, {Kind::kStop, ticks_of(60)}, {Kind::kEnable, 0}};
  const Served one = serve(script, {}, ticks_of(60));
  const Served two = serve(script, {}, ticks_of(60));
  ASSERT_EQ(one.report.segments.size(), 2U);
  ASSERT_EQ(two.report.segments.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(one.report.segments[i].command_hash, two.report.segments[i].command_hash) << "segment " << i + 1;
  }
  EXPECT_NE(one.report.segments[0].command_hash, one.report.segments[1].command_hash);
}

TEST(Service, CheckpointsAreKeptAndTheNextServiceResumesFromTheNewest) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "ehlc-service-checkpoints";
  std::filesystem::remove_all(dir);
  const std::vector<OperatorStep> script = {
      {Kind::kEnable, 0}, {Kind::kStop, 30'000}, {Kind::kEnable, 0}, {Kind::kStop, 30'000}, {Kind::kEnable, 0}};
  const Served first = serve(script, dir, 30'000);
  ASSERT_EQ(first.report.segments.size(), 3U);
  EXPECT_TRUE(first.report.resumed_from.empty());
  const std::vector<std::filesystem::path> saved = CheckpointDir(dir, 5).list();
  ASSERT_EQ(saved.size(), 3U);
  EXPECT_EQ(saved.back().filename(), "checkpoint-000003.ehlc");
  const ResumedModel last = load_checkpoint(saved.back());
  ASSERT_TRUE(last.info.has_value());
  EXPECT_EQ(last.info->total_version, first.report.segments.back().total_versions);

  // A second service on the same folder starts from it, and numbers on.
  const Served second = serve({{Kind::kEnable, 0}}, dir, 30'000);
  EXPECT_EQ(second.report.resumed_from, saved.back().string());
  ASSERT_EQ(second.report.segments.size(), 1U);
  EXPECT_GT(second.report.segments[0].total_versions, last.info->total_version);
  EXPECT_TRUE(std::filesystem::exists(dir / "checkpoint-000004.ehlc"));

  // Kept: the newest 5 only.
  for (int i = 0; i < 2; ++i) (void)serve({{Kind::kEnable, 0}}, dir, 10'000);
  const std::vector<std::filesystem::path> kept = CheckpointDir(dir, 5).list();
  ASSERT_EQ(kept.size(), 5U);
  EXPECT_EQ(kept.front().filename(), "checkpoint-000002.ehlc");
  std::filesystem::remove_all(dir);
}

TEST(Service, ACheckpointOfAnotherPlantOrAnotherRunIsRefusedAndSaid) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "ehlc-service-foreign";
  std::filesystem::remove_all(dir);
  const ServedScenario& sc = default_learning();
  const control::CompensationLaw law(sc.run.law);
  {
    CheckpointOptions k;
    k.path = dir / "checkpoint-000001.ehlc";
    std::filesystem::create_directories(dir);
    CheckpointSaver other_plant(k, checkpoint_identity(sc.run.name, sc.run.parameter_hash ^ 1U), sc.run.model, 7, -1);
    (void)other_plant.finish();
    k.path = dir / "checkpoint-000002.ehlc";
    CheckpointSaver other_run(k, checkpoint_identity("another/run", sc.run.parameter_hash), sc.run.model, 9, -1);
    (void)other_run.finish();
  }
  std::ostringstream out;
  const CheckpointDir d(dir, 5);
  EXPECT_FALSE(d.newest_usable(checkpoint_identity(sc.run.name, sc.run.parameter_hash), sc.run.model, law, false, out));
  EXPECT_NE(out.str().find("checkpoint-000002.ehlc: saved by 'another/run'"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("checkpoint-000001.ehlc: learnt under plant parameters"), std::string::npos) << out.str();
  std::ostringstream any;
  const std::optional<Resumed> r =
      d.newest_usable(checkpoint_identity(sc.run.name, sc.run.parameter_hash), sc.run.model, law, true, any);
  ASSERT_TRUE(r.has_value()) << any.str();
  EXPECT_EQ(r->path.filename(), "checkpoint-000001.ehlc");
  EXPECT_EQ(r->total_version, 7U);
  std::filesystem::remove_all(dir);
}

// The operator's hand on learning between segments: frozen, a segment learns nothing and keeps
// no checkpoint; learning again, it does; a revert starts the next segment from that checkpoint.
TEST(Service, TheOperatorFreezesLearningAndRevertsTheModelToACheckpoint) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "ehlc-service-hand";
  std::filesystem::remove_all(dir);
  const std::vector<OperatorStep> script = {
      {Kind::kEnable, 0}, {Kind::kStop, 40'000},                         // 1: learns (from 20 s), checkpoint 1
      {Kind::kFreeze, 0}, {Kind::kEnable, 0},    {Kind::kStop, 20'000},  // 2: frozen
      {Kind::kLearn, 0},  {Kind::kEnable, 0},    {Kind::kStop, 20'000},  // 3: learns, checkpoint 2
      {Kind::kRevert, 1}, {Kind::kEnable, 0},    {Kind::kStop, 1'000},   // 4: from checkpoint 1
      {Kind::kRevert, 9}, {Kind::kEnable, 0},    {Kind::kStop, 1'000}};  // 5: no checkpoint 9, goes on
  const Served s = serve(script, dir, 100'000);
  SCOPED_TRACE(s.out);
  ASSERT_EQ(s.report.segments.size(), 5U);
  const auto& seg = s.report.segments;
  EXPECT_GT(seg[0].versions, 0U);
  EXPECT_EQ(seg[1].versions, 0U);  // frozen
  EXPECT_EQ(seg[1].total_versions, seg[0].total_versions);
  EXPECT_TRUE(seg[1].checkpoint.empty());
  EXPECT_GT(seg[2].versions, 0U);
  EXPECT_NE(s.out.find("learning frozen (ehlc axis freeze)"), std::string::npos);
  EXPECT_NE(s.out.find("service   reverted to " + (dir / "checkpoint-000001.ehlc").string() + " (model version " +
                       std::to_string(seg[0].total_versions) + ")"),
            std::string::npos);
  EXPECT_NE(s.out.find("segment 4 starts from model version " + std::to_string(seg[0].total_versions) + " "),
            std::string::npos);
  EXPECT_NE(s.out.find("refused checkpoint 9: no "), std::string::npos);
  EXPECT_NE(s.out.find("segment 5 starts from model version " + std::to_string(seg[3].total_versions) + " "),
            std::string::npos);
  std::filesystem::remove_all(dir);
}

// The recorder: every 10th tick in parts of at most ~40 kB, the newest 3 kept, numbered on; its
// parts are what `ehlc plot` reads (a figure.json beside each telemetry.csv).
TEST(ServiceRecorder, RotatesItsPartsWithinTheirSizeAndCount) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "ehlc-service-recording";
  std::filesystem::remove_all(dir);
  RecordingOptions r;
  r.dir = dir;
  r.every_ticks = 10;
  r.part_bytes = 40'000;
  r.parts = 3;
  const std::vector<OperatorStep> script = {{Kind::kEnable, 0}, {Kind::kStop, 30'000}, {Kind::kEnable, 0}};
  const Served s = serve(script, {}, 30'000, r);
  SCOPED_TRACE(s.out);
  const RecorderStats& st = s.report.recording;
  EXPECT_FALSE(st.failed) << st.error;
  EXPECT_EQ(st.dropped, 0U);
  // Every 10th tick of both segments (their stops' ticks too), in parts of about 40 kB each.
  EXPECT_EQ(st.written, (s.service_ticks + 9) / 10);
  EXPECT_GT(st.parts_begun, 3U);
  EXPECT_EQ(st.parts_removed, st.parts_begun - 3);
  std::vector<std::string> parts;
  for (const auto& e : std::filesystem::directory_iterator(dir)) parts.push_back(e.path().filename().string());
  std::sort(parts.begin(), parts.end());
  ASSERT_EQ(parts.size(), 3U);
  EXPECT_EQ(parts.back(),
            "part-" + std::string(6 - std::to_string(st.parts_begun).size(), '0') + std::to_string(st.parts_begun));
  for (const std::string& p : parts) {
    const std::filesystem::path csv = dir / p / "telemetry.csv";
    EXPECT_TRUE(std::filesystem::exists(dir / p / "figure.json"));
    EXPECT_LT(std::filesystem::file_size(csv), 40'000U + 200U);  // the cap and the row that crossed it
    std::ifstream in(csv);
    std::string header;
    std::getline(in, header);
    EXPECT_EQ(header.rfind("t_s,segment,tick,state,y_ref_m,y_m,e_m,", 0), 0U);
  }
  // A second service numbers on.
  const Served again = serve({{Kind::kEnable, 0}}, {}, 1000, r);
  EXPECT_TRUE(std::filesystem::exists(dir / ("part-" + std::string(6 - std::to_string(st.parts_begun + 1).size(), '0') +
                                             std::to_string(st.parts_begun + 1))));
  std::filesystem::remove_all(dir);
}

// A disk that takes no more (the process's file size limit, RLIMIT_FSIZE, at 64 kB: the part's
// writes fail with EFBIG, SIGXFSZ ignored) stops the recorder, says so, and leaves the control as
// it is: the same commands as without a recorder.
TEST(ServiceRecorder, AFullDiskStopsTheRecorderNeverTheControl) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "ehlc-service-full";
  std::filesystem::remove_all(dir);
  RecordingOptions r;
  r.dir = dir;
  r.every_ticks = 1;
  const std::vector<OperatorStep> script = {{Kind::kEnable, 0}, {Kind::kStop, 20'000}, {Kind::kEnable, 0}};
  const Served none = serve(script, {}, 20'000);
  rlimit before{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &before), 0);
  rlimit small = before;
  small.rlim_cur = 64'000;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const Served full = serve(script, {}, 20'000, r);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &before), 0);
  SCOPED_TRACE(full.out);
  EXPECT_TRUE(full.report.recording.failed);
  EXPECT_NE(full.report.recording.error.find("File too large"), std::string::npos) << full.report.recording.error;
  EXPECT_GT(full.report.recording.written, 0U);
  EXPECT_NE(full.out.find("warning   the recorder stopped: "), std::string::npos);
  ASSERT_EQ(full.report.segments.size(), 2U);
  ASSERT_EQ(none.report.segments.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(full.report.segments[i].command_hash, none.report.segments[i].command_hash);
    EXPECT_EQ(full.report.segments[i].stop.cause, none.report.segments[i].stop.cause);
  }
  std::filesystem::remove_all(dir);
}

// `ehlc results --from` of a recording (recording.h), on rows written by hand: two parts, a
// segment across them, a restart (the numbers and the time go back: the next life), the error
// over the running rows only (a lost sensor's NaN left out), settled from settle_s after the
// first running row; a last line cut short left out and said, a spoilt row an error naming its line.
TEST(ServiceRecording, TheReaderSumsEachSegmentAcrossPartsAndLives) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "ehlc-service-rows";
  std::filesystem::remove_all(dir);
  const std::string header =
      "t_s,segment,tick,state,y_ref_m,y_m,e_m,v_m_s,omega_rad_s,omega_ref_rad_s,omega_comp_rad_s,snapshot\n";
  const auto row = [](double t, int segment, int tick, const char* state, double e, int snapshot) {
    std::ostringstream o;
    o << t << "," << segment << "," << tick << "," << state << ",0.1," << 0.1 - e << "," << e << ",0,0,0,0," << snapshot
      << "\n";
    return o.str();
  };
  std::filesystem::create_directories(dir / "part-000007");
  std::filesystem::create_directories(dir / "part-000008");
  std::ofstream(dir / "part-000007" / "telemetry.csv")
      << header << row(0.00, 1, 0, "enabling", 0.5, 0) << row(0.01, 1, 10, "running", 0.003, 0)
      << row(0.02, 1, 20, "running", -0.004, 1);
  std::ofstream(dir / "part-000008" / "telemetry.csv")
      << header << row(0.03, 1, 30, "running", 0.0, 2) << row(0.04, 1, 40, "stopping", 0.2, 2)
      << row(0.05, 2, 0, "running", 0.001, 2) << row(0.055, 2, 5, "running", std::nan(""), 2)
      << row(0.06, 2, 10, "faulted", std::nan(""), 3)
      << row(0.00, 1, 0, "running", -0.002, 0);  // the service restarted
  const Recording r = read_recording(dir, 0.02);
  EXPECT_EQ(r.parts, (std::vector<std::uint64_t>{7, 8}));
  EXPECT_EQ(r.rows, 9U);
  ASSERT_EQ(r.segments.size(), 3U);
  const RecordedSegment& a = r.segments[0];
  EXPECT_EQ(a.life, 1U);
  EXPECT_EQ(a.rows, 5U);
  EXPECT_EQ(a.running, 3U);
  EXPECT_NEAR(a.rms_error_m(), std::sqrt((9e-6 + 16e-6) / 3.0), 1e-12);
  EXPECT_NEAR(a.max_error_m, 0.004, 1e-12);
  EXPECT_EQ(a.settled, 1U);  // 20 ms after its first running row (tick 10): tick 30 alone
  EXPECT_NEAR(a.settled_rms_m(), 0.0, 1e-12);
  EXPECT_EQ(a.first_version, 0U);
  EXPECT_EQ(a.last_version, 2U);
  EXPECT_EQ(a.last_state, "stopping");
  EXPECT_EQ(r.segments[1].segment, 2U);
  EXPECT_EQ(r.segments[1].rows, 3U);
  EXPECT_EQ(r.segments[1].running, 1U);  // the running NaN row and the faulted one count for nothing
  EXPECT_NEAR(r.segments[1].rms_error_m(), 0.001, 1e-12);
  EXPECT_EQ(r.segments[1].last_state, "faulted");
  EXPECT_EQ(r.segments[2].life, 2U);
  EXPECT_EQ(r.segments[2].segment, 1U);
  EXPECT_TRUE(r.notes.empty());
  std::ostringstream md;
  write_recording_table(r, md);
  EXPECT_NE(md.str().find("| 2 | 1 | 0.000 - 0.000 s | 0 - 0 | 1 | 2.000 mm |"), std::string::npos) << md.str();

  { std::ofstream(dir / "part-000008" / "telemetry.csv", std::ios::app) << "0.01,1,10,runn"; }
  const Recording cut = read_recording(dir, 0.02);
  EXPECT_EQ(cut.rows, 9U);
  ASSERT_EQ(cut.notes.size(), 1U);
  EXPECT_NE(cut.notes[0].find("part-000008/telemetry.csv:8: its last line is cut short"), std::string::npos)
      << cut.notes[0];

  // A spoilt row is an error, in the middle of a part or as its last line (it has its newline:
  // no stop cut it short).
  for (const bool at_the_end : {false, true}) {
    std::ofstream f(dir / "part-000007" / "telemetry.csv");
    f << header << row(0.00, 1, 0, "enabling", 0.5, 0) << "soon,1,10,running,0.1,0.1,0,0,0,0,0,0\n";
    if (!at_the_end) f << row(0.02, 1, 20, "running", -0.004, 1);
    f.close();
    try {
      (void)read_recording(dir);
      ADD_FAILURE() << "a spoilt row was read";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("part-000007/telemetry.csv:3: t_s is not"), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
  EXPECT_THROW((void)read_recording(dir.parent_path() / "ehlc-no-recording-here"), ConfigError);
}

// The recorder's own parts, read back: every row written, each segment's settled error close to
// the service's own segment line (that counts every tick; the recording every 10th); a second
// service's segments are the next life's.
TEST(ServiceRecording, TheRecordersPartsReadBackAsTheServicesSegments) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "ehlc-service-reading";
  std::filesystem::remove_all(dir);
  RecordingOptions r;
  r.dir = dir;
  r.every_ticks = 10;
  r.part_bytes = 100'000;
  r.parts = 1000;
  const std::vector<OperatorStep> script = {{Kind::kEnable, 0}, {Kind::kStop, 12'000}, {Kind::kEnable, 0}};
  const Served s = serve(script, {}, 12'000, r);
  SCOPED_TRACE(s.out);
  ASSERT_EQ(s.report.segments.size(), 2U);
  ASSERT_EQ(s.report.recording.dropped, 0U);
  const Recording rec = read_recording(dir, 5.0);  // serve()'s settle_ticks: 5000
  EXPECT_GT(rec.parts.size(), 1U);
  EXPECT_EQ(rec.rows, s.report.recording.written);
  ASSERT_EQ(rec.segments.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    const RecordedSegment& got = rec.segments[i];
    const SegmentReport& said = s.report.segments[i];
    EXPECT_EQ(got.life, 1U);
    EXPECT_EQ(got.segment, i + 1);
    EXPECT_NEAR(static_cast<double>(got.settled), static_cast<double>(said.counted) / 10.0, 1.0);
    EXPECT_NEAR(got.settled_rms_m(), said.rms_error_m, 0.05 * said.rms_error_m);
    EXPECT_LE(got.settled_max_m, said.max_error_m);
    EXPECT_LE(got.first_version, got.last_version);
  }
  (void)serve({{Kind::kEnable, 0}}, {}, 2'000, r);
  const Recording two = read_recording(dir, 5.0);
  ASSERT_EQ(two.segments.size(), 3U);
  EXPECT_EQ(two.segments[2].life, 2U);
  EXPECT_EQ(two.segments[2].segment, 1U);
  std::filesystem::remove_all(dir);
}

// The operator puts a part on between segments (load@KG): said, and the plant's from then on; a
// load the plant refuses is the script's error before the service starts.
TEST(ServiceLoad, APartPutOnBetweenSegmentsIsThePlantsLoadAndABadOneIsRefusedAtTheStart) {
  const ServedScenario& sc = default_learning();
  OperatorStep load{Kind::kLoad, 0};
  load.kg = 120.0;
  LocalServiceAxis axis(sc.plant, MovesConfig{}, sc.run.runtime.loop.period_ns, {load, {Kind::kEnable, 0}});
  std::ostringstream out;
  EXPECT_TRUE(axis.await_enable([] {}, out));
  EXPECT_NE(out.str().find("plant     load 120 kg"), std::string::npos) << out.str();
  EXPECT_EQ(axis.actuator().params().load_mass_kg, 120.0);
  OperatorStep bad{Kind::kLoad, 0};
  bad.kg = -5.0;
  try {
    LocalServiceAxis refused(sc.plant, MovesConfig{}, sc.run.runtime.loop.period_ns, {{Kind::kEnable, 0}, bad});
    ADD_FAILURE() << "a load of -5 kg was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("load_mass_kg"), std::string::npos) << e.what();
  }
}

TEST(SetpointMoves, MovesBetweenTargetsSmoothlyAndHolds) {
  MovesConfig c;
  const SetpointMoves m(c);
  EXPECT_DOUBLE_EQ(m.at(0.0).y_m, c.start_m);
  for (std::uint64_t k = 0; k < 100; ++k) {
    EXPECT_GE(m.target(k), c.min_m);
    EXPECT_LE(m.target(k), c.max_m);
  }
  EXPECT_DOUBLE_EQ(m.at(c.move_s + 0.1).y_m, m.target(0));
  EXPECT_DOUBLE_EQ(m.at(c.move_s + 0.1).v_m_s, 0.0);
  EXPECT_NEAR(m.at(c.dwell_s - 1e-9).y_m, m.at(c.dwell_s).y_m, 1e-9);  // continuous at the next move's start
  // The velocity is the position's derivative.
  const double t = c.dwell_s + 0.4;
  EXPECT_NEAR(m.at(t).v_m_s, (m.at(t + 1e-6).y_m - m.at(t - 1e-6).y_m) / 2e-6, 1e-6);
}

}  // namespace
}  // namespace ehlc::io::service
