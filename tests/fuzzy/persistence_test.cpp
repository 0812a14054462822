#include "ehlc/fuzzy/persistence.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <zlib.h>
#include <bit>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ehlc/fuzzy/completion.h"
#include "test_data.h"

namespace ehlc::fuzzy {
namespace {

RuleBase trained() {
  RuleBase rb({Partition::uniform("y_ref", -0.1, 0.1, 7), Partition::from_centres("v", {-0.2, -0.01, 0.0, 0.02, 0.2}),
               Partition::uniform("y", -0.1, 0.1, 6)},
              "omega", NullPolicy::kAsZero);
  const auto data = test::sample3(test::smooth3, 300, 4);
  SampleMatrix x = data.x * 0.1;
  extract(rb, x, data.u);
  complete_by_interpolation(rb);
  perturb_to_null(rb, 0.1, 3);
  return rb;
}

std::string error_of(std::span<const std::byte> bytes) {
  try {
    (void)deserialize(bytes);
  } catch (const RuleBaseFormatError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(Persistence, RoundTripIsBitExact) {
  const RuleBase rb = trained();
  const std::vector<std::byte> bytes = serialize(rb);
  const RuleBase back = deserialize(bytes);
  EXPECT_EQ(back, rb);
  EXPECT_EQ(serialize(back), bytes);
  for (std::size_t c = 0; c < rb.cell_count(); ++c) {  // the same bits, not just equal values
    const Rule& a = back.rule(c);
    const Rule& b = rb.rule(c);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.consequent), std::bit_cast<std::uint64_t>(b.consequent));
    EXPECT_EQ(std::bit_cast<std::uint32_t>(a.weight), std::bit_cast<std::uint32_t>(b.weight));
    EXPECT_EQ(a.flags, b.flags);
  }
}

TEST(Persistence, SaveAndLoadAFile) {
  const RuleBase rb = trained();
  const auto path = std::filesystem::path(::testing::TempDir()) / "persistence_test.ehlc";
  save_rule_base(rb, path);
  EXPECT_EQ(load_rule_base(path), rb);
  std::filesystem::remove(path);
  EXPECT_THROW((void)load_rule_base(path), std::runtime_error);
}

TEST(Persistence, RefusesTruncatedFilesAtEveryLength) {
  const std::vector<std::byte> bytes = serialize(trained());
  for (std::size_t len = 0; len < bytes.size(); len += (len < 64 ? 1 : 97)) {
    const std::string what = error_of(std::span(bytes).first(len));
    EXPECT_TRUE(what.find("truncated") != std::string::npos || what.find("not an ehlc") != std::string::npos)
        << "length " << len << ": " << what;
  }
  EXPECT_NE(error_of(std::span(bytes).first(bytes.size() - 1)).find("truncated"), std::string::npos);
}

TEST(Persistence, RefusesEveryCorruptedByte) {
  const std::vector<std::byte> good = serialize(trained());
  for (std::size_t i = 0; i < good.size(); i += (i < 200 ? 1 : 13)) {
    std::vector<std::byte> bad = good;
    bad[i] ^= std::byte{0x20};
    const std::string what = error_of(bad);
    EXPECT_NE(what, "accepted") << "flipped byte " << i;
  }
  std::vector<std::byte> bad = good;
  bad[good.size() / 2] ^= std::byte{1};
  EXPECT_NE(error_of(bad).find("checksum mismatch"), std::string::npos);
}

TEST(Persistence, RefusesOtherVersionsAndFiles) {
  std::vector<std::byte> bytes = serialize(trained());
  bytes[8] = std::byte{2};
  EXPECT_NE(error_of(bytes).find("format version 2 is not supported"), std::string::npos);
  const std::string text = "Engine: not a rule base\n";
  EXPECT_NE(error_of(std::as_bytes(std::span(text))).find("not an ehlc rule base"), std::string::npos);
  std::vector<std::byte> longer = serialize(trained());
  longer.push_back(std::byte{0});
  EXPECT_NE(error_of(longer).find("unexpected bytes"), std::string::npos);
}

TEST(Persistence, AFailedSaveKeepsThePreviousFile) {
  const RuleBase rb = trained();
  const auto dir = std::filesystem::path(::testing::TempDir()) / "ehlc_no_such_dir";
  std::filesystem::remove_all(dir);
  EXPECT_THROW(save_rule_base(rb, dir / "x.ehlc"), std::runtime_error);
  const auto path = std::filesystem::path(::testing::TempDir()) / "keep.ehlc";
  save_rule_base(rb, path);
  const std::string tmp = path.string() + ".tmp." + std::to_string(::getpid());
  std::filesystem::create_directory(tmp);  // the temporary cannot be written
  EXPECT_THROW(save_rule_base(test::grid3(3), path), std::runtime_error);
  EXPECT_EQ(load_rule_base(path), rb);
  std::filesystem::remove_all(tmp);
  std::filesystem::remove(path);
}

// Edits one rule of a valid file and recomputes the checksum, so the edit reaches the
// field-by-field validation behind the CRC.
std::string error_after_edit(std::size_t rule, std::size_t offset_in_rule, std::byte value,
                             std::size_t second_offset = 16, std::byte second_value = std::byte{0}) {
  std::vector<std::byte> bytes = serialize(trained());
  const std::size_t table = bytes.size() - 4 - trained().cell_count() * 16;
  bytes[table + rule * 16 + offset_in_rule] = value;
  if (second_offset < 16) bytes[table + rule * 16 + second_offset] = second_value;
  const auto crc = static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size() - 4)));
  std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);
  return error_of(bytes);
}

