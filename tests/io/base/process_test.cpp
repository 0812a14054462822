// Child processes (io/base/process.h): a child's output in its log, its exit status or the
// signal that ended it, a wait that gives up, a stop that escalates to SIGKILL, a process group
// killed whole, and the environment and CPU it is given.
#include "ehlc/io/base/process.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace ehlc::io {
namespace {

using namespace std::chrono_literals;

struct Scratch {
  std::filesystem::path dir;
  Scratch() {
    dir = std::filesystem::temp_directory_path() / ("ehlc-process-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
  }
  ~Scratch() { std::filesystem::remove_all(dir); }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
};

std::string text_of(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

ChildOptions shell(const std::string& script, const std::filesystem::path& log) {
  ChildOptions o;
  o.argv = {"sh", "-c", script};
  o.log = log;
  return o;
}

TEST(ChildProcess, ItsOutputGoesToItsLogAndItsExitStatusIsItsOwn) {
  const Scratch s;
  ChildProcess child(shell("echo out; echo err >&2; exit 3", s.dir / "a.log"));
  const std::optional<ExitStatus> status = child.wait_for(10s);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->code, 3);
  EXPECT_EQ(status->signal, 0);
  EXPECT_FALSE(status->ok());
  EXPECT_EQ(status->text(), "exit 3");
  EXPECT_FALSE(child.running());
  EXPECT_EQ(text_of(s.dir / "a.log"), "out\nerr\n");
  EXPECT_EQ(last_lines(s.dir / "a.log", 1), std::vector<std::string>{"err"});
}

TEST(ChildProcess, AWaitGivesUpAtItsTimeoutAndAStopEscalatesToSigkill) {
  const Scratch s;
  ChildProcess child(shell("trap '' TERM; sleep 30", s.dir / "b.log"));
  EXPECT_FALSE(child.wait_for(50ms).has_value());
  EXPECT_TRUE(child.running());
  const std::optional<ExitStatus> status = child.stop(SIGTERM, 100ms);  // TERM ignored: KILL after 100 ms
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->signal, SIGKILL);
  EXPECT_EQ(status->code, 128 + SIGKILL);
  EXPECT_FALSE(child.running());
}

TEST(ChildProcess, AWaitEndsAtAStopRequest) {
  const Scratch s;
  ChildProcess child(shell("sleep 30", s.dir / "c.log"));
  StopFlag stop;
  stop.request("test");
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(child.wait_for(20s, &stop).has_value());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
}

TEST(ChildProcess, ItsOwnGroupIsKilledWholeWithIt) {
  const Scratch s;
  const std::filesystem::path pid_file = s.dir / "grandchild.pid";
  ChildOptions o = shell("sleep 30 & echo $! > " + pid_file.string() + "; wait", s.dir / "d.log");
  o.own_group = true;
  o.default_signals = true;
  pid_t grandchild = 0;
  {
    ChildProcess child(std::move(o));
    for (int i = 0; i < 500 && grandchild == 0; ++i) {
      std::ifstream in(pid_file);
      if (!(in >> grandchild)) grandchild = 0;
      if (grandchild == 0) std::this_thread::sleep_for(10ms);
    }
    ASSERT_GT(grandchild, 0);
    EXPECT_EQ(::kill(grandchild, 0), 0);
  }  // destroyed running: its group killed, the child reaped
  bool gone = false;
  for (int i = 0; i < 500 && !gone; ++i) {
    gone = ::kill(grandchild, 0) != 0;  // the grandchild is init's to reap; ESRCH once it is
    if (!gone) std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(gone) << "the grandchild " << grandchild << " outlived its group's kill";
}

TEST(ChildProcess, ItGetsTheEnvironmentItIsGiven) {
  const Scratch s;
  ChildOptions o = shell("echo \"$EHLC_PROCESS_TEST\"", s.dir / "e.log");
  o.environment = {"EHLC_PROCESS_TEST=given"};
  ChildProcess child(std::move(o));
  ASSERT_TRUE(child.wait_for(10s).value_or(ExitStatus{1, 0}).ok());
  EXPECT_EQ(text_of(s.dir / "e.log"), "given\n");
}

TEST(ChildProcess, AProgramThatCannotStartIsNamed) {
  const Scratch s;
  ChildOptions o;
  o.argv = {"/nonexistent/ehlc-no-such-program"};
  o.log = s.dir / "f.log";
  try {
    ChildProcess child(std::move(o));
    FAIL() << "started";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ehlc-no-such-program"), std::string::npos) << e.what();
  }
}

TEST(ChildProcess, WaitForAnyReturnsTheOneThatEnded) {
  const Scratch s;
  ChildProcess slow(shell("sleep 30", s.dir / "g.log"));
  ChildProcess quick(shell("exit 5", s.dir / "h.log"));
  ChildProcess* children[] = {&slow, &quick};
  const auto ended = wait_for_any(children);
  ASSERT_TRUE(ended.has_value());
  EXPECT_EQ(ended->first, 1U);
  EXPECT_EQ(ended->second.code, 5);
  EXPECT_TRUE(slow.running());
}

TEST(ChildProcess, FindOnPathFindsAShell) {
  EXPECT_FALSE(find_on_path("sh").empty());
  EXPECT_TRUE(find_on_path("ehlc-no-such-program-on-path").empty());
}

}  // namespace
}  // namespace ehlc::io
