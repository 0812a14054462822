#include "ehlc/fuzzy/persistence.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <system_error>

namespace ehlc::fuzzy {
namespace {

static_assert(std::endian::native == std::endian::little, "the format is written little-endian; add byte swaps");

constexpr std::array<char, 8> kMagic = {'E', 'H', 'L', 'C', 'R', 'U', 'L', 'E'};
constexpr std::uint8_t kKnownFlags = kRuleNull | kRuleInterpolated;
// magic, version, total size, null policy + reserved, input count
constexpr std::size_t kFixedHeader = 8 + 4 + 8 + 4 + 4;
constexpr std::size_t kRuleBytes = 16;

class Writer {
 public:
  template <typename T>
  void put(T value) {
    std::array<std::byte, sizeof(T)> raw{};
    std::memcpy(raw.data(), &value, sizeof(T));
    out_.insert(out_.end(), raw.begin(), raw.end());
  }
  void put_string(const std::string& s) {
    put(static_cast<std::uint16_t>(s.size()));
    for (const char c : s) out_.push_back(static_cast<std::byte>(c));
  }
  void patch_u64(std::size_t offset, std::uint64_t value) { std::memcpy(out_.data() + offset, &value, 8); }
  std::vector<std::byte>& bytes() { return out_; }

 private:
  std::vector<std::byte> out_;
};

class Reader {
 public:
  explicit Reader(std::span<const std::byte> bytes) : bytes_(bytes) {}
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::string get_string(const char* what) {
    const auto len = get<std::uint16_t>(what);
    need(len, what);
    std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), len);
    pos_ += len;
    return s;
  }
  [[nodiscard]] std::size_t position() const { return pos_; }

 private:
  void need(std::size_t n, const char* what) const {
    if (bytes_.size() - pos_ < n) {
      throw RuleBaseFormatError(std::string("corrupted: ") + what + " at byte " + std::to_string(pos_) +
                                " runs past the end of the data");
    }
  }
  std::span<const std::byte> bytes_;
  std::size_t pos_ = 0;
};

std::uint32_t crc_of(std::span<const std::byte> bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths; feed large buffers in pieces.
  std::size_t done = 0;
  while (done < bytes.size()) {
    const std::size_t piece = std::min<std::size_t>(bytes.size() - done, 1U << 30U);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(bytes.data() + done), static_cast<uInt>(piece));
    done += piece;
  }
  return static_cast<std::uint32_t>(crc);
}

std::string hex32(std::uint32_t v) {
  std::ostringstream s;
  s << "0x" << std::hex << v;
  return s.str();
}

}  // namespace

std::vector<std::byte> serialize(const RuleBase& rules) {
  Writer w;
  for (const char c : kMagic) w.put(c);
  w.put(kRuleBaseFormatVersion);
  const std::size_t size_offset = w.bytes().size();
  w.put(std::uint64_t{0});  // total size, patched below
  w.put(static_cast<std::uint8_t>(rules.null_policy()));
  w.put(std::uint8_t{0});
  w.put(std::uint16_t{0});
  w.put(static_cast<std::uint32_t>(rules.input_count()));
  w.put_string(rules.output_name());
  for (const Partition& p : rules.inputs()) {
    w.put_string(p.name());
    w.put(static_cast<std::uint8_t>(p.is_uniform() ? 1 : 0));
    w.put(static_cast<std::uint16_t>(p.size()));
    for (const double c : p.centres()) w.put(c);
  }
  w.put(static_cast<std::uint64_t>(rules.cell_count()));
  for (const Rule& r : rules.rules()) {
    w.put(r.consequent);
    w.put(r.weight);
    w.put(r.flags);
    for (const std::uint8_t b : r.reserved) w.put(b);
  }
  w.patch_u64(size_offset, static_cast<std::uint64_t>(w.bytes().size() + 4));
  w.put(crc_of(w.bytes()));
  return std::move(w.bytes());
}

