// `ehlc doctor`: whether this machine is fit to run the controller node in real time
// (io/tools/doctor.h), as a table or one JSON document; read-only.
#include <iostream>
#include <memory>

#include "commands.h"
#include "ehlc/io/tools/doctor.h"

namespace ehlc::cli {
namespace {

struct DoctorArgs {
  io::doctor::Layout layout;
  bool json = false;
};

// Exit code 6 when an item failed (main.cpp).
constexpr int kExitDoctorFailed = 6;

int run_doctor(const DoctorArgs& a) {
  const io::doctor::ProcessFacts facts = io::doctor::probe_this_process(a.layout);
  const io::doctor::Report report = io::doctor::inspect("/", a.layout, facts);
  if (a.json) {
    std::cout << io::doctor::to_json(report, a.layout).dump(2) << "\n";
  } else {
    std::cout << "ehlc doctor: can this machine run the controller node in real time? (the fast thread alone on CPU "
              << a.layout.fast_cpu << " at SCHED_FIFO " << a.layout.fast_priority
              << ", the DDS I/O thread at SCHED_FIFO " << a.layout.io_priority << " and the rest on the other CPUs)\n";
    io::doctor::print_table(report, std::cout);
  }
  return report.count(io::doctor::Status::kFail) > 0 ? kExitDoctorFailed : 0;
}

}  // namespace

Command add_doctor_command(CLI::App& app) {
  auto a = std::make_shared<DoctorArgs>();
  CLI::App* cmd = app.add_subcommand(
      "doctor", "Check whether this machine can run the controller node in real time (read-only; exit 6 on a FAIL)");
  cmd->add_option("--fast-cpu", a->layout.fast_cpu, "The fast thread's CPU, to be isolated")
      ->check(CLI::Range(0, 1023))
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "One JSON document: every item's name, status, found and fix");
  return {cmd, [a] { return run_doctor(*a); }};
}

}  // namespace ehlc::cli
