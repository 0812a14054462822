// The controller's handshake (controller_impl.h): its run description out, the plant's in and
// compared, the plant's endpoints matched, and the run's state stream bound to that plant; a
// second participant answering as the plant refuses the run.
#include "controller_impl.h"

#include <chrono>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "ehlc/rt/clock.h"

namespace ehlc::io::dds {
namespace {

std::string join(const std::vector<std::string>& parts) {
  std::string s;
  for (const std::string& p : parts) s += (s.empty() ? "" : "; ") + p;
  return s;
}

}  // namespace

Entity Controller::Impl::make_run_reader(const Topics& t) {
  Qos q;
  topic_qos("ehlc_run", q);
  return {dds_create_reader(t.participant, t.run.get(), q.get(), nullptr), "dds_create_reader(topic 'ehlc_run')"};
}

void Controller::Impl::handshake(const RunInfo& d) {
  transport.discard_states();
  const std::int64_t described = rt::now_ns();  // the plant numbers no state of this run before
  write_run(run_writer, options.axis, d);
  const ReceivedRun plant = await_plant(d.run_index);
  const std::vector<std::string> diff = differences(d, plant.info);
  if (!diff.empty()) {
    const std::string text = "run '" + d.run_name + "' refused: the plant's description differs: " + join(diff);
    events.write(ehlc_EVENT_WARNING, d.run_index, text);
    throw std::runtime_error(text);
  }
  await_matched(plant);
  bound_plant = plant.writer_participant;
  told_second_plant = false;
  transport.bind({plant.writer_participant, options.bind_states, options.timing, described, d.period_ns});
}

ReceivedRun Controller::Impl::await_plant(std::uint32_t index) {
  const auto until = std::chrono::steady_clock::now() + options.peer_timeout;
  for (;;) {
    std::optional<ReceivedRun> found;
    for (ReceivedRun& r : take_runs(run_reader.get(), options.axis, ehlc_ROLE_PLANT)) {
      if (r.info.run_index != index) continue;
      if (found) refuse_second_plant(*found, r);
      found = std::move(r);
    }
    if (found) return *found;
    if (stop.requested()) throw std::runtime_error(std::string("stopped (") + stop.why() + ") before the run started");
    if (std::chrono::steady_clock::now() > until) {
      throw DdsError("no plant answered on axis " + std::to_string(options.axis) + " within " +
                         std::to_string(options.peer_timeout.count()) + " ms (is `ehlc plant-node` running?)",
                     DDS_RETCODE_TIMEOUT);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void Controller::Impl::await_matched(const ReceivedRun& plant) {
  const auto others = [&] {
    for (const ReceivedRun& r : take_runs(run_reader.get(), options.axis, ehlc_ROLE_PLANT)) {
      if (r.info.run_index == plant.info.run_index) refuse_second_plant(plant, r);
    }
  };
  wait_matched({transport.command_writer()}, {transport.state_reader()}, plant.writer_participant, options.peer_timeout,
               "axis " + std::to_string(options.axis), others);
  others();
}

void Controller::Impl::refuse_second_plant(const ReceivedRun& first, const ReceivedRun& second) {
  if (std::memcmp(&first.writer_participant, &second.writer_participant, sizeof first.writer_participant) == 0)
    return;  // the same plant, describing itself again
  const std::string text = "run " + std::to_string(first.info.run_index + 1) +
                           " refused: two participants answered as axis " + std::to_string(options.axis) +
                           "'s plant (" + guid_text(first.writer_participant) + " and " +
                           guid_text(second.writer_participant) + "); one plant per axis";
  events.write(ehlc_EVENT_WARNING, first.info.run_index, text);
  throw std::runtime_error(text);
}

}  // namespace ehlc::io::dds
