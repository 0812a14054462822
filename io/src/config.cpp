// ConfigTable: strict reading of TOML tables, every error naming the file and the key.
#include "ehlc/io/config.h"

#include <sstream>

namespace ehlc::io {
namespace {

// Where a name read from a file meets a table's names (value_of, for names from elsewhere).
std::optional<std::size_t> index_in(std::span<const char* const> names, const std::string& v) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (v == names[i]) return i;
  }
  return std::nullopt;
}

template <typename T>
std::string show(T v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

std::string quoted_names(std::span<const char* const> names) {
  std::string s;
  for (const char* n : names) s += (s.empty() ? "'" : ", '") + std::string(n) + "'";
  return s;
}

ConfigTable::ConfigTable(const toml::table& table, std::string source, std::string path)
    : table_(&table), source_(std::move(source)), path_(std::move(path)) {}

toml::table ConfigTable::parse(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << source << ":" << e.source().begin.line << ":" << e.source().begin.column << ": " << e.description();
    throw ConfigError(s.str());
  }
}

std::string ConfigTable::where(const std::string& key) const {
  return source_ + ": " + (path_.empty() ? key : path_ + "." + key);
}

void ConfigTable::fail(const std::string& key, const std::string& message) const {
  throw ConfigError(where(key) + " " + message);
}

const toml::node& ConfigTable::require(const std::string& key) const {
  read_.insert(key);
  const toml::node* n = table_->get(key);
  if (n == nullptr) fail(key, "is missing");
  return *n;
}

bool ConfigTable::has(const std::string& key) const { return table_->contains(key); }

ConfigTable ConfigTable::table(const std::string& key) const {
  const toml::node& n = require(key);
  const toml::table* t = n.as_table();
  if (t == nullptr) fail(key, "must be a table, [" + (path_.empty() ? key : path_ + "." + key) + "]");
  return ConfigTable(*t, source_, path_.empty() ? key : path_ + "." + key);
}

double ConfigTable::number(const std::string& key, double min, double max) const {
  const toml::node& n = require(key);
  std::optional<double> v;
  if (n.is_floating_point()) v = n.value<double>();
  if (n.is_integer()) v = static_cast<double>(*n.value<std::int64_t>());
  if (!v) fail(key, "must be a number");
  if (!(*v >= min && *v <= max)) fail(key, "= " + show(*v) + " is outside [" + show(min) + ", " + show(max) + "]");
  return *v;
}

double ConfigTable::number_or(const std::string& key, double fallback, double min, double max) const {
  if (!has(key)) return fallback;
  return number(key, min, max);
}

std::int64_t ConfigTable::integer(const std::string& key, std::int64_t min, std::int64_t max) const {
  const toml::node& n = require(key);
  if (!n.is_integer()) fail(key, "must be an integer");
  const std::int64_t v = *n.value<std::int64_t>();
  if (v < min || v > max) fail(key, "= " + show(v) + " is outside [" + show(min) + ", " + show(max) + "]");
  return v;
}

std::int64_t ConfigTable::integer_or(const std::string& key, std::int64_t fallback, std::int64_t min,
                                     std::int64_t max) const {
  if (!has(key)) return fallback;
  return integer(key, min, max);
}

bool ConfigTable::boolean_or(const std::string& key, bool fallback) const {
  if (!has(key)) return fallback;
  const toml::node& n = require(key);
  if (!n.is_boolean()) fail(key, "must be true or false");
  return *n.value<bool>();
}

std::string ConfigTable::name(const std::string& key) const {
  const toml::node& n = require(key);
  if (!n.is_string()) fail(key, "must be a string");
  std::string v = *n.value<std::string>();
  if (v.empty()) fail(key, "must not be empty");
  for (const char c : v) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_';
    if (!ok) fail(key, "= '" + v + "' may contain only letters, digits, '-' and '_'");
  }
  return v;
}

std::size_t ConfigTable::pick(const std::string& key, std::span<const char* const> names) const {
  const toml::node& n = require(key);
  if (!n.is_string()) fail(key, "must be a string, one of " + quoted_names(names));
  const std::string v = *n.value<std::string>();
  const std::optional<std::size_t> at = index_in(names, v);
  if (!at) fail(key, "= '" + v + "' is not one of " + quoted_names(names));
  return *at;
}

std::vector<std::int64_t> ConfigTable::integers(const std::string& key, std::int64_t min, std::int64_t max) const {
  const toml::node& n = require(key);
  const toml::array* a = n.as_array();
  if (a == nullptr) fail(key, "must be an array of integers");
  std::vector<std::int64_t> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (!e.is_integer()) fail(item, "must be an integer");
    const std::int64_t v = *e.value<std::int64_t>();
    if (v < min || v > max) fail(item, "= " + show(v) + " is outside [" + show(min) + ", " + show(max) + "]");
    out.push_back(v);
  }
  return out;
}

std::vector<double> ConfigTable::numbers(const std::string& key, double min, double max) const {
  const toml::node& n = require(key);
  const toml::array* a = n.as_array();
  if (a == nullptr || a->empty()) fail(key, "must be a non-empty array of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    const std::string item = key + "[" + std::to_string(i) + "]";
    std::optional<double> v;
    if (e.is_floating_point()) v = e.value<double>();
    if (e.is_integer()) v = static_cast<double>(*e.value<std::int64_t>());
    if (!v) fail(item, "must be a number");
    if (!(*v >= min && *v <= max)) fail(item, "= " + show(*v) + " is outside [" + show(min) + ", " + show(max) + "]");
    out.push_back(*v);
  }
  return out;
}

std::vector<std::size_t> ConfigTable::pick_each(const std::string& key, std::span<const char* const> names) const {
  const toml::node& n = require(key);
  const toml::array* a = n.as_array();
  if (a == nullptr || a->empty()) fail(key, "must be a non-empty array of strings, each one of " + quoted_names(names));
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (!e.is_string()) fail(item, "must be a string, one of " + quoted_names(names));
    const std::string v = *e.value<std::string>();
    const std::optional<std::size_t> at = index_in(names, v);
    if (!at) fail(item, "= '" + v + "' is not one of " + quoted_names(names));
    out.push_back(*at);
  }
  return out;
}

std::string ConfigTable::text_or(const std::string& key, const std::string& fallback) const {
  if (!has(key)) return fallback;
  const toml::node& n = require(key);
  if (!n.is_string()) fail(key, "must be a string");
  return *n.value<std::string>();
}

std::vector<ConfigTable> ConfigTable::tables(const std::string& key) const {
  if (!has(key)) return {};
  const toml::node& n = require(key);
  const toml::array* a = n.as_array();
  if (a == nullptr || !a->is_array_of_tables()) fail(key, "must be an array of tables, [[" + key + "]]");
  std::vector<ConfigTable> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    out.emplace_back(*a->get(i)->as_table(), source_,
                     (path_.empty() ? key : path_ + "." + key) + "[" + std::to_string(i) + "]");
  }
  return out;
}

void ConfigTable::reject_unknown_keys() const {
  std::string unknown;
  for (const auto& [k, v] : *table_) {
    const std::string key(k.str());
    if (read_.count(key) == 0) unknown += (unknown.empty() ? "'" : ", '") + key + "'";
  }
  if (!unknown.empty()) {
    throw ConfigError(source_ + ": unknown key" + (unknown.find(',') != std::string::npos ? "s " : " ") + unknown +
                      (path_.empty() ? " at the top level" : " in [" + path_ + "]"));
  }
}

}  // namespace ehlc::io