RuleBase deserialize(std::span<const std::byte> bytes) {
  if (bytes.size() < kFixedHeader + 4) {
    if (bytes.size() >= 8 && std::memcmp(bytes.data(), kMagic.data(), 8) == 0) {
      throw RuleBaseFormatError("truncated: " + std::to_string(bytes.size()) +
                                " bytes is shorter than the fixed header");
    }
    throw RuleBaseFormatError("not an ehlc rule base (too short to hold one)");
  }
  if (std::memcmp(bytes.data(), kMagic.data(), 8) != 0) {
    throw RuleBaseFormatError("not an ehlc rule base (the file does not start with 'EHLCRULE')");
  }
  Reader r(bytes);
  for (std::size_t i = 0; i < 8; ++i) (void)r.get<char>("magic");
  const auto version = r.get<std::uint32_t>("format version");
  if (version != kRuleBaseFormatVersion) {
    throw RuleBaseFormatError("format version " + std::to_string(version) +
                              " is not supported; this build reads version " + std::to_string(kRuleBaseFormatVersion));
  }
  const auto total = r.get<std::uint64_t>("total size");
  if (bytes.size() < total) {
    throw RuleBaseFormatError("truncated: the file has " + std::to_string(bytes.size()) + " of its " +
                              std::to_string(total) + " bytes");
  }
  if (bytes.size() > total) {
    throw RuleBaseFormatError("corrupted: " + std::to_string(bytes.size() - total) +
                              " unexpected bytes after the end of the rule base");
  }
  const std::span<const std::byte> body = bytes.first(bytes.size() - 4);
  std::uint32_t stored_crc = 0;
  std::memcpy(&stored_crc, bytes.data() + body.size(), 4);
  const std::uint32_t crc = crc_of(body);
  if (crc != stored_crc) {
    throw RuleBaseFormatError("corrupted: checksum mismatch (stored " + hex32(stored_crc) + ", computed " + hex32(crc) +
                              ")");
  }
  try {
    const auto policy = r.get<std::uint8_t>("null policy");
    if (policy > 1) throw RuleBaseFormatError("invalid null policy " + std::to_string(policy));
    if (r.get<std::uint8_t>("reserved") != 0 || r.get<std::uint16_t>("reserved") != 0) {
      throw RuleBaseFormatError("reserved header bytes are not zero");
    }
    const auto n = r.get<std::uint32_t>("input count");
    if (n == 0 || n > kMaxInputs) {
      throw RuleBaseFormatError("invalid input count " + std::to_string(n) + " (1 to " + std::to_string(kMaxInputs) +
                                " supported)");
    }
    std::string output = r.get_string("output name");
    std::vector<Partition> inputs;
    for (std::uint32_t j = 0; j < n; ++j) {
      std::string name = r.get_string("input name");
      const auto uniform = r.get<std::uint8_t>("partition kind");
      const auto sets = r.get<std::uint16_t>("set count");
      std::vector<double> centres(sets);
      for (auto& c : centres) c = r.get<double>("set centre");
      if (uniform > 1) throw RuleBaseFormatError("input '" + name + "': invalid partition kind");
      if (uniform == 1) {
        if (sets < kMinSetsPerInput) throw RuleBaseFormatError("input '" + name + "': too few sets");
        Partition p = Partition::uniform(name, centres.front(), centres.back(), sets);
        if (p.centres() != centres) {
          throw RuleBaseFormatError("input '" + name + "': centres of a uniform partition are not evenly spaced");
        }
        inputs.push_back(std::move(p));
      } else {
        inputs.push_back(Partition::from_centres(name, std::move(centres)));
      }
    }
    // Check the table's size against the data before allocating it, so a corrupted header
    // cannot make the reader allocate what the file does not hold.
    const auto cells = r.get<std::uint64_t>("cell count");
    std::uint64_t grid = 1;
    for (const Partition& p : inputs) grid = std::min<std::uint64_t>(grid * p.size(), std::uint64_t{1} << 40U);
    if (cells != grid) {
      throw RuleBaseFormatError("cell count " + std::to_string(cells) + " does not match the partitions' grid of " +
                                std::to_string(grid));
    }
    if (body.size() - r.position() != cells * kRuleBytes) {
      throw RuleBaseFormatError("rule table has " + std::to_string(body.size() - r.position()) + " bytes, expected " +
                                std::to_string(cells * kRuleBytes));
    }
    RuleBase rb(std::move(inputs), std::move(output), static_cast<NullPolicy>(policy));
    std::span<Rule> table = rb.rules();
    for (std::size_t c = 0; c < cells; ++c) {
      Rule& rule = table[c];
      rule.consequent = r.get<double>("consequent");
      rule.weight = r.get<float>("weight");
      rule.flags = r.get<std::uint8_t>("flags");
      for (auto& b : rule.reserved) b = r.get<std::uint8_t>("reserved");
      if (rule.reserved[0] != 0 || rule.reserved[1] != 0 || rule.reserved[2] != 0) {
        throw RuleBaseFormatError("rule " + std::to_string(c) + " has non-zero reserved bytes");
      }
      if (rule.is_null() && !(rule == Rule{})) {
        throw RuleBaseFormatError("rule " + std::to_string(c) + " is null but carries a consequent, weight or flags");
      }
      if ((rule.flags & ~kKnownFlags) != 0) {
        throw RuleBaseFormatError("rule " + std::to_string(c) + " has unknown flags " + std::to_string(rule.flags));
      }
      if ((rule.flags & kRuleInterpolated) != 0 && rule.weight != 0.0F) {
        throw RuleBaseFormatError("rule " + std::to_string(c) + " is interpolated but has a non-zero weight");
      }
      if (!std::isfinite(rule.consequent) || !std::isfinite(rule.weight) || rule.weight < 0.0F) {
        throw RuleBaseFormatError("rule " + std::to_string(c) + " has a non-finite consequent or an invalid weight");
      }
    }
    return rb;
  } catch (const std::invalid_argument& e) {
    throw RuleBaseFormatError(std::string("invalid rule base: ") + e.what());
  }
}

