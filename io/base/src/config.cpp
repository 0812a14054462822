// ConfigTable: strict reading of TOML tables, every error naming the file and the key; the
// text's size and shape checked before the TOML parser sees it.
#include "ehlc/io/base/config.h"

#include <cmath>
#include <sstream>

namespace ehlc::io {
namespace {

// The shape of a TOML text, measured before toml::parse sees it: toml++ recurses once per part
// of a dotted key or table header and once per nested array or inline table, so that a key of
// 50,000 parts overflows the stack. A lexer of TOML's outline only: strings (so that a '.' or a
// bracket in one is not counted), comments, keys and headers, brackets; the parser checks the rest.
class ShapeScan {
 public:
  ShapeScan(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  void run() {
    while (i_ < text_.size()) {
      if (expect_key_) {
        key_or_header();
      } else {
        value_char();
      }
    }
    if (deepest_ > ConfigLimits::kMaxNesting) {
      throw ConfigError(source_ + ":" + std::to_string(deepest_line_) + ": arrays and inline tables nested " +
                        std::to_string(deepest_) + " deep; at most " + std::to_string(ConfigLimits::kMaxNesting) +
                        " are allowed");
    }
  }

 private:
  [[nodiscard]] char at(std::size_t k) const noexcept { return k < text_.size() ? text_[k] : '\0'; }

  void newline() noexcept {
    ++line_;
    ++i_;
    if (open_.empty()) expect_key_ = true;
  }

  void skip_comment() noexcept {
    while (i_ < text_.size() && text_[i_] != '\n') ++i_;
  }

  // A string from its opening quote: basic or literal, one line or several (""" or ''').
  void skip_string() noexcept {
    const char q = text_[i_];
    const bool multi = at(i_ + 1) == q && at(i_ + 2) == q;
    i_ += multi ? std::size_t{3} : std::size_t{1};
    while (i_ < text_.size()) {
      const char c = text_[i_];
      if (c == '\\' && q == '"') {
        if (at(i_ + 1) == '\n') {
          if (!multi) return;  // invalid in a one-line string: the parser says so
          ++line_;             // a line-ending backslash in a multi-line string
        }
        i_ += 2;
        continue;
      }
      if (c == '\n') {
        if (!multi) return;  // unterminated: the parser says so
        ++line_;
      }
      if (c == q && (!multi || (at(i_ + 1) == q && at(i_ + 2) == q))) {
        i_ += multi ? std::size_t{3} : std::size_t{1};
        return;
      }
      ++i_;
    }
  }

  // A key (up to '='), or at the top level a table header (up to ']'), its parts counted; at
  // the top level after a line's end, and in an inline table after '{' or ','.
  void key_or_header() {
    while (i_ < text_.size() && (text_[i_] == ' ' || text_[i_] == '\t' || text_[i_] == '\r')) ++i_;
    if (i_ >= text_.size()) return;
    const char c = text_[i_];
    if (c == '\n') return newline();
    if (c == '#') return skip_comment();
    if (c == '}' && !open_.empty()) {  // an empty inline table
      open_.pop_back();
      expect_key_ = false;
      ++i_;
      return;
    }
    const bool header = c == '[' && open_.empty();
    if (header) i_ += at(i_ + 1) == '[' ? std::size_t{2} : std::size_t{1};
    const std::size_t line = line_;
    std::size_t parts = 1;
    while (i_ < text_.size()) {
      const char k = text_[i_];
      if (k == '"' || k == '\'') {
        skip_string();
        continue;
      }
      if (k == '\n' || (header && k == ']') || (!header && k == '=')) break;
      if (k == '.') ++parts;
      ++i_;
    }
    if (parts > ConfigLimits::kMaxKeyParts) {
      throw ConfigError(source_ + ":" + std::to_string(line) + ": a " + (header ? "table header" : "key") + " of " +
                        std::to_string(parts) + " parts; at most " + std::to_string(ConfigLimits::kMaxKeyParts) +
                        " are allowed");
    }
    if (i_ < text_.size() && text_[i_] != '\n') {
      i_ += header && at(i_ + 1) == ']' ? std::size_t{2} : std::size_t{1};
      expect_key_ = header;  // after a header only a comment may follow on its line
    }
  }

  void value_char() noexcept {
    const char c = text_[i_];
    switch (c) {
      case '"':
      case '\'': skip_string(); return;
      case '#': skip_comment(); return;
      case '\n': newline(); return;
      case '[':
      case '{':
        open_.push_back(c);
        if (open_.size() > deepest_) {
          if (deepest_ == ConfigLimits::kMaxNesting) deepest_line_ = line_;
          deepest_ = open_.size();
        }
        expect_key_ = c == '{';
        break;
      case ']':
      case '}':
        if (!open_.empty()) open_.pop_back();
        break;
      case ',': expect_key_ = !open_.empty() && open_.back() == '{'; break;
      default: break;
    }
    ++i_;
  }

  std::string_view text_;
  const std::string& source_;
  std::size_t i_ = 0;
  std::size_t line_ = 1;
  bool expect_key_ = true;
  std::string open_;  // the arrays ('[') and inline tables ('{') open here, innermost last
  std::size_t deepest_ = 0;
  std::size_t deepest_line_ = 0;
};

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
  if (text.size() > ConfigLimits::kMaxBytes) {
    throw ConfigError(source + " holds " + std::to_string(text.size()) + " bytes, more than the " +
                      std::to_string(ConfigLimits::kMaxBytes) + " allowed");
  }
  ShapeScan(text, source).run();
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

void ConfigTable::check_number(const std::string& key, double v, double min, double max) const {
  if (!std::isfinite(v))
    fail(key, "= " + show(v) + " is not a finite number; allowed: [" + show(min) + ", " + show(max) + "]");
  if (!(v >= min && v <= max)) fail(key, "= " + show(v) + " is outside [" + show(min) + ", " + show(max) + "]");
}

void ConfigTable::check_length(const std::string& key, const std::string& v, std::size_t max) const {
  if (v.size() > max) {
    fail(key, "is " + std::to_string(v.size()) + " bytes long; at most " + std::to_string(max) + " are allowed");
  }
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
  check_number(key, *v, min, max);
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
  check_length(key, v, ConfigLimits::kMaxName);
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
    check_number(item, *v, min, max);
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
  std::string v = *n.value<std::string>();
  check_length(key, v, ConfigLimits::kMaxText);
  return v;
}

std::vector<std::string> ConfigTable::texts(const std::string& key) const {
  const toml::node& n = require(key);
  const toml::array* a = n.as_array();
  if (a == nullptr || a->empty()) fail(key, "must be a non-empty array of strings");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (!e.is_string() || e.value<std::string>()->empty()) fail(item, "must be a non-empty string");
    std::string v = *e.value<std::string>();
    check_length(item, v, ConfigLimits::kMaxText);
    out.push_back(std::move(v));
  }
  return out;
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