TEST(Persistence, ValidatesEveryRuleBehindTheChecksum) {
  const RuleBase rb = trained();
  std::size_t null_rule = 0;
  std::size_t learnt_rule = 0;
  for (std::size_t c = 0; c < rb.cell_count(); ++c) {
    if (rb.rule(c).is_null()) null_rule = c;
    if (!rb.rule(c).is_null() && rb.rule(c).flags == 0) learnt_rule = c;
  }
  ASSERT_TRUE(rb.rule(null_rule).is_null());
  // A null rule with a consequent (byte 7 is the top byte of the double).
  EXPECT_NE(error_after_edit(null_rule, 7, std::byte{0x40}).find("is null but carries"), std::string::npos);
  EXPECT_NE(error_after_edit(learnt_rule, 12, std::byte{0x80}).find("unknown flags"), std::string::npos);
  EXPECT_NE(error_after_edit(learnt_rule, 13, std::byte{1}).find("non-zero reserved"), std::string::npos);
  EXPECT_NE(error_after_edit(learnt_rule, 12, std::byte{kRuleInterpolated}).find("interpolated but has a non-zero"),
            std::string::npos);
  // Exponent all ones: infinity or NaN.
  EXPECT_NE(error_after_edit(learnt_rule, 7, std::byte{0x7f}, 6, std::byte{0xf0}).find("non-finite"),
            std::string::npos);
  EXPECT_EQ(error_after_edit(learnt_rule, 0, std::byte{0x11}), "accepted");  // a different but valid consequent
}

}  // namespace
}  // namespace ehlc::fuzzy

namespace ehlc::fuzzy {
namespace {

TEST(Persistence, ExportFllWritesFiniteFeetForExtremeCentres) {
  // The shoulders' outer feet, c_0 - (c_1 - c_0) and c_N + (c_N - c_{N-1}), overflowed to -inf
  // and inf here; FLL holds no infinity.
  const double big = 1.7e308;
  RuleBase rb({Partition::from_centres("x", {-big, 0.0, big}), Partition::uniform("z", 0.0, 1.0, 2)}, "u");
  for (Rule& r : rb.rules()) {
    r.consequent = 1.0;
    r.flags = 0;
  }
  const std::string fll = to_fll(rb, "extreme");
  EXPECT_EQ(fll.find("inf"), std::string::npos) << fll;
  // The edge sets' feet are their centres: "Triangle c c next" and "Triangle previous c c".
  const auto term = [&fll](const std::string& name) {
    const std::size_t at = fll.find("term: " + name + " Triangle ");
    return at == std::string::npos ? std::string() : fll.substr(at, fll.find('\n', at) - at);
  };
  std::istringstream first(term("x_0").substr(std::string("term: x_0 Triangle ").size()));
  double a = 0;
  double b = 0;
  double c = 0;
  first >> a >> b >> c;
  EXPECT_EQ(a, -big);
  EXPECT_EQ(b, -big);
  EXPECT_EQ(c, 0.0);
  std::istringstream last(term("x_2").substr(std::string("term: x_2 Triangle ").size()));
  last >> a >> b >> c;
  EXPECT_EQ(a, 0.0);
  EXPECT_EQ(b, big);
  EXPECT_EQ(c, big);
  // An ordinary partition keeps its feet beyond the range.
  EXPECT_EQ(term("z_0"), "term: z_0 Triangle -1 0 1");
}

}  // namespace
}  // namespace ehlc::fuzzy