void save_rule_base(const RuleBase& rules, const std::filesystem::path& path) {
  const std::vector<std::byte> bytes = serialize(rules);
  // A temporary beside the target (unique per process), flushed to disk before it is renamed
  // over the target, so neither a failed save nor a power loss leaves a half-written file.
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  auto fail = [&](const std::string& what) {
    const std::string reason = std::generic_category().message(errno);
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(what + " " + tmp.string() + ": " + reason);
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + tmp.string() + ": " + std::generic_category().message(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      fail("failed writing");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("failed flushing");
  }
  if (::close(fd) != 0) fail("failed closing");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot replace " + path.string() + ": " + ec.message());
  }
  // Make the rename itself durable.
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    (void)::fsync(dir_fd);
    ::close(dir_fd);
  }
}

RuleBase load_rule_base(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::runtime_error("cannot open rule base " + path.string() + ": " + std::generic_category().message(errno));
  const std::vector<char> raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad())
    throw std::runtime_error("failed reading rule base " + path.string() + ": " +
                             std::generic_category().message(errno));
  try {
    return deserialize(std::as_bytes(std::span<const char>(raw)));
  } catch (const RuleBaseFormatError& e) {
    throw RuleBaseFormatError(path.string() + ": " + e.what());
  }
}

std::string to_fll(const RuleBase& rules, std::string_view engine_name) {
  std::ostringstream out;
  out.precision(17);
  const bool zeros = rules.null_policy() == NullPolicy::kAsZero;
  out << "Engine: " << engine_name << "\n";
  out << "  description: exported by ehlc; " << rules.cell_count() << " cells, " << rules.null_count()
      << " null rules (" << (zeros ? "concluding 0" : "omitted") << ")\n";
  for (const Partition& p : rules.inputs()) {
    out << "InputVariable: " << p.name() << "\n  enabled: true\n";
    out << "  range: " << p.min() << " " << p.max() << "\n  lock-range: true\n";
    const auto& c = p.centres();
    for (std::size_t k = 0; k < c.size(); ++k) {
      // Edge sets are shoulders: with the input locked to [c_0, c_{N-1}], a triangle whose
      // outer foot lies beyond the range has membership 1 at the edge centre.
      // Centres near the largest doubles make that foot overflow to infinity, which FLL cannot
      // hold: the centre itself is then the foot (membership 1 there, and nothing lies beyond).
      const auto finite_or_centre = [&](double foot) { return std::isfinite(foot) ? foot : c[k]; };
      const double left = k == 0 ? finite_or_centre(c[0] - (c[1] - c[0])) : c[k - 1];
      const double right = k + 1 == c.size() ? finite_or_centre(c[k] + (c[k] - c[k - 1])) : c[k + 1];
      out << "  term: " << p.name() << "_" << k << " Triangle " << left << " " << c[k] << " " << right << "\n";
    }
  }
  double lo = 0.0;
  double hi = 0.0;
  bool first = true;
  for (const Rule& r : rules.rules()) {
    if (r.is_null()) continue;
    lo = first ? r.consequent : std::min(lo, r.consequent);
    hi = first ? r.consequent : std::max(hi, r.consequent);
    first = false;
  }
  if (!(hi > lo)) hi = lo + 1.0;
  const std::string& y = rules.output_name();
  out << "OutputVariable: " << y << "\n  enabled: true\n  range: " << lo << " " << hi << "\n";
  out << "  lock-range: false\n  aggregation: none\n  defuzzifier: WeightedAverage TakagiSugeno\n";
  out << "  default: nan\n  lock-previous: false\n";
  const auto cells = static_cast<std::uint32_t>(rules.cell_count());
  for (std::uint32_t c = 0; c < cells; ++c) {
    const Rule& r = rules.rule(c);
    if (r.is_null() && !zeros) continue;
    out << "  term: r" << c << " Constant " << (r.is_null() ? 0.0 : r.consequent) << "\n";
  }
  out << "RuleBlock: rules\n  enabled: true\n  conjunction: AlgebraicProduct\n  disjunction: none\n";
  out << "  implication: none\n  activation: General\n";
  std::array<std::uint32_t, kMaxInputs> sets{};
  for (std::uint32_t c = 0; c < cells; ++c) {
    const Rule& r = rules.rule(c);
    if (r.is_null() && !zeros) continue;
    rules.cell_sets(c, sets);
    out << "  rule: if ";
    for (std::size_t j = 0; j < rules.input_count(); ++j) {
      if (j > 0) out << " and ";
      out << rules.input(j).name() << " is " << rules.input(j).name() << "_" << sets[j];
    }
    out << " then " << y << " is r" << c << "\n";
  }
  return out.str();
}

}  // namespace ehlc::fuzzy
