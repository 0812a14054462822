// `ehlc echo`: the samples of one topic as they arrive, one line each, human-readable
// ("actuator_id=1 sequence_number=7 position_m=0.125 ...") or as JSON lines. The members of
// each generated type are listed once here (members()), by their IDL names, which carry the
// units; both forms are made from that list, so the formatting is tested without DDS.
#pragma once

#include <dds/dds.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "ehlc.h"

namespace ehlc::io::dds {

/// An enumerator: its IDL name, or nullptr for a value this build does not know (a newer
/// writer's), which is then shown as the number.
struct EnumValue {
  const char* name = nullptr;
  std::int64_t value = 0;
};

/// A string that is a whole document (RunDescription.scenario_text): the human-readable form
/// shows only its length and hash, JSON the text.
struct Document {
  std::string_view text;
};

/// One member of a sample: its IDL name and value. Strings are views into the sample.
struct Member {
  using Value = std::variant<std::int64_t, std::uint64_t, double, bool, EnumValue, std::string_view, Document>;
  const char* name = nullptr;
  Value value;
};

/// A string longer than this is shown by its length and hash in the human-readable form.
inline constexpr std::size_t kLongestEchoedString = 120;

/// The members of each topic type, in the order of idl/ehlc.idl.
std::vector<Member> members(const ehlc_ActuatorState& s);
std::vector<Member> members(const ehlc_ActuatorCommand& s);
std::vector<Member> members(const ehlc_Setpoint& s);
std::vector<Member> members(const ehlc_ControllerTelemetry& s);
std::vector<Member> members(const ehlc_LoopStatistics& s);
std::vector<Member> members(const ehlc_RuleBaseInfo& s);
std::vector<Member> members(const ehlc_RunDescription& s);
std::vector<Member> members(const ehlc_Event& s);
std::vector<Member> members(const ehlc_AxisRequest& s);

/// The members as one JSON object, in their order: strings in full, enumerators by name,
/// NaN and infinities as null (JSON has no such numbers).
nlohmann::ordered_json to_json(const std::vector<Member>& sample);

/// One sample as echo prints it, without the newline: `name=value` pairs separated by spaces
/// (strings quoted and escaped; documents and long strings as <N bytes, fnv1a H>, H in
/// decimal, FNV-1a 64 as scenario_hash has it), or with `json` the JSON object on one line
/// (invalid UTF-8 replaced).
std::string format_line(const std::vector<Member>& sample, bool json);

template <typename T>
nlohmann::ordered_json to_json(const T& sample) {
  return to_json(members(sample));
}
template <typename T>
std::string format_line(const T& sample, bool json) {
  return format_line(members(sample), json);
}

struct EchoOptions {
  dds_domainid_t domain = 0;
  std::optional<std::uint16_t> actuator;  ///< only this axis's samples; every axis when empty
  std::uint64_t count = 0;                ///< stop after printing this many; 0: no limit
  double max_seconds = 0.0;               ///< stop after this long; 0: no limit
  std::uint64_t every = 1;                ///< print the first of every `every` samples (after the filter)
  bool json = false;
};

/// Which samples echo prints: those of the chosen axis, the first of every `every`, until
/// `count` are printed.
class EchoSelection {
 public:
  explicit EchoSelection(const EchoOptions& o) noexcept;
  /// Whether the sample of `actuator_id` that just arrived is printed (counts it if so).
  bool admit(std::uint16_t actuator_id) noexcept;
  [[nodiscard]] bool done() const noexcept { return count_ != 0 && printed_ >= count_; }
  [[nodiscard]] std::uint64_t printed() const noexcept { return printed_; }

 private:
  std::optional<std::uint16_t> actuator_;
  std::uint64_t every_;
  std::uint64_t count_;
  std::uint64_t seen_ = 0;  ///< samples of the chosen axis so far
  std::uint64_t printed_ = 0;
};

/// Prints the samples of `topic_name` (one of topics()) on `o.domain` to `out` as they arrive,
/// one line each, with the topic's QoS from the table, so a transient-local topic first replays
/// what its writers hold. Returns, with the number printed, when `o.count` are printed,
/// `o.max_seconds` have passed or `stop_requested()` (asked at least every 100 ms) says so.
/// Throws std::invalid_argument naming the known topics for an unknown one, DdsError for a
/// failed DDS call, std::runtime_error when `out` fails.
std::uint64_t echo(const std::string& topic_name, const EchoOptions& o, std::ostream& out,
                   const std::function<bool()>& stop_requested);

}  // namespace ehlc::io::dds
