// The axis between runs, for a controller that runs one run at a time against a plant it does
// not own (the DDS controller node, nodes/controller_node.h): rt/safety.h's state machine sequences a
// run; this says when a run may start. docs/runtime.md has the diagram.
//
//   disabled --enable--> (the run: enabling -> running -> ... -> disabled or faulted)
//   faulted  --reset---> disabled          nothing else leaves faulted
//
// A run starts only from disabled and only on an enable, one per run:
//   EnableMode::kRequest  the operator's, an AxisRequest (`ehlc axis enable`, the DDS topic
//                         ehlc_axis_request); after a run the axis waits, disabled or faulted
//   EnableMode::kAuto     the session's own, for each run in turn (`ehlc run --dds` as it always
//                         ran) until a run trips or is stopped on request: then no run starts
//                         again in this session
// No automatic restart: not after a trip, not when the plant comes back, not in kAuto. A reset
// never enables; an enable never resets.
#pragma once

#include <cstdint>
#include <string>

#include "ehlc/io/base/config.h"
#include "ehlc/rt/safety.h"

namespace ehlc::io {

enum class EnableMode : std::uint8_t { kAuto, kRequest };

enum class AxisRequest : std::uint8_t { kEnable, kReset, kStop, kFreeze, kLearn, kRevert };

/// `ehlc run --dds --enable`.
inline constexpr Named<EnableMode> kEnableNames[] = {{"auto", EnableMode::kAuto}, {"request", EnableMode::kRequest}};

/// `ehlc axis REQUEST`.
inline constexpr Named<AxisRequest> kAxisRequestNames[] = {
    {"enable", AxisRequest::kEnable}, {"reset", AxisRequest::kReset}, {"stop", AxisRequest::kStop},
    {"freeze", AxisRequest::kFreeze}, {"learn", AxisRequest::kLearn}, {"revert", AxisRequest::kRevert}};
/// "enable", "reset", "stop", "freeze", "learn", "revert".
const char* axis_request_name(AxisRequest r) noexcept;

/// The answer to a request: accepted or refused, the state before and after, and why.
struct RequestAnswer {
  bool accepted = false;
  rt::AxisState from = rt::AxisState::kDisabled;
  rt::AxisState to = rt::AxisState::kDisabled;
  std::string text;  ///< "disabled -> enabling: the next run starts", "refused: faulted (sensor stale); reset first"
};

class AxisSession {
 public:
  explicit AxisSession(EnableMode mode) noexcept : mode_(mode) {}

  /// A request between runs. Freeze, learn and revert are a service's (`ehlc serve`): they
  /// take effect from its next segment; a revert names its checkpoint's number (`checkpoint`).
  RequestAnswer request(AxisRequest r, std::uint64_t checkpoint = 0);
  /// A request while a run is under way, the axis in `now`: a stop is accepted (the caller asks
  /// the axis for it), an enable or a reset refused.
  [[nodiscard]] static RequestAnswer request_during_run(AxisRequest r, rt::AxisState now);

  /// Whether the next run may start now (an enable is pending, or kAuto's own).
  [[nodiscard]] bool enabled() const noexcept;
  /// Whether the session waits for requests before its next run (kRequest); kAuto ends instead.
  [[nodiscard]] bool waits_for_requests() const noexcept { return mode_ == EnableMode::kRequest; }
  /// Why no run may start: "disabled: waiting for an enable", "faulted (sensor stale): ...".
  [[nodiscard]] std::string why_not_enabled() const;

  /// The run starts: the enable is used.
  void started() noexcept;
  /// The run ended so: disabled after a stop, faulted after a trip.
  void ended(const rt::StopReport& r) noexcept;

  [[nodiscard]] rt::AxisState state() const noexcept { return state_; }
  /// A service's learning: frozen (freeze) or not (learn); the checkpoint a revert asked for,
  /// taken by the service before its next segment (0: none).
  [[nodiscard]] bool learning_frozen() const noexcept { return frozen_; }
  std::uint64_t take_revert() noexcept {
    const std::uint64_t r = revert_;
    revert_ = 0;
    return r;
  }
  [[nodiscard]] EnableMode mode() const noexcept { return mode_; }

 private:
  EnableMode mode_;
  rt::AxisState state_ = rt::AxisState::kDisabled;
  rt::StopCause fault_ = rt::StopCause::kNone;
  bool enable_pending_ = false;
  bool auto_ended_ = false;  // kAuto: a run tripped or was stopped on request
  bool frozen_ = false;
  std::uint64_t revert_ = 0;
};

}  // namespace ehlc::io
