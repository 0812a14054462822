// Reading TOML configuration with strict validation: every key is checked for type and
// range, a missing required key or an unknown key is an error, and every message names the
// file and the key's path, e.g. "engine-demo.toml: model.sets[1] = 300 is outside [2, 255]".
// A key that names one of an enum's values is read with that enum's name table (names.h), so
// the string becomes the enum here, once, and its error lists the valid names.
#pragma once

#include <toml++/toml.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ehlc::io {

/// One value of an enum and the name that files, the command line and metrics.json give it.
/// An enum's names form a table, `const Named<E> names[]`, in the order errors list them.
template <typename E>
struct Named {
  const char* name;
  E value;
};

/// The value called `name` in `names`, if there is one.
template <typename E, std::size_t N>
constexpr std::optional<E> value_of(const Named<E> (&names)[N], std::string_view name) noexcept {
  for (const Named<E>& n : names) {
    if (name == n.name) return n.value;
  }
  return std::nullopt;
}

/// The name of `value` in `names` ("?" if the table lacks it; tests/io/files/names_test.cpp checks
/// that every table names each value once).
template <typename E, std::size_t N>
constexpr const char* name_of(const Named<E> (&names)[N], E value) noexcept {
  for (const Named<E>& n : names) {
    if (n.value == value) return n.name;
  }
  return "?";
}

/// The names of a table, in its order.
template <typename E, std::size_t N>
constexpr std::array<const char*, N> names_in(const Named<E> (&names)[N]) noexcept {
  std::array<const char*, N> list{};
  for (std::size_t i = 0; i < N; ++i) list[i] = names[i].name;
  return list;
}

/// "'a', 'b', 'c'": names for a message.
std::string quoted_names(std::span<const char* const> names);
template <typename E, std::size_t N>
std::string quoted_names(const Named<E> (&names)[N]) {
  return quoted_names(names_in(names));
}

/// What a configuration text may hold, checked before the TOML parser sees it (sizes, shape)
/// and as its strings are read. Far beyond every shipped file (4 kB, keys of 2 parts, arrays 2
/// deep, a note of 632 characters), they keep a wrong or hostile file from crashing the parser
/// (it recurses per key part and per nesting level) or filling memory and metrics.json.
struct ConfigLimits {
  static constexpr std::size_t kMaxBytes = std::size_t{1} << 20;  ///< the whole text (text_file.h's cap)
  static constexpr std::size_t kMaxKeyParts = 16;                 ///< a.b.c is 3; [scenario.reported] 2
  static constexpr std::size_t kMaxNesting = 16;                  ///< arrays and inline tables in one another
  static constexpr std::size_t kMaxText = 4096;                   ///< a string: a title, a note, a label
  static constexpr std::size_t kMaxName = 64;                     ///< a name (an output directory)
};

/// A configuration that cannot be used; what() says where and why.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ConfigTable {
 public:
  ConfigTable(const toml::table& table, std::string source, std::string path);

  /// Parses TOML text; throws ConfigError with the parser's position on a syntax error, and
  /// before parsing, naming the line, on a text beyond ConfigLimits (its size, a key or
  /// header of too many parts, arrays and inline tables nested too deep).
  static toml::table parse(std::string_view text, const std::string& source);

  ConfigTable table(const std::string& key) const;
  [[nodiscard]] bool has(const std::string& key) const;

  /// A finite number (an integer or a float) in [min, max].
  double number(const std::string& key, double min, double max) const;
  double number_or(const std::string& key, double fallback, double min, double max) const;
  std::int64_t integer(const std::string& key, std::int64_t min, std::int64_t max) const;
  std::int64_t integer_or(const std::string& key, std::int64_t fallback, std::int64_t min, std::int64_t max) const;
  bool boolean_or(const std::string& key, bool fallback) const;
  /// A non-empty string of letters, digits, '-' and '_' (a name that can become a file name),
  /// at most ConfigLimits::kMaxName long.
  std::string name(const std::string& key) const;
  /// One of the names of `names`, as its value; otherwise "KEY = 'x' is not one of 'a', 'b'".
  template <typename E, std::size_t N>
  E choice(const std::string& key, const Named<E> (&names)[N]) const {
    return names[pick(key, names_in(names))].value;
  }
  template <typename E, std::size_t N>
  E choice_or(const std::string& key, E fallback, const Named<E> (&names)[N]) const {
    return has(key) ? choice(key, names) : fallback;
  }
  std::vector<std::int64_t> integers(const std::string& key, std::int64_t min, std::int64_t max) const;
  /// A non-empty array of finite numbers, each in [min, max].
  std::vector<double> numbers(const std::string& key, double min, double max) const;
  /// A non-empty array of strings, each one of the names of `names`, as their values.
  template <typename E, std::size_t N>
  std::vector<E> choices(const std::string& key, const Named<E> (&names)[N]) const {
    std::vector<E> out;
    for (const std::size_t i : pick_each(key, names_in(names))) out.push_back(names[i].value);
    return out;
  }
  /// Any string (empty allowed) of at most ConfigLimits::kMaxText bytes.
  std::string text_or(const std::string& key, const std::string& fallback) const;
  /// A non-empty array of non-empty strings, each of at most ConfigLimits::kMaxText bytes.
  std::vector<std::string> texts(const std::string& key) const;
  /// An array of tables ([[key]]); empty when the key is absent.
  std::vector<ConfigTable> tables(const std::string& key) const;

  /// Throws ConfigError naming every key of this table that was never read.
  void reject_unknown_keys() const;

  [[nodiscard]] std::string where(const std::string& key) const;
  [[nodiscard]] const std::string& source() const noexcept { return source_; }

 private:
  const toml::node& require(const std::string& key) const;
  /// The index in `names` of the string at `key`.
  std::size_t pick(const std::string& key, std::span<const char* const> names) const;
  /// The index in `names` of each string of the array at `key`.
  std::vector<std::size_t> pick_each(const std::string& key, std::span<const char* const> names) const;
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  /// Refuses a value that is not finite or outside [min, max].
  void check_number(const std::string& key, double v, double min, double max) const;
  /// Refuses a string longer than `max` bytes.
  void check_length(const std::string& key, const std::string& v, std::size_t max) const;

  const toml::table* table_;
  std::string source_;
  std::string path_;
  mutable std::set<std::string> read_;
};

}  // namespace ehlc::io
