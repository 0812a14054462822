// Reading TOML configuration with strict validation: every key is checked for type and
// range, a missing required key or an unknown key is an error, and every message names the
// file and the key's path, e.g. "engine-demo.toml: model.sets[1] = 300 is outside [2, 255]".
#pragma once

#include <toml++/toml.h>

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace ehlc::io {

/// A configuration that cannot be used; what() says where and why.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ConfigTable {
 public:
  ConfigTable(const toml::table& table, std::string source, std::string path);

  /// Parses TOML text; throws ConfigError with the parser's position on a syntax error.
  static toml::table parse(std::string_view text, const std::string& source);

  ConfigTable table(const std::string& key) const;
  [[nodiscard]] bool has(const std::string& key) const;

  double number(const std::string& key, double min, double max) const;
  double number_or(const std::string& key, double fallback, double min, double max) const;
  std::int64_t integer(const std::string& key, std::int64_t min, std::int64_t max) const;
  std::int64_t integer_or(const std::string& key, std::int64_t fallback, std::int64_t min, std::int64_t max) const;
  bool boolean_or(const std::string& key, bool fallback) const;
  /// A non-empty string of letters, digits, '-' and '_' (a name that can become a file name).
  std::string name(const std::string& key) const;
  std::string choice(const std::string& key, std::initializer_list<const char*> allowed) const;
  std::string choice_or(const std::string& key, const char* fallback, std::initializer_list<const char*> allowed) const;
  std::vector<std::int64_t> integers(const std::string& key, std::int64_t min, std::int64_t max) const;
  /// A non-empty array of numbers, each in [min, max].
  std::vector<double> numbers(const std::string& key, double min, double max) const;
  /// A non-empty array of strings, each one of `allowed`.
  std::vector<std::string> choices(const std::string& key, std::initializer_list<const char*> allowed) const;
  /// Any string (empty allowed).
  std::string text_or(const std::string& key, const std::string& fallback) const;
  /// An array of tables ([[key]]); empty when the key is absent.
  std::vector<ConfigTable> tables(const std::string& key) const;

  /// Throws ConfigError naming every key of this table that was never read.
  void reject_unknown_keys() const;

  [[nodiscard]] std::string where(const std::string& key) const;
  [[nodiscard]] const std::string& source() const noexcept { return source_; }

 private:
  const toml::node& require(const std::string& key) const;
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

  const toml::table* table_;
  std::string source_;
  std::string path_;
  mutable std::set<std::string> read_;
};

}  // namespace ehlc::io
