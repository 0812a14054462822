// ehlc_test_state_intruder: state_intruder.h as a process of its own, so that it can hold an
// identity of its own (EHLC_DDS_SECURITY) beside the nodes: tests/io/nodes/security_nodes_test.sh runs it
// with the granted plant identity. It writes plausible states for the axis, numbered above the
// plant's, until SIGINT or SIGTERM or --max-seconds, then prints what it wrote and how many
// readers of other participants its writer matched at most (what security admitted it to).
//
//   ehlc_test_state_intruder --domain D [--actuator A] [--max-seconds S] [--nan]
#include <csignal>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>

#include "state_intruder.h"

namespace {

std::atomic<bool> stopped{false};
extern "C" void on_signal(int /*sig*/) { stopped.store(true); }

}  // namespace

int main(int argc, char** argv) {
  int domain = -1;
  int axis = 1;
  double max_seconds = 60.0;
  bool not_finite = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool more = i + 1 < argc;
    if (a == "--domain" && more) {
      domain = std::atoi(argv[++i]);
    } else if (a == "--actuator" && more) {
      axis = std::atoi(argv[++i]);
    } else if (a == "--max-seconds" && more) {
      max_seconds = std::atof(argv[++i]);
    } else if (a == "--nan") {
      not_finite = true;
    } else {
      std::fprintf(stderr, "usage: %s --domain D [--actuator A] [--max-seconds S] [--nan] (not: %s)\n", argv[0],
                   a.c_str());
      return 2;
    }
  }
  if (domain < 0) {
    std::fprintf(stderr, "%s: --domain is required\n", argv[0]);
    return 2;
  }
  (void)std::signal(SIGINT, on_signal);
  (void)std::signal(SIGTERM, on_signal);
  try {
    ehlc::test::StateIntruder intruder(static_cast<dds_domainid_t>(domain),
                                       {.axis = static_cast<std::uint16_t>(axis), .not_finite = not_finite});
    std::printf("state intruder: writing states for axis %d on domain %d\n", axis, domain);
    std::fflush(stdout);
    std::uint32_t most = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(max_seconds);
    while (!stopped.load() && std::chrono::steady_clock::now() < until) {
      most = std::max(most, intruder.readers_of_others());
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    intruder.stop();
    std::printf("state intruder: wrote %llu states; its writer matched at most %u readers of other participants\n",
                static_cast<unsigned long long>(intruder.written()), most);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "state intruder: %s\n", e.what());
    return 1;
  }
}
