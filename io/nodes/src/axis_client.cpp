// An operator's request to an axis over DDS (nodes/axis_client.h).
#include "ehlc/io/nodes/axis_client.h"

#include <pwd.h>
#include <unistd.h>

#include <ostream>
#include <string>
#include <thread>

#include "ehlc/io/dds/transport.h"
#include "ehlc/rt/clock.h"

namespace ehlc::io::dds {
namespace {

ehlc_AxisRequestKind kind_of(AxisRequest r) noexcept {
  switch (r) {
    case AxisRequest::kEnable: return ehlc_REQUEST_ENABLE;
    case AxisRequest::kReset: return ehlc_REQUEST_RESET;
    case AxisRequest::kStop: return ehlc_REQUEST_STOP;
    case AxisRequest::kFreeze: return ehlc_REQUEST_FREEZE;
    case AxisRequest::kLearn: return ehlc_REQUEST_LEARN;
    case AxisRequest::kRevert: return ehlc_REQUEST_REVERT;
  }
  return ehlc_REQUEST_STOP;
}

// "user@host (pid N)", for the controller's answer and its log.
std::string origin() {
  char host[256] = {};
  (void)gethostname(host, sizeof host - 1);
  const passwd* pw = getpwuid(geteuid());  // NOLINT(concurrency-mt-unsafe): the tool's one thread asks
  return std::string(pw != nullptr ? pw->pw_name : "?") + "@" + host + " (ehlc axis, pid " + std::to_string(getpid()) +
         ")";
}

// Until a controller's reader of `writer`'s topic has matched; DdsError after the timeout,
// saying what was waited for.
template <typename T>
void await_readers(const Writer<T>& writer, std::chrono::milliseconds timeout, const std::string& who) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (writer.readers() == 0) {
    if (std::chrono::steady_clock::now() > until) {
      throw DdsError(who + " within " + std::to_string(timeout.count()) + " ms", DDS_RETCODE_TIMEOUT);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace

bool send_axis_request(const AxisRequestOptions& o, std::ostream& out) {
  const Participant participant(o.domain);
  const Topics topics(participant.get());
  Writer<ehlc_AxisRequest> writer = make_writer<ehlc_AxisRequest>(topics, topics.axis_request, "ehlc_axis_request");
  Qos q;
  topic_qos("ehlc_event", q);
  Reader<ehlc_Event> answers(participant.get(), topics.event, q, "ehlc_event");
  const std::string where = "axis " + std::to_string(o.axis) + " on domain " + std::to_string(o.domain);

  // The controllers' request readers.
  await_readers(writer, o.timeout,
                "no controller of " + where + " took requests (is `ehlc run --dds` or `ehlc serve` running?)");
  const std::string who = origin();
  ehlc_AxisRequest r{};
  r.actuator_id = o.axis;
  // Unique to this requester: the pid and the clock (the answer's text names it).
  r.request_id = (static_cast<std::uint64_t>(getpid()) << 32U) ^ static_cast<std::uint64_t>(rt::now_ns());
  r.request = kind_of(o.request);
  r.at_tick = o.at_tick;
  r.checkpoint = o.checkpoint;
  r.origin = const_cast<char*>(who.c_str());  // NOLINT(cppcoreguidelines-pro-type-const-cast): write only reads it
  writer.write(r);

  const std::string tag = " #" + std::to_string(r.request_id) + " ";
  const auto answer_by = std::chrono::steady_clock::now() + o.timeout;
  for (;;) {
    bool accepted = false;
    bool answered = false;
    (void)answers.take_each([&](const ehlc_Event& e) {
      if (answered || e.actuator_id != o.axis || e.role != ehlc_ROLE_CONTROLLER || e.text == nullptr) return;
      const std::string text = e.text;
      if (text.find(tag) == std::string::npos) return;
      answered = true;
      accepted = e.kind == ehlc_EVENT_STATE;
      out << "axis " << o.axis << ": " << text << "\n";
    });
    if (answered) return accepted;
    if (std::chrono::steady_clock::now() > answer_by) {
      throw DdsError("the controller of " + where + " did not answer the " + axis_request_name(o.request) +
                         " request within " + std::to_string(o.timeout.count()) + " ms",
                     DDS_RETCODE_TIMEOUT);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void send_setpoint(const SetpointOptions& o, std::ostream& out) {
  const Participant participant(o.domain);
  const Topics topics(participant.get());
  Writer<ehlc_Setpoint> writer = make_writer<ehlc_Setpoint>(topics, topics.setpoint, "ehlc_setpoint");
  const std::string where = "axis " + std::to_string(o.axis) + " on domain " + std::to_string(o.domain);
  // The controllers' setpoint readers.
  await_readers(writer, o.timeout,
                "no controller of " + where +
                    " follows setpoints (is `ehlc serve` or `ehlc run --dds --setpoint-topic` running?)");
  ehlc_Setpoint s{};
  s.actuator_id = o.axis;
  s.sequence_number = static_cast<std::uint64_t>(rt::now_ns());
  s.position_m = o.position_m;
  s.apply_tick = o.apply_tick;
  writer.write(s);
  const dds_return_t rc = dds_wait_for_acks(writer.entity().get(), DDS_MSECS(o.timeout.count()));
  if (rc != DDS_RETCODE_OK) throw DdsError("the setpoint for " + where + " was not acknowledged", rc);
  out << "setpoint  axis " << o.axis << ": " << o.position_m << " m"
      << (o.apply_tick > 0 ? " at tick " + std::to_string(o.apply_tick) : std::string(" at once"))
      << ", acknowledged\n";
}

}  // namespace ehlc::io::dds
