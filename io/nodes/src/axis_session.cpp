// The axis between runs (axis_session.h).
#include "ehlc/io/nodes/axis_session.h"

namespace ehlc::io {

using rt::AxisState;

const char* axis_request_name(AxisRequest r) noexcept {
  switch (r) {
    case AxisRequest::kEnable: return "enable";
    case AxisRequest::kReset: return "reset";
    case AxisRequest::kStop: return "stop";
    case AxisRequest::kFreeze: return "freeze";
    case AxisRequest::kLearn: return "learn";
    case AxisRequest::kRevert: return "revert";
  }
  return "?";
}

namespace {

RequestAnswer answer(bool accepted, AxisState from, AxisState to, std::string text) {
  return {accepted, from, to, std::move(text)};
}

std::string transition(AxisState from, AxisState to) {
  return std::string(rt::axis_state_name(from)) + " -> " + rt::axis_state_name(to);
}

}  // namespace

RequestAnswer AxisSession::request(AxisRequest r, std::uint64_t checkpoint) {
  const AxisState s = state_;
  const std::string now = rt::axis_state_name(s);
  switch (r) {
    case AxisRequest::kFreeze:
      frozen_ = true;
      return answer(true, s, s, now + ": learning frozen from the next segment (the model as it is)");
    case AxisRequest::kLearn:
      frozen_ = false;
      return answer(true, s, s, now + ": learning again from the next segment");
    case AxisRequest::kRevert:
      if (checkpoint == 0) return answer(false, s, s, "refused: a revert names its checkpoint (--checkpoint N)");
      revert_ = checkpoint;
      return answer(true, s, s,
                    now + ": the next segment starts from checkpoint " + std::to_string(checkpoint) +
                        " (if it is there and fits)");
    case AxisRequest::kEnable:
      if (s == AxisState::kFaulted) {
        return answer(false, s, s,
                      std::string("refused: the axis is faulted (") + rt::stop_cause_name(fault_) + "); reset first");
      }
      if (mode_ == EnableMode::kAuto) {
        return answer(false, s, s,
                      auto_ended_ ? "refused: the session enables its runs itself (--enable auto) and ended; "
                                    "restart it, or run it with --enable request"
                                  : "refused: the session enables its runs itself (--enable auto)");
      }
      if (enable_pending_) return answer(true, s, AxisState::kEnabling, "already enabled: the next run starts");
      enable_pending_ = true;
      return answer(true, s, AxisState::kEnabling, transition(s, AxisState::kEnabling) + ": the next run starts");
    case AxisRequest::kReset:
      if (s != AxisState::kFaulted)
        return answer(true, s, s, std::string(rt::axis_state_name(s)) + ": nothing to reset");
      state_ = AxisState::kDisabled;
      {
        const std::string cause = rt::stop_cause_name(fault_);
        fault_ = rt::StopCause::kNone;
        return answer(true, s, state_,
                      transition(s, state_) + " (the " + cause + " fault acknowledged); enable to run");
      }
    case AxisRequest::kStop:
      if (mode_ == EnableMode::kAuto) {
        auto_ended_ = true;
        return answer(true, s, s, std::string(rt::axis_state_name(s)) + ": no run starts again in this session");
      }
      if (enable_pending_) {
        enable_pending_ = false;
        return answer(true, s, s, std::string(rt::axis_state_name(s)) + ": the enable withdrawn, no run starts");
      }
      return answer(true, s, s, std::string(rt::axis_state_name(s)) + ": no run under way");
  }
  return answer(false, s, s, "refused: an unknown request");
}

RequestAnswer AxisSession::request_during_run(AxisRequest r, AxisState now) {
  switch (r) {
    case AxisRequest::kStop:
      return answer(true, now, AxisState::kStopping,
                    transition(now, AxisState::kStopping) + ": the run's orderly stop (stop, hold, valve)");
    case AxisRequest::kEnable:
      return answer(false, now, now, std::string("refused: a run is under way (") + rt::axis_state_name(now) + ")");
    case AxisRequest::kReset:
      return answer(false, now, now,
                    std::string("refused: a run is under way (") + rt::axis_state_name(now) +
                        "); a reset acknowledges a fault after its run");
    case AxisRequest::kFreeze:
    case AxisRequest::kLearn:
    case AxisRequest::kRevert:
      return answer(false, now, now,
                    std::string("refused: a segment is under way (") + rt::axis_state_name(now) +
                        "); the learning is the operator's between segments (stop first)");
  }
  return answer(false, now, now, "refused: an unknown request");
}

bool AxisSession::enabled() const noexcept {
  if (state_ != AxisState::kDisabled) return false;
  return mode_ == EnableMode::kAuto ? !auto_ended_ : enable_pending_;
}

std::string AxisSession::why_not_enabled() const {
  if (state_ == AxisState::kFaulted) {
    return std::string("faulted (") + rt::stop_cause_name(fault_) +
           (mode_ == EnableMode::kAuto ? "): no automatic restart after a trip"
                                       : "): waiting for a reset, then an enable (ehlc axis reset, ehlc axis enable)");
  }
  if (mode_ == EnableMode::kAuto && auto_ended_) return "disabled: stopped on request, no run starts again";
  return "disabled: waiting for an enable (ehlc axis enable)";
}

void AxisSession::started() noexcept {
  enable_pending_ = false;
  state_ = AxisState::kRunning;
}

void AxisSession::ended(const rt::StopReport& r) noexcept {
  if (rt::is_fault(r.cause) || r.final_state == AxisState::kFaulted) {
    state_ = AxisState::kFaulted;
    fault_ = r.cause;
    auto_ended_ = true;
  } else {
    state_ = AxisState::kDisabled;
    if (r.cause == rt::StopCause::kRequested) auto_ended_ = true;
  }
}

}  // namespace ehlc::io
