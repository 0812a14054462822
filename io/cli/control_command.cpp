// `ehlc control`: the control runtime on its own, P regulator and compensator h*(y_ref, v, y)
// learning online, against the simulated actuator.
#include <cmath>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "checkpoint_options.h"
#include "commands.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/names.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/rig/local_run.h"
#include "realtime_options.h"

namespace ehlc::cli {
namespace {

struct ControlArgs {
  io::LocalRunOptions driver;
  std::string params;  ///< empty: the embedded lab-rig
  rt::Mode mode = rt::Mode::kLockstep;
  double seconds = 20.0;
  double period_us = 1000.0;
  double learn_from_s = 0.0;
  bool no_learn = false;
  bool no_compensation = false;
  io::Learning learning = io::Learning::kDefault;
};

void add_loop_options(CLI::App& cmd, ControlArgs& a) {
  add_choice(cmd, "--mode", a.mode, io::kRuntimeNames, "How the ticks are run (docs/runtime.md)");
  cmd.add_option("--seconds", a.seconds, "Run length in plant seconds")
      ->check(io::FiniteRange(0.001, 1e6))
      ->capture_default_str();
  cmd.add_option("--period-us", a.period_us, "Control period (1000 = 1 kHz, 100 = 10 kHz)")
      ->check(io::FiniteRange(10.0, 1e6))
      ->capture_default_str();
  cmd.add_option("--batch", a.driver.runtime.schedule.batch_ticks, "Learning batch in ticks")
      ->check(CLI::Range(1, 4000))
      ->capture_default_str();
  cmd.add_option("--lag", a.driver.runtime.schedule.activation_lag_ticks, "Snapshot activation lag in ticks")
      ->check(CLI::Range(1, 4000))
      ->capture_default_str();
}

void add_law_options(CLI::App& cmd, ControlArgs& a) {
  cmd.add_option("--learn-from", a.learn_from_s, "Switch learning on at this time (s)")
      ->check(io::FiniteRange(0.0, 1e6));
  cmd.add_flag("--no-learn", a.no_learn, "Keep the compensator fixed");
  cmd.add_flag("--no-compensation", a.no_compensation, "The P regulator alone");
  cmd.add_option("--model", a.driver.model_path, "Initial compensator h*(y_ref, v, y) (.ehlc)")
      ->check(CLI::ExistingFile);
  add_choice(cmd, "--anticipation", a.driver.law.anticipation, io::kAnticipationNames,
             "The speed h* is asked at: the measured (none, the paper's eq. 6) or the reference's "
             "(reference-velocity, the scenarios' default; docs/scenarios.md)");
  add_choice(cmd, "--learning", a.learning, io::kLearningNames,
             "What h* learns by (docs/scenarios.md); default: feedback-error with --anticipation "
             "reference-velocity, recency-mean without, as in a scenario");
  cmd.add_option("--anticipation-lead", a.driver.law.anticipation_lead_s,
                 "With --anticipation reference-velocity: h* asked at v_ref + lead a_ref (s)")
      ->check(io::FiniteRange(0.0, 0.5));
  add_checkpoint_options(cmd, a.driver.checkpoint);
  cmd.get_option("--resume")->excludes("--model");
}

void add_io_options(CLI::App& cmd, ControlArgs& a) {
  cmd.add_option("--params", a.params, "Plant parameter file")->check(CLI::ExistingFile);
  cmd.add_option("--csv", a.driver.csv_path, "Write telemetry, one row per tick");
  cmd.add_flag("--rt", a.driver.realtime_setup,
               "Real-time setup (implies --mode realtime): the process's (mlockall, small thread stacks, "
               "mallopt, cpu_dma_latency 0) and the fast thread's (SCHED_FIFO 80 on CPU 1), reported first");
  cmd.add_flag("--require-rt", a.driver.require_realtime,
               "As --rt, and any refused setting is an error (exit 7) before a command is written");
}

// The options in ticks of the control period.
io::LocalRunOptions driver_options(const ControlArgs& a) {
  io::LocalRunOptions d = a.driver;
  d.realtime_setup = d.realtime_setup || d.require_realtime;
  d.runtime.loop.mode = a.mode;
  // The thread settings apply to the real-time mode's threads: --rt makes a lockstep run real time.
  if (d.realtime_setup && a.mode == rt::Mode::kLockstep) d.runtime.loop.mode = rt::Mode::kRealtime;
  d.runtime.loop.period_ns = static_cast<std::int64_t>(a.period_us * 1e3);
  d.runtime.loop.ticks = static_cast<std::uint64_t>(std::llround(a.seconds * 1e6 / a.period_us));
  d.runtime.schedule.learn = !a.no_learn && a.learning != io::Learning::kOff;
  if (a.no_compensation) d.law.topology = control::Topology::kPOnly;
  // As in a scenario: the project's default learning for the compensator and the speed it is asked at.
  const io::Learning learning =
      a.learning == io::Learning::kDefault ? io::default_learning(d.law.topology, d.law.anticipation) : a.learning;
  d.law.learning_rule = io::learning_rule(learning);
  d.runtime.schedule.learn_from_tick = static_cast<std::uint64_t>(std::llround(a.learn_from_s * 1e6 / a.period_us));
  return d;
}

int run(const ControlArgs& a) {
  io::LocalRunOptions options = driver_options(a);
  if (options.law.anticipation_lead_s > 0.0 && options.law.anticipation != control::Anticipation::kReferenceVelocity) {
    throw std::invalid_argument(
        "--anticipation-lead needs --anticipation reference-velocity (it leads the reference's "
        "velocity)");
  }
  const bool ahead = options.law.topology == control::Topology::kIndirect &&
                     options.law.anticipation == control::Anticipation::kReferenceVelocity;
  // First: before the signal thread and the run's threads exist, reported before the first tick.
  const auto process = setup_realtime_process(options.realtime_setup, options.require_realtime, std::cout);
  io::StopFlag stop;
  io::stop_on_signals(stop);  // before any thread starts: SIGINT, SIGTERM, SIGHUP, SIGQUIT stop the axis in order
  options.stop = &stop;
  const std::string learning = options.runtime.schedule.learn
                                   ? std::string(control::learning_rule_name(options.law.learning_rule)) + " learning"
                                   : "no learning";
  std::cout << "ehlc control: P regulator + fuzzy compensator h*(y_ref, " << (ahead ? "v_ref" : "v") << ", y), "
            << learning << ", on the simulated actuator\n"
            << std::flush;  // the loop is about to start: what a test that signals it waits for
  const rt::StopReport r = io::run_local(io::load_plant(a.params), options, std::cout);
  if (stop.requested()) std::cout << "stopped     on " << stop.why() << "\n";
  return io::exit_code(r);
}

}  // namespace

Command add_control_command(CLI::App& app) {
  auto args = std::make_shared<ControlArgs>();
  CLI::App* cmd = app.add_subcommand(
      "control", "Run the control runtime (P + fuzzy compensator, online learning) on the simulated actuator");
  add_loop_options(*cmd, *args);
  add_law_options(*cmd, *args);
  add_io_options(*cmd, *args);
  return {cmd, [args] { return run(*args); }};
}

}  // namespace ehlc::cli
