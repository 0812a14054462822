// ehlc echo TOPIC: the samples of one DDS topic as they arrive, one line each (io/nodes/echo.h).
#include <signal.h>

#include <csignal>
#include <iostream>
#include <memory>

#include "commands.h"
#include "ehlc/io/nodes/echo.h"

namespace ehlc::cli {
namespace {

struct EchoArgs {
  std::string topic;
  io::dds::EchoOptions echo;
  int domain = 0;
};

// Set by SIGINT or SIGTERM: echo stops at its next look (within 100 ms) and exits 0.
volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_stop_signal(int /*signal*/) { g_stop = 1; }

// SIGINT and SIGTERM end the echo cleanly; a second one, while it ends, kills (SA_RESETHAND).
void catch_stop_signals() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  action.sa_flags = static_cast<int>(SA_RESETHAND);  // the bit is 1U << 31, the field an int
  (void)sigemptyset(&action.sa_mask);
  (void)sigaction(SIGINT, &action, nullptr);
  (void)sigaction(SIGTERM, &action, nullptr);
}

int run_echo(EchoArgs& a) {
  a.echo.domain = static_cast<dds_domainid_t>(a.domain);
  catch_stop_signals();
  (void)io::dds::echo(a.topic, a.echo, std::cout, [] { return g_stop != 0; });
  return 0;
}

}  // namespace

Command add_echo_command(CLI::App& app) {
  auto a = std::make_shared<EchoArgs>();
  CLI::App* c = app.add_subcommand("echo", "Print the samples of a DDS topic as they arrive, one line each");
  c->add_option("topic", a->topic, "The topic (ehlc topics lists them; e.g. ehlc_actuator_state)")->required();
  c->add_option("--domain", a->domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  c->add_option_function<int>(
       "--actuator", [a](const int& id) { a->echo.actuator = static_cast<std::uint16_t>(id); },
       "Only the samples of this actuator_id (default: every axis)")
      ->check(CLI::Range(0, 65535));
  c->add_option("--count", a->echo.count, "Exit after printing this many samples (0: no limit)")->capture_default_str();
  c->add_option("--max-seconds", a->echo.max_seconds, "Exit after this long (0: no limit)")
      ->check(io::FiniteRange(0.0, 1e9))
      ->capture_default_str();
  c->add_option("--every", a->echo.every, "Print the first of every K samples")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c->add_flag("--json", a->echo.json, "One JSON object per line, strings in full");
  return {c, [a] { return run_echo(*a); }};
}

}  // namespace ehlc::cli
