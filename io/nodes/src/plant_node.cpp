// `ehlc plant-node` (nodes/plant_node.h): the node's endpoints and drive file, then the runs
// one after another: each controller's description answered with the node's own, compared,
// the endpoints matched, the run served and summed up (plant_node_impl.h).
#include "ehlc/io/nodes/plant_node.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "ehlc/io/base/realtime_report.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/dds/exposure.h"
#include "ehlc/io/files/drive_limits.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/realtime_setup.h"
#include "plant_node_impl.h"

namespace ehlc::io::plant_node {

Node::Node(const PlantNodeOptions& o, StopFlag& stop, std::ostream& out)
    : o_(o),
      stop_(stop),
      out_(out),
      own_(o, out),
      ep_(o),
      started_(std::chrono::steady_clock::now()),
      clock_origin_ns_(rt::now_ns()) {
  if (o.clock_ppm != 0.0 || o.clock_offset_s != 0.0) {
    out_ << "plant     its own clock: " << o.clock_ppm << " ppm fast, " << o.clock_offset_s
         << " s ahead of this machine's (a simulated second machine)\n";
  }
  round_trips_ = std::make_unique<RoundTrips>();
  if (const std::string warning = dds::exposure_warning(dds::exposure_from_environment(static_cast<int>(o.domain)));
      !warning.empty()) {
    out_ << "warning   " << warning << "\n";
    ep_.events.write(ehlc_EVENT_WARNING, 0, warning);
  }
  if (o.realtime) apply_realtime();
  if (!o.drive.empty()) {
    drive_text_ = read_text_file(o.drive, "drive file");
    // Refused before any run: a drive file that one of the node's plants would refuse.
    for (const plant::ActuatorParams& p : own_.plants()) (void)limits_for(p, 1e-3);
    out_ << "plant     drive limits from " << o.drive.string() << "\n";
  }
}

std::int64_t Node::now() const noexcept {
  const std::int64_t real = rt::now_ns();
  if (o_.clock_ppm == 0.0 && o_.clock_offset_s == 0.0) return real;
  const std::int64_t since = real - clock_origin_ns_;
  return real + std::llround(static_cast<double>(since) * o_.clock_ppm * 1e-6 + o_.clock_offset_s * 1e9);
}

// On the thread that runs the node's loop (this one), after the participant is created at
// normal priority: Cyclone's threads keep theirs, the receive threads are raised by name.
void Node::apply_realtime() {
  rt::RealtimeReport r = rt::apply_realtime_to_this_thread(o_.loop, "plant loop");
  const rt::RealtimeReport receive = dds::raise_receive_threads(o_.receive_priority);
  r.applied.insert(r.applied.end(), receive.applied.begin(), receive.applied.end());
  r.not_applied.insert(r.not_applied.end(), receive.not_applied.begin(), receive.not_applied.end());
  print_realtime_report(r, out_);
  for (const std::string& a : r.applied) ep_.events.write(ehlc_EVENT_REALTIME_SETUP, 0, a);
  for (const std::string& n : r.not_applied) ep_.events.write(ehlc_EVENT_REALTIME_SETUP, 0, "NOT applied: " + n);
  if (o_.require_realtime && !r.not_applied.empty()) throw rt::RealtimeRefused(r.not_applied.front());
}

int Node::serve() {
  std::optional<std::uint32_t> last_index;
  for (;;) {
    const std::optional<dds::ReceivedRun> ctrl = await_controller(last_index);
    if (!ctrl) return finish(0);
    last_index = ctrl->info.run_index;
    last_writer_ = ctrl->writer_participant;
    serve_run(*ctrl);
    if (!o_.service && ctrl->info.run_index + 1 >= ctrl->info.run_count) return finish(0);
  }
}

bool Node::time_up() {
  if (o_.max_seconds > 0 &&
      std::chrono::steady_clock::now() - started_ > std::chrono::duration<double>(o_.max_seconds)) {
    stop_.request("--max-seconds");
  }
  return stop_.requested();
}

std::optional<dds::ReceivedRun> Node::await_controller(std::optional<std::uint32_t> last) {
  out_ << "plant     axis " << o_.axis << ": waiting for a controller on domain " << o_.domain << "\n" << std::flush;
  // A run not served yet: another index, or (a service's plant) another controller, started
  // again and numbering its segments from 0 again.
  const auto fresh = [&](const dds::ReceivedRun& r) {
    return !last || r.info.run_index != *last ||
           (o_.service && std::memcmp(&r.writer_participant, &last_writer_, sizeof last_writer_) != 0);
  };
  if (std::optional<dds::ReceivedRun> r = std::exchange(next_run_, std::nullopt)) {
    if (fresh(*r)) return r;  // came while a held run went on
  }
  while (!time_up()) {
    // Alive only: a run the controller has ended (a plant node started after it) is not served.
    if (std::optional<dds::ReceivedRun> r = dds::take_run(ep_.runs_in.get(), o_.axis, ehlc_ROLE_CONTROLLER, true)) {
      if (fresh(*r)) return r;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return std::nullopt;
}

DriveLimits Node::limits_for(const plant::ActuatorParams& p, double period_s) const {
  const DriveLimits defaults = default_drive_limits(p, period_s);
  if (drive_text_.empty()) return defaults;
  const std::string source = o_.drive.string();
  const toml::table doc = ConfigTable::parse(drive_text_, source);
  return read_drive_limits(ConfigTable(doc, source, ""), defaults, p.stroke_m);
}

void Node::serve_run(const dds::ReceivedRun& ctrl) {
  const std::int64_t described = now();  // the controller numbers no command of this run before
  const OwnRuns::Plant p = own_.plant_for(ctrl.info);
  dds::write_run(ep_.runs_out, o_.axis, p.own);
  const std::vector<std::string> diff = dds::differences(ctrl.info, p.own);
  if (!diff.empty()) {
    std::string text = "run '" + ctrl.info.run_name + "' refused: the controller's description differs:";
    for (const std::string& d : diff) text += " " + d + ";";
    ep_.events.write(ehlc_EVENT_WARNING, ctrl.info.run_index, text);
    throw std::runtime_error(text);
  }
  dds::wait_matched({ep_.states.entity().get()}, {ep_.commands.get()}, ctrl.writer_participant,
                    std::chrono::milliseconds(std::llround(o_.peer_timeout_s * 1e3)), "plant node");
  std::optional<plant::Actuator> fresh;
  std::optional<plant::Actuator>& held_plant = o_.service ? kept_ : fresh;  // a service's: one for the node's life
  if (!held_plant) {
    held_plant.emplace(p.params, p.drift, p.noise, p.own.seed);
    held_plant->reset(p.own.initial_position_m);
  }
  plant::Actuator& actuator = *held_plant;
  run_index_ = ctrl.info.run_index;
  limits_ = limits_for(p.params, static_cast<double>(p.own.period_ns) * 1e-9);
  bind_to(ctrl.writer_participant, described, p.own.period_ns);
  out_ << "plant     drive: " << describe(limits_) << (drive_text_.empty() ? " (the plant's defaults)" : "") << "\n";
  out_ << "plant     run '" << ctrl.info.run_name << "' (" << ctrl.info.run_index + 1 << " of " << ctrl.info.run_count
       << "): " << p.own.ticks << " ticks of " << p.own.period_ns << " ns, "
       << (o_.timing == LinkTiming::kStepped ? "stepped" : "realtime") << "\n"
       << std::flush;
  ep_.events.write(ehlc_EVENT_START, run_index_, "plant serves run '" + ctrl.info.run_name + "'");
  discard_commands();
  if (o_.timing == LinkTiming::kStepped) {
    serve_stepped(actuator, p.own);
  } else {
    serve_realtime(actuator, p.own);
  }
  ep_.events.write(ehlc_EVENT_STOP, run_index_,
                   "plant ends run '" + ctrl.info.run_name + "' after " + std::to_string(steps_) + " steps");
  report_run(ctrl.info.run_name, actuator);
}

}  // namespace ehlc::io::plant_node

namespace ehlc::io {

int run_plant_node(const PlantNodeOptions& options, StopFlag& stop, std::ostream& out) {
  plant_node::Node node(options, stop, out);
  return node.serve();
}

}  // namespace ehlc::io
