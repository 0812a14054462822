#include "ehlc/rt/doorbell.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <ctime>
#include <system_error>

namespace ehlc::rt {

Doorbell::Doorbell() : fd_(eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd (the slow threads' doorbell)");
}

Doorbell::~Doorbell() { (void)close(fd_); }

// [rt-begin] rung by the fast thread
void Doorbell::ring_from_rt() noexcept {
  const std::uint64_t one = 1;
  // EAGAIN only if the counter were full: the bell has rung already, which is all a ring says.
  (void)write(fd_, &one, sizeof one);
  ++rings_;
}
// [rt-end]

bool Doorbell::wait(std::int64_t timeout_ns) noexcept {
  ++wakeups_;
  pollfd p{fd_, POLLIN, 0};
  const std::int64_t ns = timeout_ns > 0 ? timeout_ns : 0;
  const timespec timeout{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  if (ppoll(&p, 1, &timeout, nullptr) <= 0) return false;
  std::uint64_t count = 0;
  return read(fd_, &count, sizeof count) == static_cast<ssize_t>(sizeof count);
}

}  // namespace ehlc::rt
