// `ehlc plant-node` as its own process for the tests against a real plant node: killed with the
// test (and with this process: PR_SET_PDEATHSIG), its standard output in a log if given. Its
// command watchdog is 500 periods unless given and its time limit 50 s: these tests are not about the
// watchdog (dds.Nodes.refusals is), and a loaded CI machine stalls an unprivileged controller for
// more than the default 50 ms.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace ehlc::test {

class PlantProcess {
 public:
  /// `more`: further arguments (--params FILE, --drive FILE, --watchdog-periods N...).
  explicit PlantProcess(const std::string& domain, const char* timing = "realtime", const std::string& log = "",
                        const std::vector<std::string>& more = {}) {
    std::vector<std::string> args = {EHLC_BINARY, "plant-node", "--timing",      timing,
                                     "--domain",  domain,       "--max-seconds", "50"};
    if (std::find(more.begin(), more.end(), "--watchdog-periods") == more.end()) {
      args.insert(args.end(), {"--watchdog-periods", "500"});
    }
    args.insert(args.end(), more.begin(), more.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      (void)prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (!log.empty()) {
        const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) (void)dup2(fd, STDOUT_FILENO);
      }
      execv(EHLC_BINARY, argv.data());
      _exit(127);
    }
  }
  /// Its exit status once it has ended by itself, waiting at most `timeout`.
  std::optional<int> wait(std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0 && std::chrono::steady_clock::now() < until) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return std::nullopt;
  }
  /// Sends it `sig` (SIGSTOP, SIGCONT) while it runs.
  void signal(int sig) const {
    if (pid_ > 0) (void)kill(pid_, sig);
  }
  PlantProcess(const PlantProcess&) = delete;
  PlantProcess& operator=(const PlantProcess&) = delete;
  ~PlantProcess() {
    if (pid_ > 0) {
      (void)kill(pid_, SIGCONT);
      (void)kill(pid_, SIGKILL);
      (void)waitpid(pid_, nullptr, 0);
    }
  }

 private:
  pid_t pid_ = -1;
};

}  // namespace ehlc::test
