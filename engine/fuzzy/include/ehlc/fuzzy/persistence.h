// Saving and loading rule bases (the binary format of docs/rule-base-format.md), and export
// to fuzzylite's FLL so a learnt model opens in fuzzylite's tools.
//
// The binary format is versioned and carries a CRC-32 of its contents; load refuses a file
// that is truncated, corrupted, of another format version, or describes an invalid rule base,
// with a message saying which. Round trips are bit-exact: consequents, weights and flags are
// stored as their IEEE-754 bits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "ehlc/fuzzy/rule_base.h"

namespace ehlc::fuzzy {

inline constexpr std::uint32_t kRuleBaseFormatVersion = 1;

/// A rule-base file or buffer that cannot be read; what() says what is wrong with it.
class RuleBaseFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The rule base in the binary format.
std::vector<std::byte> serialize(const RuleBase& rules);

/// Reads the binary format. Throws RuleBaseFormatError.
RuleBase deserialize(std::span<const std::byte> bytes);

/// Writes atomically (a temporary file renamed over the target), so a failed save never
/// destroys the previous file. Throws std::runtime_error naming the path on an I/O error.
void save_rule_base(const RuleBase& rules, const std::filesystem::path& path);

/// Throws RuleBaseFormatError (prefixed with the path) or std::runtime_error if unreadable.
RuleBase load_rule_base(const std::filesystem::path& path);

/// The rule base as a fuzzylite engine in FLL: inputs locked to their ranges with triangular
/// sets (shoulders at the edges), one Constant term per valid rule, AlgebraicProduct
/// conjunction and WeightedAverage (Takagi-Sugeno) defuzzification. Null rules are omitted
/// under NullPolicy::kExclude and exported as rules concluding 0 under kAsZero, so fuzzylite
/// computes what RuleBase::infer() does; where every active rule is null, fuzzylite gives nan.
std::string to_fll(const RuleBase& rules, std::string_view engine_name = "ehlc");

}  // namespace ehlc::fuzzy
