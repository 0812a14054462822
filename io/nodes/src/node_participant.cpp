// Cyclone's side of a node's process (nodes/controller_node.h): the participant created where
// Cyclone's threads inherit a normal thread's scheduling, and its receive threads raised to
// their real-time priority.
#include "ehlc/io/nodes/controller_node.h"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "ehlc/rt/process_setup.h"

namespace ehlc::io::dds {

Participant make_node_participant(dds_domainid_t domain) {
  // Cyclone's threads get the default stack size: at most 1 MiB, ample for them, keeps
  // mlockall's locked memory small (glibc's default follows RLIMIT_STACK, often 8 MiB). A
  // smaller default set by the process's real-time setup (rt/process_setup.h) stays.
  constexpr std::size_t kMaxStack = std::size_t{1} << 20;
  pthread_attr_t attr;
  std::size_t current = 0;
  if (pthread_getattr_default_np(&attr) == 0) {
    (void)pthread_attr_getstacksize(&attr, &current);
    (void)pthread_attr_destroy(&attr);
  }
  if ((current == 0 || current > kMaxStack) && pthread_attr_init(&attr) == 0) {
    (void)pthread_attr_setstacksize(&attr, kMaxStack);
    (void)pthread_setattr_default_np(&attr);
    (void)pthread_attr_destroy(&attr);
  }
  struct Creation {
    dds_domainid_t domain;
    std::optional<Participant> participant;
    std::exception_ptr failure;
  } c{domain, std::nullopt, nullptr};
  // A thread on CPU 0 at the caller's scheduling: the threads Cyclone starts inherit both.
  // The nodes' main threads are normal; a plant node started under `chrt -f 50` (as the
  // latency benchmark starts it) has every Cyclone thread at FIFO 50, as a drive's would be.
  const auto create = [](void* arg) -> void* {
    auto& cr = *static_cast<Creation*>(arg);
    (void)rt::apply_realtime_to_this_thread({.enabled = true, .fifo = false, .cpu = 0, .prefault_stack_bytes = 0},
                                            "participant");
    try {
      cr.participant.emplace(cr.domain);
    } catch (...) {
      cr.failure = std::current_exception();
    }
    return nullptr;
  };
  // Unnamed: the threads Cyclone starts carry its name (the main thread's) until they name
  // themselves, which is what wait_until_threads_are_named (below) waits for. Named
  // "ehlc-dds-setup", it let that wait return at once, and the receive threads were looked for
  // before they had their names (a plant node's --require-rt then refused to start).
  // Its own stack, not the default: with shared memory configured, iceoryx's runtime set-up
  // (iox_runtime_init under dds_create_participant) takes more than the real-time set-up's
  // 512 KiB default (PosixUser::getGroups overran it: a SIGSEGV, docs/dds.md). The thread
  // ends once the participant exists, and its stack with it.
  constexpr std::size_t kCreatorStack = std::size_t{8} << 20;
  pthread_t creator{};
  int err = pthread_attr_init(&attr);
  if (err == 0) err = pthread_attr_setstacksize(&attr, kCreatorStack);
  if (err == 0) err = pthread_create(&creator, &attr, +create, &c);
  (void)pthread_attr_destroy(&attr);
  if (err != 0) throw std::system_error(err, std::generic_category(), "the participant's creator thread");
  (void)pthread_join(creator, nullptr);
  if (c.failure) std::rethrow_exception(c.failure);
  return std::move(*c.participant);
}

namespace {

std::string thread_name(const std::filesystem::path& task) {
  std::ifstream comm(task / "comm");
  std::string name;
  std::getline(comm, name);
  return name;
}

// A thread names itself once it runs (Cyclone's does, in ddsrt's start routine): until then it
// carries the main thread's name. Cyclone's threads exist once their participant does, so this
// waits, at most a second, until no thread but the main one carries that name.
void wait_until_threads_are_named() {
  const std::filesystem::path self = "/proc/self/task";
  const std::string main_tid = std::to_string(getpid());
  const std::string main_name = thread_name(self / main_tid);
  const auto unnamed = [&] {
    std::error_code ec;
    for (const auto& task : std::filesystem::directory_iterator(self, ec))
      if (task.path().filename() != main_tid && thread_name(task.path()) == main_name) return true;
    return false;
  };
  for (int i = 0; i < 1000 && unnamed(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

}  // namespace

rt::RealtimeReport raise_receive_threads(int priority) {
  wait_until_threads_are_named();
  rt::RealtimeReport r;
  const std::string what = "Cyclone's receive threads: SCHED_FIFO priority " + std::to_string(priority);
  std::vector<std::string> raised;
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    const std::string name = thread_name(task.path());
    if (name != "recv" && name != "recvUC" && name != "recvMC") continue;
    const auto tid = static_cast<pid_t>(std::stol(task.path().filename().string()));
    const sched_param p{.sched_priority = priority};
    std::string refused = what;
    refused.append(": ").append(name).append(": ");
    if (sched_setscheduler(tid, SCHED_FIFO, &p) != 0) {
      r.not_applied.push_back(refused.append(std::generic_category().message(errno)));
      continue;
    }
    sched_param now{};
    if (sched_getscheduler(tid) != SCHED_FIFO || sched_getparam(tid, &now) != 0 || now.sched_priority != priority) {
      r.not_applied.push_back(refused.append("the kernel reports otherwise (sched_getscheduler)"));
      continue;
    }
    raised.push_back(name);
  }
  if (!raised.empty()) {
    std::string names;
    for (const std::string& n : raised) names += (names.empty() ? " (" : ", ") + n;
    r.applied.push_back(what + names + ", sched_getscheduler)");
  } else if (r.not_applied.empty()) {
    r.not_applied.push_back(what + ": none found among this process's threads");
  }
  return r;
}

}  // namespace ehlc::io::dds
