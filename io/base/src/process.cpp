// Child processes (process.h).
#include "ehlc/io/base/process.h"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace ehlc::io {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds kPoll{10};  // how often a wait looks whether a child has ended
constexpr std::chrono::seconds kKillWait{5};    // the longest a kill waits for the child to be reaped

ExitStatus status_of(int status) {
  if (WIFEXITED(status)) return {WEXITSTATUS(status), 0};
  const int sig = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return {128 + sig, sig};
}

std::string name_of_entry(const std::string& entry) { return entry.substr(0, entry.find('=')); }

// This process's environment with `extra`'s entries in place of those of the same names.
std::vector<std::string> environment_with(const std::vector<std::string>& extra) {
  std::vector<std::string> env(extra);
  for (char** e = environ; *e != nullptr; ++e) {
    std::string entry(*e);
    const std::string name = name_of_entry(entry);
    const bool replaced =
        std::any_of(extra.begin(), extra.end(), [&name](const std::string& x) { return name_of_entry(x) == name; });
    if (!replaced) env.push_back(std::move(entry));
  }
  return env;
}

// argv or envp: the strings' pointers, then a null.
std::vector<char*> pointers_to(std::vector<std::string>& strings) {
  std::vector<char*> p;
  p.reserve(strings.size() + 1);
  for (std::string& s : strings) p.push_back(s.data());
  p.push_back(nullptr);
  return p;
}

// posix_spawn's attributes for `o`: the signal mask and defaults, the process group.
void set_attributes(posix_spawnattr_t& attr, const ChildOptions& o) {
  int flags = 0;
  if (o.default_signals) {
    sigset_t none;
    sigset_t stops;
    (void)sigemptyset(&none);
    (void)sigemptyset(&stops);
    for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE}) (void)sigaddset(&stops, sig);  // stop.h's
    (void)posix_spawnattr_setsigmask(&attr, &none);
    (void)posix_spawnattr_setsigdefault(&attr, &stops);
    flags |= POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF;
  }
  if (o.own_group) {
    (void)posix_spawnattr_setpgroup(&attr, 0);
    flags |= POSIX_SPAWN_SETPGROUP;
  }
  (void)posix_spawnattr_setflags(&attr, static_cast<short>(flags));
}

}  // namespace

std::string ExitStatus::text() const {
  return signal != 0 ? "signal " + std::to_string(signal) : "exit " + std::to_string(code);
}

ChildProcess::ChildProcess(ChildOptions o) : name_(o.argv.at(0)), own_group_(o.own_group) {
  const std::vector<char*> args = pointers_to(o.argv);
  std::vector<std::string> env_text;
  if (!o.environment.empty()) env_text = environment_with(o.environment);
  const std::vector<char*> env = pointers_to(env_text);
  posix_spawn_file_actions_t actions;
  (void)posix_spawn_file_actions_init(&actions);
  (void)posix_spawn_file_actions_addopen(&actions, 1, o.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  (void)posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawnattr_t attr;
  (void)posix_spawnattr_init(&attr);
  set_attributes(attr, o);
  const int rc =
      posix_spawnp(&pid_, args[0], &actions, &attr, args.data(), o.environment.empty() ? environ : env.data());
  (void)posix_spawnattr_destroy(&attr);
  (void)posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    pid_ = 0;
    throw std::runtime_error("cannot start " + name_ + ": " + std::generic_category().message(rc));
  }
  if (o.cpu) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(*o.cpu), &set);
    (void)sched_setaffinity(pid_, sizeof set, &set);
  }
}

ChildProcess::ChildProcess(ChildProcess&& other) noexcept
    : name_(std::move(other.name_)), pid_(std::exchange(other.pid_, 0)), own_group_(other.own_group_) {}

ChildProcess& ChildProcess::operator=(ChildProcess&& other) noexcept {
  if (this != &other) {
    kill_now();
    name_ = std::move(other.name_);
    pid_ = std::exchange(other.pid_, 0);
    own_group_ = other.own_group_;
  }
  return *this;
}

ChildProcess::~ChildProcess() { kill_now(); }

void ChildProcess::kill_now() noexcept {
  if (pid_ <= 0) return;
  (void)::kill(own_group_ ? -pid_ : pid_, SIGKILL);
  // At most kKillWait: a child stuck in the kernel (uninterruptible sleep) is left to init
  // rather than hanging whoever ends with it.
  const auto until = Clock::now() + kKillWait;
  while (pid_ > 0 && !reap(false) && Clock::now() < until) std::this_thread::sleep_for(kPoll);
}

std::optional<ExitStatus> ChildProcess::reap(bool block) {
  if (pid_ <= 0) return std::nullopt;
  siginfo_t info{};
  // WNOWAIT: an ended child stays a zombie, its pid (its group's id) still ours, until what it
  // left of its group (stress-ng's workers) is killed; then it is reaped.
  while (waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOWAIT | (block ? 0 : WNOHANG)) != 0) {
    if (errno != EINTR) {  // not our child any more: reaped by someone else
      pid_ = 0;
      return std::nullopt;
    }
  }
  if (info.si_pid != pid_) return std::nullopt;  // still running
  if (own_group_) (void)::kill(-pid_, SIGKILL);
  int status = 0;
  (void)waitpid(pid_, &status, 0);
  pid_ = 0;
  return status_of(status);
}

std::optional<ExitStatus> ChildProcess::wait_for(std::chrono::milliseconds timeout, const StopFlag* stop) {
  const auto until = Clock::now() + timeout;
  while (pid_ > 0) {
    if (std::optional<ExitStatus> status = reap(false)) return status;
    if (Clock::now() >= until || (stop != nullptr && stop->requested())) return std::nullopt;
    std::this_thread::sleep_for(kPoll);
  }
  return std::nullopt;
}

std::optional<ExitStatus> ChildProcess::stop(int sig, std::chrono::milliseconds grace) {
  if (pid_ <= 0) return std::nullopt;
  (void)::kill(own_group_ ? -pid_ : pid_, sig);  // not reaped yet: the pid (the group's id) is still ours
  std::optional<ExitStatus> status = wait_for(grace);
  if (!status && pid_ > 0) {
    (void)::kill(own_group_ ? -pid_ : pid_, SIGKILL);
    status = wait_for(kKillWait);
  }
  return status;
}

std::optional<std::pair<std::size_t, ExitStatus>> wait_for_any(std::span<ChildProcess* const> children) {
  for (;;) {
    bool any = false;
    for (std::size_t i = 0; i < children.size(); ++i) {
      if (!children[i]->running()) continue;
      any = true;
      if (std::optional<ExitStatus> status = children[i]->wait_for(std::chrono::milliseconds(0))) {
        return std::pair{i, *status};
      }
    }
    if (!any) return std::nullopt;
    std::this_thread::sleep_for(kPoll);
  }
}

std::string find_on_path(const std::string& name) {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): nothing in this program sets the environment
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + name;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

std::vector<std::string> last_lines(const std::filesystem::path& file, std::size_t count) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) {
    if (!l.empty()) lines.push_back(l);
  }
  if (lines.size() > count) lines.erase(lines.begin(), lines.end() - static_cast<std::ptrdiff_t>(count));
  return lines;
}

}  // namespace ehlc::io
