// The latency benchmark's blocks of ours over DDS (latency_dds.h).
#include "latency_dds.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "ehlc/io/base/process.h"
#include "ehlc/io/base/stop.h"
#include "ehlc/io/dds/transport.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/rt/realtime_setup.h"
#include "latency_ours.h"
#include "latency_setup.h"
#include "latency_work_dir.h"

namespace ehlc::io::latency_bench {
namespace {

// The plant node's place: CPU 0 with its own real-time setup (`--rt`: its loop at SCHED_FIFO
// 62, its receive threads at 65), below our DDS I/O command thread (70) and the fast thread (80,
// CPU 1), above a NIC's IRQ threads (50), Cyclone's, the learner's and telemetry's normal threads.
constexpr int kPlantNodePriority = 62;
// Its command watchdog: 100 ms without a command, at least 100 periods: twice the product's
// default, as the DDS tests' (200 until issue 30's I/O threads that sleep).
constexpr double kPlantWatchdogSeconds = 0.1;
constexpr std::uint32_t kPlantWatchdogPeriods = 100;

// `taskset -c 0 ehlc plant-node --timing realtime --rt ...` (its loop at SCHED_FIFO 62, its
// receive threads at 65: docs/deploy.md; `chrt -f 50` until issue 30): the embedded lab rig,
// any run at the period from y0, ending by itself a minute after the block should have.
std::vector<std::string> plant_node_command(const Options& o, std::int64_t rate_hz, double y0, double seconds) {
  std::ostringstream y;
  y << std::setprecision(17) << y0;
  return {kTaskset,
          "-c",
          std::to_string(kSlowCpu),
          o.ehlc_program.string(),
          "plant-node",
          "--timing",
          "realtime",
          "--rt",
          "--domain",
          std::to_string(o.domain),
          "--period-us",
          std::to_string(period_ns_of(rate_hz) / 1000),
          "--initial-position-m",
          y.str(),
          "--watchdog-periods",
          std::to_string(std::max<std::uint64_t>(kPlantWatchdogPeriods, ticks_of(rate_hz, kPlantWatchdogSeconds))),
          "--max-seconds",
          std::to_string(static_cast<long>(std::ceil(seconds)) + 60)};
}

// Our side of a block over DDS: as `ehlc run --dds --timing realtime --rt` describes a run.
dds::RunInfo dds_run(const PlantConfig& rig, const rt::RuntimeConfig& c, double y0, std::size_t index) {
  dds::RunInfo d;
  d.run_index = static_cast<std::uint32_t>(index);
  d.run_count = 1;
  d.scenario_name = "ehlc bench latency";
  d.run_name = "block " + std::to_string(index + 1);
  d.parameter_hash = dds::parameter_hash(rig.params, rig.drift, rig.noise);
  d.seed = 1;
  d.period_ns = c.loop.period_ns;
  d.substep_s = rig.params.substep_s;
  d.ticks = c.loop.ticks;
  d.initial_position_m = y0;
  return d;
}

}  // namespace

std::string dds_text() {
  return "ours against ehlc plant-node --timing realtime (a fresh one per block, CPU " + std::to_string(kSlowCpu) +
         ", SCHED_FIFO " + std::to_string(kPlantNodePriority) +
         ", --rt) over DDS on the loopback interface: our DDS I/O threads at SCHED_FIFO 70 and 62 on CPU 0, "
         "Cyclone's receive threads at 65, telemetry published";
}

std::optional<Block> run_our_block_over_dds(const Options& o, std::int64_t rate_hz, std::uint64_t ticks, double seconds,
                                            std::size_t index, const std::filesystem::path& work,
                                            std::vector<std::string>& applied) {
  StopFlag unstoppable;  // without a stop request's source
  StopFlag& stop = o.stop != nullptr ? *o.stop : unstoppable;
  const OurSetup s(rate_hz, ticks);
  const double y0 = s.reference.at(0.0);
  ReferenceSetpoints setpoints(s.reference, s.runtime.loop.period_ns);
  const std::filesystem::path plant_log = work / "plant-node.log";
  const std::filesystem::path controller_log = work / "controller.log";
  ChildProcess plant = start_tool(plant_node_command(o, rate_hz, y0, seconds), plant_log);
  const auto failed = [&](const std::string& what) {
    return std::runtime_error("block " + std::to_string(index + 1) + " over DDS: " + what + "\nthe plant node's log:" +
                              log_tail(plant_log) + "\nthe controller's log:" + log_tail(controller_log));
  };
  TrackingError tracking;
  std::optional<CompensationResult> r;
  dds::LinkReport link;
  {
    std::ofstream log(controller_log);
    dds::NodeOptions n;
    n.domain = static_cast<dds_domainid_t>(o.domain);
    n.timing = LinkTiming::kRealtime;
    n.peer_timeout = std::chrono::seconds(20);
    dds::Controller controller(n, stop);
    controller.await_enable("latency block", log);
    if (stop.requested()) return std::nullopt;
    try {
      r.emplace(controller.run(
          dds_run(s.rig, s.runtime, y0, index), s.law, s.initial, s.runtime, setpoints,
          [&tracking](const CompensationRecord& rec) { tracking.add_from_telemetry(rec); }, log));
    } catch (const rt::RealtimeRefused&) {
      throw;
    } catch (const std::exception& e) {
      log.flush();
      throw failed(e.what());
    }
    link = controller.last_report();
  }
  const std::optional<ExitStatus> status = plant.wait_for(std::chrono::seconds(10));
  if (stop.requested()) return std::nullopt;
  if (!status) throw failed("the plant node did not end within 10 s of the run");
  if (!status->ok()) throw failed("the plant node exited with status " + std::to_string(status->code));
  if (applied.empty()) applied = r->realtime.applied;
  Block b = our_block(*r, ticks, tracking);
  b.dds_states = link.pump.states;
  b.dds_commands = link.pump.commands;
  b.dds_added.add(link.pump.added_latency);
  return b;
}

}  // namespace ehlc::io::latency_bench
