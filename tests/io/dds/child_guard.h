// For the DDS tests that fork a peer process: kills and reaps the child however the test ends
// (an assertion, an exception). The child also dies with its parent (PR_SET_PDEATHSIG).
#pragma once

#include <signal.h>
#include <sys/wait.h>

namespace ehlc::test {

class ChildGuard {
 public:
  explicit ChildGuard(pid_t pid) noexcept : pid_(pid) {}
  ChildGuard(const ChildGuard&) = delete;
  ChildGuard& operator=(const ChildGuard&) = delete;
  ~ChildGuard() {
    (void)kill(pid_, SIGKILL);
    int status = 0;
    (void)waitpid(pid_, &status, 0);
  }

 private:
  pid_t pid_;
};

}  // namespace ehlc::test
