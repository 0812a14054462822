// `ehlc doctor`'s checks (io/tools/doctor.h) on fake /proc, /sys and /dev trees in a temporary
// directory: a PREEMPT_RT box set up for the node passes, a VM-like box fails on the kernel and
// the limits and warns on the isolation, each with its fix; and the probe agrees with the kernel.
#include "ehlc/io/tools/doctor.h"

#include <gtest/gtest.h>
#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace ehlc::io::doctor {
namespace {

namespace fs = std::filesystem;

// A root directory holding proc/, sys/ and dev/ as the checks read them.
class FakeTree {
 public:
  explicit FakeTree(const std::string& name)
      : root_(fs::temp_directory_path() / ("ehlc-doctor-test-" + std::to_string(::getpid()) + "-" + name)) {
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  ~FakeTree() {
    std::error_code ignored;
    fs::remove_all(root_, ignored);
  }
  FakeTree(const FakeTree&) = delete;
  FakeTree& operator=(const FakeTree&) = delete;

  void write(const std::string& path, const std::string& text) const {
    const fs::path p = root_ / path;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text << "\n";
  }
  void remove(const std::string& path) const { fs::remove_all(root_ / path); }
  [[nodiscard]] const fs::path& root() const { return root_; }

 private:
  fs::path root_;
};

constexpr const char* kStatus = "Name:\tehlc\nVmSize:\t  307200 kB\nVmRSS:\t   20480 kB\nCpus_allowed_list:\t0-1\n";

void write_irq(const FakeTree& t, int number, const std::string& handler, const std::string& allowed,
               const std::string& effective) {
  const std::string dir = "proc/irq/" + std::to_string(number);
  t.write(dir + "/smp_affinity_list", allowed);
  t.write(dir + "/effective_affinity_list", effective);
  fs::create_directories(t.root() / dir / handler);
}

// A 2-core PREEMPT_RT box with CPU 1 isolated and the IRQs on CPU 0.
void write_rt_box(const FakeTree& t) {
  t.write("proc/cmdline", "BOOT_IMAGE=/vmlinuz-6.1.0-rt quiet isolcpus=1 nohz_full=1 rcu_nocbs=1 irqaffinity=0");
  t.write("proc/sys/kernel/version", "#1 SMP PREEMPT_RT Debian 6.1.112-1 (2024-09-30)");
  t.write("sys/kernel/realtime", "1");
  t.write("sys/devices/system/cpu/online", "0-1");
  t.write("sys/devices/system/cpu/isolated", "1");
  t.write("sys/devices/system/cpu/nohz_full", "1");
  t.write("sys/devices/system/cpu/cpu1/cpufreq/scaling_governor", "performance");
  const std::string idle = "sys/devices/system/cpu/cpu1/cpuidle/";
  for (const auto& [state, name, latency, disable] :
       {std::tuple{"state0", "POLL", "0", "0"}, std::tuple{"state1", "C1", "2", "0"},
        std::tuple{"state2", "C6", "133", "1"}}) {
    t.write(idle + state + "/name", name);
    t.write(idle + state + "/latency", latency);
    t.write(idle + state + "/disable", disable);
  }
  t.write("dev/cpu_dma_latency", "");
  write_irq(t, 24, "eth0-rx", "0", "0");
  write_irq(t, 25, "ttyS0", "0", "0");
  t.write("proc/irq/default_smp_affinity", "1");
  t.write("proc/self/status", std::string(kStatus) + "CapEff:\t0000000000000000\n");
  t.write("sys/kernel/mm/transparent_hugepage/enabled", "always [madvise] never");
  t.write("proc/swaps", "Filename\t\t\t\tType\t\tSize\t\tUsed\t\tPriority");
  t.write("proc/sys/kernel/sched_rt_runtime_us", "-1");
  t.write("proc/sys/kernel/sched_rt_period_us", "1000000");
}

// This VM as the checks see it: no PREEMPT_RT, no isolation, no cpufreq nor cpuidle, every IRQ
// allowed on both CPUs, swap, RT throttling.
void write_vm(const FakeTree& t) {
  t.write("proc/cmdline", "console=ttyS0 quiet reboot=k panic=1 -- --init-args isolcpus=1");
  t.write("proc/sys/kernel/version", "#1 SMP PREEMPT_DYNAMIC @0");
  t.write("sys/devices/system/cpu/online", "0-1");
  t.write("sys/devices/system/cpu/isolated", "");
  t.write("sys/devices/system/cpu/cpuidle/current_driver", "none");
  write_irq(t, 24, "ACPI:Ged", "0-1", "0");
  write_irq(t, 26, "ttyS0", "0-1", "1");
  write_irq(t, 28, "virtio0-config", "0-1", "0");
  t.write("proc/irq/default_smp_affinity", "3");
  t.write("proc/self/status", std::string(kStatus) + "CapEff:\t0000000000000000\n");
  t.write("sys/kernel/mm/transparent_hugepage/enabled", "[always] madvise never");
  t.write("proc/swaps", "Filename\t\t\t\tType\t\tSize\t\tUsed\t\tPriority\n/swapfile  file\t\t1048572\t\t0\t\t-2");
  t.write("proc/sys/kernel/sched_rt_runtime_us", "950000");
  t.write("proc/sys/kernel/sched_rt_period_us", "1000000");
}

// A process whose limits allow everything, and whose probe got SCHED_FIFO 80 on CPU 1.
ProcessFacts granted() {
  ProcessFacts f;
  f.rtprio = {95, 95};
  f.memlock_bytes = {std::nullopt, std::nullopt};
  f.timer_slack_ns = 50'000;
  f.probe.policy_seen = SCHED_FIFO;
  f.probe.priority_seen = 80;
  f.probe.fifo_slack_ns = 0;
  f.probe.cpus_seen = {1};
  return f;
}

// An unprivileged process with the default limits: SCHED_FIFO refused.
ProcessFacts refused() {
  ProcessFacts f;
  f.rtprio = {0, 0};
  f.memlock_bytes = {std::uint64_t{8} << 20, std::uint64_t{8} << 20};
  f.timer_slack_ns = 50'000;
  f.probe.fifo_error = EPERM;
  f.probe.policy_seen = SCHED_OTHER;
  f.probe.priority_seen = 0;
  f.probe.cpus_seen = {1};
  return f;
}

const Item& item(const Report& r, const std::string& name) {
  for (const Item& i : r.items) {
    if (i.name == name) return i;
  }
  static const Item missing{"(missing)", Status::kOk, "", ""};
  ADD_FAILURE() << "no item " << name;
  return missing;
}

std::string table(const Report& r) {
  std::ostringstream s;
  print_table(r, s);
  return s.str();
}

// The item `name` has `status`, and its found and fix texts hold the parts given.
void expect_item(const Report& r, const std::string& name, Status status, const std::string& found_part,
                 const std::string& fix_part) {
  const Item& i = item(r, name);
  EXPECT_EQ(status_name(i.status), status_name(status)) << name << ": " << i.found;
  EXPECT_NE(i.found.find(found_part), std::string::npos) << name << " found: " << i.found;
  EXPECT_NE(i.fix.find(fix_part), std::string::npos) << name << " fix: " << i.fix;
}

TEST(Doctor, APreemptRtBoxWithIsolationAndLimitsPassesEveryItem) {
  const FakeTree t("rt-box");
  write_rt_box(t);
  const Report r = inspect(t.root(), Layout{}, granted());
  EXPECT_EQ(r.items.size(), 17U);
  EXPECT_EQ(r.count(Status::kFail), 0) << table(r);
  EXPECT_EQ(r.count(Status::kWarn), 0) << table(r);
  for (const Item& i : r.items) EXPECT_TRUE(i.fix.empty()) << i.name << ": an OK item has no fix";
  expect_item(r, "PREEMPT_RT kernel", Status::kOk, "/sys/kernel/realtime = 1", "");
  expect_item(r, "isolcpus", Status::kOk, "isolated CPUs: 1", "");
  expect_item(r, "C-states", Status::kOk, "C6 133 us (off)", "");
  expect_item(r, "IRQ affinity", Status::kOk, "none of the 2 IRQs", "");
  EXPECT_NE(table(r).find("doctor: 17 OK, 0 WARN, 0 FAIL"), std::string::npos) << table(r);
}

TEST(Doctor, AVmLikeBoxFailsOnTheKernelAndTheLimitsAndSaysHowToFixThem) {
  const FakeTree t("vm");
  write_vm(t);
  const Report r = inspect(t.root(), Layout{}, refused());
  expect_item(r, "PREEMPT_RT kernel", Status::kFail, "no /sys/kernel/realtime", "PREEMPT_RT");
  expect_item(r, "PREEMPT_RT kernel", Status::kFail, "PREEMPT_DYNAMIC", "linux-image-rt-amd64");
  // isolcpus=1 after "--" is init's, not the kernel's.
  expect_item(r, "isolcpus", Status::kWarn, "no isolcpus= on the command line",
              "isolcpus=1 on the kernel command line");
  expect_item(r, "nohz_full", Status::kWarn, "not exposed", "nohz_full=1");
  expect_item(r, "rcu_nocbs", Status::kWarn, "no rcu_nocbs=", "rcu_nocbs=1");
  expect_item(r, "cpufreq governor", Status::kWarn, "not exposed (a VM?)", "performance");
  expect_item(r, "C-states", Status::kWarn, "cpuidle driver none", "");
  expect_item(r, "IRQ affinity", Status::kWarn, "3 of the 3 IRQs may run on CPU 1: 24 ACPI:Ged, 26 ttyS0 (there now)",
              "irqaffinity=0");
  expect_item(r, "default IRQ affinity", Status::kWarn, "= 3 (CPUs 0-1)",
              "echo 1 > /proc/irq/default_smp_affinity (until the next boot), and irqaffinity=0");
  expect_item(r, "RLIMIT_RTPRIO", Status::kFail, "soft 0, hard 0; CAP_SYS_NICE not effective", "LimitRTPRIO=80");
  expect_item(r, "RLIMIT_MEMLOCK", Status::kFail, "soft 8 MiB", "LimitMEMLOCK=infinity");
  expect_item(r, "SCHED_FIFO", Status::kFail, "Operation not permitted; the kernel then reports SCHED_OTHER 0",
              "CAP_SYS_NICE");
  expect_item(r, "fast CPU affinity", Status::kOk, "CPUs 1", "");
  expect_item(r, "transparent hugepages", Status::kWarn, "[always]", "transparent_hugepage=madvise");
  expect_item(r, "swap", Status::kWarn, "1 area, 1024 MiB", "swapoff -a");
  expect_item(r, "timer slack", Status::kWarn, "this thread: 50000 ns", "SCHED_FIFO");
  expect_item(r, "RT throttling", Status::kWarn, "950000", "kernel.sched_rt_runtime_us=-1");
  EXPECT_EQ(r.count(Status::kFail), 4) << table(r);
  const std::string text = table(r);
  EXPECT_NE(text.find("FAIL  PREEMPT_RT kernel"), std::string::npos) << text;
  EXPECT_NE(text.find("\n      fix: boot a PREEMPT_RT kernel"), std::string::npos) << text;
  EXPECT_NE(text.find("doctor: 2 OK, 11 WARN, 4 FAIL"), std::string::npos) << text;
}

TEST(Doctor, TheKernelsViewOutweighsTheCommandLine) {
  const FakeTree t("kernel-view");
  write_rt_box(t);
  t.write("sys/devices/system/cpu/isolated", "");  // isolcpus=1 given but not taken
  t.write("sys/devices/system/cpu/nohz_full", "(null)");
  t.write("proc/cmdline", "isolcpus=managed_irq,domain,1 nohz_full=1");
  const Report r = inspect(t.root(), Layout{}, granted());
  expect_item(r, "isolcpus", Status::kWarn, "isolated CPUs: none; isolcpus=managed_irq,domain,1", "isolcpus=1");
  expect_item(r, "nohz_full", Status::kWarn, "tickless CPUs: none", "nohz_full=1");
  expect_item(r, "rcu_nocbs", Status::kWarn, "no rcu_nocbs=", "rcu_nocbs=1");

  t.remove("sys/devices/system/cpu/isolated");  // an older kernel: the command line it is
  t.write("sys/devices/system/cpu/nohz_full", "1");
  const Report older = inspect(t.root(), Layout{}, granted());
  expect_item(older, "isolcpus", Status::kOk, "not exposed; isolcpus=managed_irq,domain,1", "");
  expect_item(older, "rcu_nocbs", Status::kOk, "nohz_full offloads CPU 1's RCU callbacks", "");
}

TEST(Doctor, AMainlinePreemptRtKernelWithoutTheSysfsFlagIsRealTime) {
  const FakeTree t("mainline-rt");
  write_rt_box(t);
  t.remove("sys/kernel/realtime");
  expect_item(inspect(t.root(), Layout{}, granted()), "PREEMPT_RT kernel", Status::kOk, "no /sys/kernel/realtime", "");
  t.write("sys/kernel/realtime", "0");
  expect_item(inspect(t.root(), Layout{}, granted()), "PREEMPT_RT kernel", Status::kWarn, "disagree", "PREEMPT_RT");
}

TEST(Doctor, CapabilitiesStandInForTheLimits) {
  const FakeTree t("caps");
  write_rt_box(t);
  ProcessFacts f = refused();
  f.probe = granted().probe;
  const Report without = inspect(t.root(), Layout{}, f);
  EXPECT_EQ(item(without, "RLIMIT_RTPRIO").status, Status::kFail);
  EXPECT_EQ(item(without, "RLIMIT_MEMLOCK").status, Status::kFail);
  // CAP_IPC_LOCK (bit 14) and CAP_SYS_NICE (bit 23).
  t.write("proc/self/status", std::string(kStatus) + "CapEff:\t0000000000804000\n");
  const Report with = inspect(t.root(), Layout{}, f);
  expect_item(with, "RLIMIT_RTPRIO", Status::kOk, "CAP_SYS_NICE effective", "");
  expect_item(with, "RLIMIT_MEMLOCK", Status::kOk, "CAP_IPC_LOCK effective", "");
}

TEST(Doctor, TheMemlockLimitIsHeldToWhatIsMappedAndWhatTheNodeAdds) {
  const FakeTree t("memlock");
  write_rt_box(t);  // VmSize 300 MiB
  ProcessFacts f = granted();
  f.memlock_bytes.soft = std::uint64_t{1300} << 20;  // what is mapped, not quite the node's threads
  expect_item(inspect(t.root(), Layout{}, f), "RLIMIT_MEMLOCK", Status::kWarn, "maps 300 MiB (20 MiB resident)",
              "LimitMEMLOCK=infinity");
  f.memlock_bytes.soft = std::uint64_t{300 + 1024} << 20;  // and 1 GiB for the node's threads
  EXPECT_EQ(item(inspect(t.root(), Layout{}, f), "RLIMIT_MEMLOCK").status, Status::kOk);
  f.memlock_bytes.soft = std::uint64_t{299} << 20;
  expect_item(inspect(t.root(), Layout{}, f), "RLIMIT_MEMLOCK", Status::kFail, "mlockall(MCL_CURRENT) is refused",
              "memlock unlimited");
}

TEST(Doctor, DeepIdleStatesAndIrqsOnTheFastCpuAreNamed) {
  const FakeTree t("idle-irqs");
  write_rt_box(t);
  t.write("sys/devices/system/cpu/cpu1/cpuidle/state2/disable", "0");
  write_irq(t, 40, "nvme0q2", "1", "1");
  t.write("proc/4242/comm", "irqbalance");
  const Report r = inspect(t.root(), Layout{}, granted());
  expect_item(r, "C-states", Status::kWarn, "C6 133 us; /dev/cpu_dma_latency present",
              "echo 1 | tee /sys/devices/system/cpu/cpu1/cpuidle/state2/disable");
  expect_item(r, "IRQ affinity", Status::kWarn, "1 of the 3 IRQs may run on CPU 1: 40 nvme0q2 (there now); irqbalance",
              "IRQBALANCE_BANNED_CPULIST=1");
}

TEST(Doctor, AnotherFastCpuMovesEveryCheck) {
  const FakeTree t("fast-cpu-3");
  write_rt_box(t);
  t.write("sys/devices/system/cpu/online", "0-3");
  Layout layout;
  layout.fast_cpu = 3;
  const Report r = inspect(t.root(), layout, granted());
  expect_item(r, "CPUs", Status::kWarn, "4 online (0-3)", "isolate CPU 3");
  expect_item(r, "isolcpus", Status::kWarn, "isolated CPUs: 1", "isolcpus=3");
  expect_item(r, "cpufreq governor", Status::kWarn, "not exposed", "cpupower -c 3");
  expect_item(r, "fast CPU affinity", Status::kFail, "CPUs 1", "CPU 3");
  layout.fast_cpu = 5;
  expect_item(inspect(t.root(), layout, granted()), "CPUs", Status::kFail, "the fast CPU 5 is not one of them", "");
}

TEST(Doctor, TheJsonHoldsEveryItemAndTheCounts) {
  const FakeTree t("json");
  write_vm(t);
  const Report r = inspect(t.root(), Layout{}, refused());
  const nlohmann::json j = nlohmann::json::parse(to_json(r, Layout{}).dump());
  ASSERT_EQ(j.at("items").size(), r.items.size());
  for (std::size_t i = 0; i < r.items.size(); ++i) {
    EXPECT_EQ(j["items"][i].at("name"), r.items[i].name);
    EXPECT_EQ(j["items"][i].at("status"), std::string(status_name(r.items[i].status)));
    EXPECT_EQ(j["items"][i].at("found"), r.items[i].found);
    EXPECT_EQ(j["items"][i].at("fix"), r.items[i].fix);
  }
  EXPECT_EQ(j.at("summary").at("fail"), r.count(Status::kFail));
  EXPECT_EQ(j.at("summary").at("warn"), r.count(Status::kWarn));
  EXPECT_EQ(j.at("summary").at("ok"), r.count(Status::kOk));
  EXPECT_EQ(j.at("fast_cpu"), 1);
}

TEST(Doctor, KernelCpuListsParse) {
  using V = std::vector<int>;
  EXPECT_EQ(parse_cpu_list("0-2,5", 7), V({0, 1, 2, 5}));
  EXPECT_EQ(parse_cpu_list("1", 1), V({1}));
  EXPECT_EQ(parse_cpu_list("", 1), V());
  EXPECT_EQ(parse_cpu_list("1-7:2/4", 7), V({1, 2, 5, 6}));
  EXPECT_EQ(parse_cpu_list("all", 3), V({0, 1, 2, 3}));
  EXPECT_EQ(parse_cpu_list("2-N", 3), V({2, 3}));
  EXPECT_EQ(parse_cpu_list("3,1,1", 3), V({1, 3}));
  EXPECT_FALSE(parse_cpu_list("3-1", 3));
  EXPECT_FALSE(parse_cpu_list("x", 3));
  EXPECT_FALSE(parse_cpu_list("1-3:3/2", 3));
  EXPECT_FALSE(parse_cpu_list("1,", 3));
}

// The probe's findings are the kernel's: what the calls returned and what it reports agree.
TEST(Doctor, TheProbeReportsWhatTheKernelSays) {
  Layout layout;
  layout.fast_cpu = 0;  // on every machine
  const ProcessFacts f = probe_this_process(layout);
  if (f.probe.fifo_error == 0) {
    EXPECT_EQ(f.probe.policy_seen, SCHED_FIFO);
    EXPECT_EQ(f.probe.priority_seen, 80);
    EXPECT_GE(f.probe.fifo_slack_ns, 0);
  } else {
    EXPECT_NE(f.probe.policy_seen, SCHED_FIFO);
  }
  if (f.probe.affinity_error == 0) {
    EXPECT_EQ(f.probe.cpus_seen, std::vector<int>{0});
  }
  EXPECT_FALSE(f.probe.cpus_seen.empty());
  EXPECT_GE(f.timer_slack_ns, 0);
  // This thread was left alone.
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
}

}  // namespace
}  // namespace ehlc::io::doctor
