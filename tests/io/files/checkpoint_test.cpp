// Checkpoints (io/files/checkpoint.h): the learner's snapshots handed to a saver thread of normal
// priority, saved at the interval, never on the learner's thread, each file whole and the very
// snapshot its sidecar names; --resume's model checked against the run's compensator.
#include "ehlc/io/files/checkpoint.h"

#include <gtest/gtest.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"

namespace ehlc::io {
namespace {

// A fresh directory, removed with the test.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "ehlc-checkpoint-XXXXXX").string();
    path = ::mkdtemp(tmpl.data());
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
};

nlohmann::json sidecar(const std::filesystem::path& model) {
  std::ifstream in(model.string() + ".json");
  return nlohmann::json::parse(in);
}

std::string thread_name(long tid) {
  std::ifstream in("/proc/self/task/" + std::to_string(tid) + "/comm");
  std::string name;
  std::getline(in, name);
  return name;
}

TEST(Checkpoint, SavesTheNewestSnapshotAtTheIntervalAndNothingWhenNothingIsNew) {
  TempDir dir;
  CheckpointOptions o;
  o.path = dir.path / "c.ehlc";
  o.every_s = 0.1;
  fuzzy::RuleBase model = default_compensator();
  CheckpointSaver saver(o, "test", model, 0, -1);
  EXPECT_EQ(sidecar(o.path)["version"], 0);  // the starting model, at once
  // A new snapshot every 10 ms for 1 s: about ten intervals, each saving the newest.
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t version = 0;
  while (std::chrono::steady_clock::now() - start < std::chrono::milliseconds(1000)) {
    model.set_rule(static_cast<std::uint32_t>(version % model.cell_count()), static_cast<double>(version), 1.0F);
    ++version;
    saver.offer_from_learner({version, version * 10, true}, model);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // Then nothing new for five intervals: nothing saved.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const CheckpointReport r = saver.finish();
  std::printf("  %llu snapshots offered over 1 s, %llu saves at 0.1 s (the starting model's included)\n",
              static_cast<unsigned long long>(r.offered), static_cast<unsigned long long>(r.saves));
  EXPECT_EQ(r.offered, version);
  EXPECT_EQ(r.failures, 0U);
  // 1 + about 10 (a loaded machine may wake the saver late: fewer, never more than the intervals).
  EXPECT_GE(r.saves, 6U);
  EXPECT_LE(r.saves, 13U);
  EXPECT_EQ(r.last_version, version);
  EXPECT_EQ(sidecar(o.path)["version"], version);
  EXPECT_EQ(fuzzy::load_rule_base(o.path), model);
}

TEST(Checkpoint, SavesOnALowPriorityThreadOfItsOwnNeverTheLearnersAndEachFileIsAPublishedSnapshot) {
  TempDir dir;
  CheckpointOptions o;
  o.path = dir.path / "c.ehlc";
  o.every_s = 0.05;
  // 2.4 s of indirect compensation learning from an empty grid, lockstep (its snapshots the
  // schedule's whatever the machine's load: eleven), the learner slowed to 20 ms a batch so that
  // the run spans several of the saver's intervals.
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kLockstep;
  c.loop.period_ns = 1'000'000;
  c.loop.ticks = 2400;
  c.test.learner_delay = std::chrono::milliseconds(20);
  const control::CompensationLaw law(control::CompensationConfig{});
  const fuzzy::RuleBase initial = default_compensator();
  LocalRig rig(plant::ActuatorParams{}, control::Reference{}, c.loop.period_ns);

  CheckpointSaver saver(o, "test", initial, 0, -1);
  std::mutex m;
  std::map<std::uint64_t, fuzzy::RuleBase> published;  // every snapshot, by version
  long learner_tid = 0;
  rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> observers;
  observers.snapshots = saver.observer([&](const rt::SnapshotInfo& info, const fuzzy::RuleBase& rb) {
    const std::lock_guard lock(m);
    learner_tid = static_cast<long>(::gettid());
    published.emplace(info.version, rb);
  });
  const CompensationResult result = rt::run(rig.plant, rig.setpoints, law, initial, c, observers);
  // The saver, alive until finish: its name and scheduling as the kernel has them.
  const long tid = saver.thread_tid();
  ASSERT_NE(tid, 0);
  EXPECT_EQ(thread_name(tid), "ehlc-checkpoint");
  EXPECT_EQ(sched_getscheduler(static_cast<pid_t>(tid)), SCHED_OTHER);
  EXPECT_EQ(getpriority(PRIO_PROCESS, static_cast<id_t>(tid)), 10);
  const CheckpointReport r = saver.finish();
  std::printf("  %llu snapshots published, %llu offered, %llu saves; learner thread %ld, saver thread %ld\n",
              static_cast<unsigned long long>(result.snapshots_published), static_cast<unsigned long long>(r.offered),
              static_cast<unsigned long long>(r.saves), learner_tid, tid);
  ASSERT_EQ(result.snapshots_published, 11U);
  EXPECT_EQ(r.offered, result.snapshots_published);
  EXPECT_GE(r.saves, 2U);
  EXPECT_EQ(r.failures, 0U);
  EXPECT_EQ(r.saved_on_tid, tid);
  EXPECT_NE(learner_tid, tid);
  EXPECT_NE(learner_tid, static_cast<long>(::gettid()));
  EXPECT_NE(r.saved_on_tid, learner_tid);
  // The last snapshot saved at the end, byte for byte the one published with its version.
  const nlohmann::json side = sidecar(o.path);
  const auto version = side["version"].get<std::uint64_t>();
  EXPECT_EQ(version, published.rbegin()->first);
  ASSERT_EQ(published.count(version), 1U);
  EXPECT_EQ(fuzzy::load_rule_base(o.path), published.at(version));
  EXPECT_EQ(side["run"], "test");
  EXPECT_LT(published.at(version).null_count(), initial.null_count());  // it learnt something
  // load_checkpoint reads both, and their CRC agrees.
  const ResumedModel resumed = load_checkpoint(o.path);
  ASSERT_TRUE(resumed.info.has_value()) << resumed.note;
  EXPECT_EQ(resumed.info->version, version);
  EXPECT_EQ(resumed.model, published.at(version));
}

TEST(Checkpoint, ASidecarOfAnotherSaveIsIgnoredAndSaid) {
  TempDir dir;
  CheckpointOptions o;
  o.path = dir.path / "c.ehlc";
  fuzzy::RuleBase model = default_compensator();
  { CheckpointSaver saver(o, "test", model, 7, -1); }
  EXPECT_EQ(load_checkpoint(o.path).info->total_version, 7U);
  // The model replaced without its sidecar (a crash between the two renames).
  model.set_rule(3, 1.0, 1.0F);
  fuzzy::save_rule_base(model, o.path);
  const ResumedModel r = load_checkpoint(o.path);
  EXPECT_FALSE(r.info.has_value());
  EXPECT_NE(r.note.find("describes another save"), std::string::npos) << r.note;
  EXPECT_EQ(r.model, model);
}

// A save cut between its two renames (the sidecar's first) leaves the new sidecar beside the
// previous model: its `previous` record is the model's, and --resume reads that one.
TEST(Checkpoint, ASaveCutBetweenItsRenamesLeavesASidecarThatStillDescribesTheModel) {
  TempDir dir;
  CheckpointOptions o;
  o.path = dir.path / "c.ehlc";
  fuzzy::RuleBase before = default_compensator();
  before.set_rule(2, 0.5, 1.0F);
  { CheckpointSaver saver(o, "first", before, 7, -1); }
  fuzzy::RuleBase after = before;
  after.set_rule(3, 1.0, 1.0F);
  { CheckpointSaver saver(o, "second", after, 9, -1); }  // its first save: `previous` is the first run's
  EXPECT_EQ(load_checkpoint(o.path).info->run, "second");
  fuzzy::save_rule_base(before, o.path);  // as if the model's rename had not happened
  const ResumedModel r = load_checkpoint(o.path);
  ASSERT_TRUE(r.info.has_value()) << r.note;
  EXPECT_EQ(r.info->run, "first");
  EXPECT_EQ(r.info->total_version, 7U);
  EXPECT_EQ(r.model, before);
  // One level only: the sidecar's `previous` has none of its own.
  const nlohmann::json side = sidecar(o.path);
  EXPECT_EQ(side["previous"]["run"], "first");
  EXPECT_FALSE(side["previous"].contains("previous"));
}

TEST(Checkpoint, AnUnwritablePathIsAnErrorBeforeTheRun) {
  CheckpointOptions o;
  o.path = "/nonexistent-dir/c.ehlc";
  EXPECT_THROW(CheckpointSaver(o, "test", default_compensator(), 0, -1), std::runtime_error);
}

TEST(Checkpoint, AResumedModelThatDoesNotFitTheCompensatorIsRefusedNamingTheFile) {
  const control::CompensationLaw law(control::CompensationConfig{});
  const fuzzy::RuleBase expected = default_compensator();
  const auto refused = [&](const fuzzy::RuleBase& model) {
    try {
      check_resumed_model(model, expected, law, "ckpt.ehlc");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(refused(expected), "");
  // The inverse model g*: the same count, other names.
  const fuzzy::RuleBase inverse(
      {fuzzy::Partition::uniform("y", 0.0, 0.25, 15), fuzzy::Partition::uniform("omega", -200, 200, 15),
       fuzzy::Partition::uniform("v", -0.05, 0.05, 15)},
      "y_ref");
  EXPECT_EQ(refused(inverse),
            "--resume ckpt.ehlc: the model is y_ref(y, omega, v); the run's compensator h*(y_ref, v, y) is "
            "omega(y_ref, v, y)");
  const fuzzy::RuleBase two(
      {fuzzy::Partition::uniform("y_ref", 0.0, 0.25, 5), fuzzy::Partition::uniform("v", -1, 1, 5)}, "omega");
  EXPECT_NE(refused(two).find("--resume ckpt.ehlc: the model is omega(y_ref, v)"), std::string::npos);
  fuzzy::RuleBase beyond = expected;
  beyond.set_rule(10, 5000.0, 1.0F);
  EXPECT_NE(refused(beyond).find("--resume ckpt.ehlc: a rule concludes 5000"), std::string::npos) << refused(beyond);
}

}  // namespace
}  // namespace ehlc::io
