// The controller's watcher thread during a run (controller_impl.h): the plant's silence, the
// node's time limit, the requests, and what the I/O thread noticed in the state stream.
#include "controller_impl.h"

#include <atomic>
#include <chrono>
#include <cstring>
#include <mutex>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <thread>

namespace ehlc::io::dds {

void Controller::Impl::watch(PlantLink& link, const IoPump& pump, const std::atomic<bool>& done, rt::AxisControl& axis,
                             std::uint32_t index, std::ostream& out) {
  std::uint64_t seen = 0;
  auto since = std::chrono::steady_clock::now();
  while (!done.load(std::memory_order_acquire)) {
    tell_notices(index, out);
    watch_for_second_plant(index, out);
    (void)take_requests(index, nullptr, [&](AxisRequest r, const ehlc_AxisRequest& sample) {
      RequestAnswer a = AxisSession::request_during_run(r, axis.state());
      if (r == AxisRequest::kStop) {
        if (options.enable == EnableMode::kAuto) stop.request("a stop request (ehlc axis stop)");
        if (sample.at_tick > 0) {
          axis.request_stop_at(sample.at_tick);  // a stepped run stops at that tick, every time
          a.text += " at tick " + std::to_string(sample.at_tick);
        } else {
          axis.request_stop();
        }
      }
      return a;
    });
    const auto now = std::chrono::steady_clock::now();
    if (pump.states_taken() != seen) {
      seen = pump.states_taken();
      since = now;
    } else if (now - since > options.peer_timeout) {
      stop.request("no state from the plant within the peer timeout");
      link.stop();
      return;
    }
    (void)time_up();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void Controller::Impl::watch_for_second_plant(std::uint32_t index, std::ostream& out) {
  for (const ReceivedRun& r : take_runs(run_reader.get(), options.axis, ehlc_ROLE_PLANT)) {
    if (r.info.run_index != index || told_second_plant ||
        std::memcmp(&r.writer_participant, &bound_plant, sizeof bound_plant) == 0)
      continue;
    told_second_plant = true;
    const std::string text = "participant " + guid_text(r.writer_participant) + " answered run " +
                             std::to_string(index + 1) + " as axis " + std::to_string(options.axis) +
                             "'s plant too; the run stays bound to its plant (participant " + guid_text(bound_plant) +
                             ")";
    events.write(ehlc_EVENT_WARNING, index, text);
    const std::lock_guard<std::mutex> lock(out_mutex);
    out << "dds       " << text << "\n" << std::flush;
  }
}

void Controller::Impl::tell_notices(std::uint32_t index, std::ostream& out) {
  while (const std::optional<StreamNotice> n = transport.pop_notice()) {
    std::ostringstream o;
    o << "states for axis " << options.axis;
    switch (n->kind) {
      case StreamNotice::Kind::kForeignWriter:
        o << " from participant " << guid_text(n->participant) << " refused: the axis is bound to the plant of run "
          << index + 1 << " (participant " << guid_text(bound_plant) << ")";
        break;
      case StreamNotice::Kind::kBackwards:
        o << " from the plant: sequence number " << n->sequence << " is not above the last one taken (" << n->bound
          << "): refused, and counted out of sequence";
        break;
      case StreamNotice::Kind::kAhead:
        o << " from the plant: sequence number " << n->sequence
          << " is more than the plant can have sent by now (at most " << n->bound
          << "): refused, and counted out of sequence";
        break;
    }
    const std::string text = o.str();
    events.write(ehlc_EVENT_WARNING, index, text);
    const std::lock_guard<std::mutex> lock(out_mutex);
    out << "dds       " << text << "\n" << std::flush;
  }
}

}  // namespace ehlc::io::dds
