#include "dome/btf/btf_file.h"
#include "dome/datasets/error.h"
#include "support/input_error.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <functional>

namespace fs = std::filesystem;
using namespace dome::btf;

namespace {

// Values exactly representable in half: ((t + 2v + 3l + 5c) mod 17) / 16.
Btf patternBtf(int width, int height, int rings) {
  Btf btf = makeBtf(width, height, bonnLayout(rings), bonnLayout(rings));
  btf.missing.assign(btf.texelCount() * btf.entriesPerTexel(), 0);
  for (size_t t = 0; t < btf.texelCount(); ++t)
    for (size_t v = 0; v < btf.viewCount(); ++v)
      for (size_t l = 0; l < btf.lightCount(); ++l) {
        Eigen::Vector3f rgb;
        for (int c = 0; c < 3; ++c) rgb[c] = float((t + 2 * v + 3 * l + 5 * size_t(c)) % 17) / 16.0f;
        btf.setRgb(t, v, l, rgb);
        btf.missing[btf.entryIndex(t, v, l)] = (t + v + l) % 5 == 0;
      }
  return btf;
}

void flipBit(const fs::path& file, uint64_t offsetFromEnd) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(0, std::ios::end);
  std::streamoff pos = std::streamoff(uint64_t(f.tellg()) - offsetFromEnd);
  f.seekg(pos);
  char c;
  f.get(c);
  c ^= 0x10;
  f.seekp(pos);
  f.put(c);
}

std::string errorOf(const fs::path& path) {
  return dome::test::inputErrorOf([&] { readBtf(path); });
}

// A hand edit of a written file's header, as a damaged or edited file has.
void editHeader(const fs::path& file, const std::function<void(nlohmann::json&)>& change) {
  auto header = nlohmann::json::parse(std::ifstream(file / "header.json"));
  change(header);
  std::ofstream(file / "header.json") << header.dump();
}

// The smallest compressed file: one texel, one array.
CompressedBtf tinyCompressedBtf() {
  CompressedBtf c;
  c.codec = "pca";
  c.width = c.height = 1;
  c.lights = c.views = bonnLayout(2);
  std::vector<float> f = {1.f};
  c.arrays["a"] = NpyArray::fromFloats({1}, f.data());
  return c;
}

}  // namespace

TEST(BtfFile, RoundTripIsExact) {
  dome::test::TempDir dir;
  Btf btf = patternBtf(5, 3, 3);
  writeBtf(dir / "a.btf", btf);
  Btf back = readBtf(dir / "a.btf");
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.values, btf.values);
  EXPECT_EQ(back.missing, btf.missing);
  ASSERT_EQ(back.lights.size(), btf.lights.size());
  for (size_t i = 0; i < btf.lights.size(); ++i) EXPECT_EQ(back.lights.directions[i], btf.lights.directions[i]);
  EXPECT_EQ(back.lights.name, "bonn-rings3");
  // Writing over an existing file replaces it.
  btf.values[7] = floatToHalf(0.25f);
  writeBtf(dir / "a.btf", btf);
  EXPECT_EQ(readBtf(dir / "a.btf").values, btf.values);
}

TEST(BtfFile, TexelRangesStream) {
  dome::test::TempDir dir;
  Btf btf = patternBtf(4, 4, 2);
  {
    BtfStreamWriter writer(dir / "s.btf", 4, 4, btf.lights, btf.views);
    size_t d = btf.dimension(), e = btf.entriesPerTexel();
    for (size_t first = 0; first < 16; first += 5) {
      size_t n = std::min<size_t>(5, 16 - first);
      writer.write(n, &btf.values[first * d], &btf.missing[first * e]);
    }
    writer.commit();
  }
  BtfReader reader(dir / "s.btf");
  reader.verify();
  Btf part = reader.readTexels(6, 3);
  for (size_t t = 0; t < 3; ++t)
    for (size_t i = 0; i < btf.dimension(); ++i) ASSERT_EQ(part.values[t * btf.dimension() + i], btf.values[(6 + t) * btf.dimension() + i]);
  EXPECT_TRUE(part.isMissing(0, 0, 0) == btf.isMissing(6, 0, 0));
}

TEST(BtfFile, CompressedRoundTripIsExact) {
  dome::test::TempDir dir;
  CompressedBtf c;
  c.codec = "pca";
  c.params = {{"components", 2}};
  c.width = 2;
  c.height = 1;
  c.lights = c.views = bonnLayout(2);
  std::vector<float> f = {1.5f, -2.0f, 3.25f, 0.125f};
  std::vector<int32_t> ids = {3, 1};
  c.arrays["a"] = NpyArray::fromFloats({2, 2}, f.data());
  c.arrays["b"] = NpyArray::fromInts({2}, ids.data());
  writeCompressedBtf(dir / "c.btf", c);
  EXPECT_EQ(btfFileKind(dir / "c.btf"), "compressed");
  CompressedBtf back = readCompressedBtf(dir / "c.btf");
  EXPECT_EQ(back.codec, "pca");
  EXPECT_EQ(back.params["components"], 2);
  EXPECT_EQ(back.arrays["a"].toFloats(), f);
  EXPECT_EQ(back.arrays["b"].toInts(), ids);
  EXPECT_EQ(back.sizeBytes(), c.sizeBytes());
  EXPECT_THROW(readBtf(dir / "c.btf"), dome::InputError);  // not raw
}

TEST(BtfFile, TruncatedFileIsRefused) {
  dome::test::TempDir dir;
  writeBtf(dir / "t.btf", patternBtf(3, 3, 2));
  fs::resize_file(dir / "t.btf" / "values.npy", fs::file_size(dir / "t.btf" / "values.npy") - 10);
  std::string error = errorOf(dir / "t.btf");
  EXPECT_NE(error.find("values.npy"), std::string::npos) << error;
  EXPECT_NE(error.find("truncated"), std::string::npos) << error;
}

TEST(BtfFile, BitFlipIsRefused) {
  dome::test::TempDir dir;
  writeBtf(dir / "f.btf", patternBtf(3, 3, 2));
  flipBit(dir / "f.btf" / "values.npy", 7);
  std::string error = errorOf(dir / "f.btf");
  EXPECT_NE(error.find("checksum mismatch"), std::string::npos) << error;
  // The mask too.
  writeBtf(dir / "g.btf", patternBtf(3, 3, 2));
  flipBit(dir / "g.btf" / "missing.npy", 1);
  EXPECT_NE(errorOf(dir / "g.btf").find("missing.npy: checksum mismatch"), std::string::npos);
}

TEST(BtfFile, WrongVersionIsRefused) {
  dome::test::TempDir dir;
  writeBtf(dir / "v.btf", patternBtf(2, 2, 2));
  auto header = nlohmann::json::parse(std::ifstream(dir / "v.btf" / "header.json"));
  header["format_version"] = 2;
  std::ofstream(dir / "v.btf" / "header.json") << header.dump();
  std::string error = errorOf(dir / "v.btf");
  EXPECT_NE(error.find("format_version 2 is not supported"), std::string::npos) << error;
  EXPECT_NE(errorOf(dir / "nothing.btf").find("not a dome BTF"), std::string::npos);
  // 2^32 + 1 is not version 1 (get<int>() wrapped it).
  header["format_version"] = 4294967297LL;
  std::ofstream(dir / "v.btf" / "header.json") << header.dump();
  error = errorOf(dir / "v.btf");
  EXPECT_NE(error.find("format_version 4294967297 is not supported"), std::string::npos) << error;
}

// A header whose light or view count disagrees with the arrays was accepted
// (issue 26): which of the two is right cannot be told, so it is refused.
TEST(BtfFile, HeaderCountsDisagreeingWithTheArraysAreRefused) {
  dome::test::TempDir dir;
  auto edit = [](const fs::path& file, const char* key, const nlohmann::json& value) {
    editHeader(file, [&](nlohmann::json& h) { h[key] = value; });
  };
  writeBtf(dir / "v.btf", patternBtf(2, 2, 2));
  edit(dir / "v.btf", "view_count", 99);
  std::string error = errorOf(dir / "v.btf");
  EXPECT_NE(error.find((dir / "v.btf").string()), std::string::npos) << error;
  EXPECT_NE(error.find("view_count"), std::string::npos) << error;
  EXPECT_NE(error.find("99"), std::string::npos) << error;
  EXPECT_THROW(btfFileInfo(dir / "v.btf", false), dome::InputError);
  writeBtf(dir / "l.btf", patternBtf(2, 2, 2));
  edit(dir / "l.btf", "light_count", "7");
  EXPECT_NE(errorOf(dir / "l.btf").find("light_count"), std::string::npos);
  // Compressed files too.
  writeCompressedBtf(dir / "c.btf", tinyCompressedBtf());
  edit(dir / "c.btf", "light_count", 3);
  error = dome::test::inputErrorOf([&] { readCompressedBtf(dir / "c.btf"); });
  EXPECT_NE(error.find("light_count"), std::string::npos) << error;
  EXPECT_NE(error.find("c.btf"), std::string::npos) << error;
  // The counts may be left out (README lists no such required key).
  writeBtf(dir / "n.btf", patternBtf(2, 2, 2));
  editHeader(dir / "n.btf", [](nlohmann::json& h) {
    h.erase("light_count");
    h.erase("view_count");
  });
  EXPECT_EQ(errorOf(dir / "n.btf"), "");
}

TEST(BtfFile, WrongTypedHeaderKeysAreRefusedByName) {
  dome::test::TempDir dir;
  const std::vector<std::pair<const char*, nlohmann::json>> cases = {
      {"width", "x"}, {"height", 2.5}, {"quantity", 5}, {"light_layout", {1}}, {"view_layout", nullptr}, {"kind", 3}};
  for (const auto& [key, value] : cases) {
    fs::path file = dir / (std::string(key) + ".btf");
    writeBtf(file, patternBtf(2, 2, 2));
    editHeader(file, [&](nlohmann::json& h) { h[key] = value; });
    std::string error = errorOf(file);  // an InputError, not nlohmann's exception
    EXPECT_NE(error.find(file.string()), std::string::npos) << key << ": " << error;
    EXPECT_NE(error.find(std::string("'") + key + "'"), std::string::npos) << key << ": " << error;
    EXPECT_THROW(btfFileInfo(file, false), dome::InputError) << key;
  }
}

TEST(BtfFile, ACompressedFileOfNoKnownCodecIsRefusedByName) {
  dome::test::TempDir dir;
  for (const char* codec : {"", "zip"}) {
    fs::path file = dir / (std::string("c") + codec + ".btf");
    writeCompressedBtf(file, tinyCompressedBtf());
    editHeader(file, [&](nlohmann::json& h) { h["codec"] = codec; });
    const std::string error = dome::test::inputErrorOf([&] { readCompressedBtf(file); });
    EXPECT_NE(error.find(file.string()), std::string::npos) << error;
    EXPECT_NE(error.find("'codec'"), std::string::npos) << error;
  }
}

// The BTF header fuzz target (tests/fuzz) found "data_offset": 8.9e101 cast
// to uint64 (undefined behaviour); a negative or fractional size, offset,
// checksum or dimension, or one past its type, is the same kind of damage.
TEST(BtfFile, ArrayEntriesOutOfTheirRangeAreRefusedByName) {
  dome::test::TempDir dir;
  const std::vector<std::pair<const char*, nlohmann::json>> cases = {
      {"data_offset", 8.888888888888889e101}, {"data_offset", -128}, {"data_bytes", 2.5},
      {"crc32", 4294967296LL},                {"crc32", -1},         {"shape", {2, -3}},
      {"shape", {1e300}},                     {"shape", 7}};
  int i = 0;
  for (const auto& [key, value] : cases) {
    fs::path file = dir / ("a" + std::to_string(i++) + ".btf");
    writeBtf(file, patternBtf(2, 2, 2));
    editHeader(file, [&](nlohmann::json& h) { h["arrays"]["values"][key] = value; });
    std::string error = errorOf(file);
    EXPECT_NE(error.find(file.string()), std::string::npos) << key << ": " << error;
    EXPECT_NE(error.find("'values'"), std::string::npos) << key << ": " << error;
    EXPECT_THROW(btfFileInfo(file, false), dome::InputError) << key;
  }
  // A shape whose element count wraps 64 bits, with data_bytes to match the wrapped product.
  fs::path file = dir / "wrap.btf";
  writeBtf(file, patternBtf(2, 2, 2));
  editHeader(file, [](nlohmann::json& h) {
    h["arrays"]["missing"]["shape"] = {int64_t(1) << 62, 4, 1};
    h["arrays"]["missing"]["data_bytes"] = 0;
  });
  EXPECT_NE(errorOf(file).find("too large"), std::string::npos) << errorOf(file);
}

TEST(BtfFile, InfoReportsContents) {
  dome::test::TempDir dir;
  writeBtf(dir / "i.btf", patternBtf(3, 2, 2));
  nlohmann::json info = btfFileInfo(dir / "i.btf", true);
  EXPECT_EQ(info["kind"], "raw");
  EXPECT_EQ(info["width"], 3);
  EXPECT_EQ(info["light_count"], 7);
  EXPECT_EQ(info["quantity"], "abrdf_cos");
  size_t expected = 0;
  for (size_t t = 0; t < 6; ++t)
    for (size_t v = 0; v < 7; ++v)
      for (size_t l = 0; l < 7; ++l) expected += (t + v + l) % 5 == 0;
  EXPECT_EQ(info["missing_entries"], expected);
  EXPECT_EQ(info["missing_by_reason"], nlohmann::json({{"unspecified", expected}}));
}

// The mask's bytes say why an entry is missing (btf.h); they round-trip,
// every non-zero byte counts as missing, and info counts them by reason.
TEST(BtfFile, MissingReasonsRoundTripAndAreCounted) {
  dome::test::TempDir dir;
  Btf btf = patternBtf(3, 2, 2);
  std::map<std::string, size_t> want;
  for (size_t e = 0; e < btf.missing.size(); ++e) {
    if (!btf.missing[e]) continue;
    btf.missing[e] = uint8_t(1 + e % 5);  // every reason, Unspecified to NoImage
    want[missingReasonName(MissingReason(btf.missing[e]))]++;
  }
  btf.missing[1] = 200;  // a byte no reason names: still missing
  want["unknown"]++;
  writeBtf(dir / "r.btf", btf);
  Btf back = readBtf(dir / "r.btf");
  EXPECT_EQ(back.missing, btf.missing);
  EXPECT_TRUE(back.isMissing(0, 0, 1));
  nlohmann::json info = btfFileInfo(dir / "r.btf", false);
  EXPECT_EQ(info["missing_entries"].get<size_t>(), back.missingCount());
  EXPECT_EQ(info["missing_by_reason"], nlohmann::json(want));
  EXPECT_STREQ(missingReasonName(MissingReason::Occluded), "occluded");
}

TEST(BtfFile, PythonWithNumpyReadsIt) {
  dome::test::TempDir dir;
  writeBtf(dir / "p.btf", patternBtf(4, 3, 3));
  std::string command = std::string(DOME_BTF_PYTHON) + " " + DOME_BTF_READ_SCRIPT + " " + (dir / "p.btf").string();
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
}

// The "completed" header key: written and read back, false for files written
// before it existed (no key), shown by info; the missing mask is kept.
TEST(BtfFile, CompletedFlagRoundTrips) {
  dome::test::TempDir dir;
  Btf btf = patternBtf(3, 2, 2);
  EXPECT_FALSE(btf.completed);
  EXPECT_FALSE(btf.usable());
  writeBtf(dir / "plain.btf", btf);
  btf.completed = true;
  EXPECT_TRUE(btf.usable());
  writeBtf(dir / "done.btf", btf);
  Btf plain = readBtf(dir / "plain.btf"), done = readBtf(dir / "done.btf");
  EXPECT_FALSE(plain.completed);
  EXPECT_TRUE(done.completed);
  EXPECT_EQ(done.missing, btf.missing);  // provenance kept
  EXPECT_TRUE(BtfReader(dir / "done.btf").completed());
  EXPECT_TRUE(BtfReader(dir / "done.btf").readTexels(1, 2).completed);
  EXPECT_EQ(btfFileInfo(dir / "done.btf", true)["completed"], true);
  EXPECT_EQ(btfFileInfo(dir / "plain.btf", true)["completed"], false);
  // An older file: no key at all reads as not completed.
  nlohmann::json header = nlohmann::json::parse(std::ifstream(dir / "done.btf" / "header.json"));
  header.erase("completed");
  std::ofstream(dir / "done.btf" / "header.json") << header.dump();
  EXPECT_FALSE(readBtf(dir / "done.btf").completed);
  header["completed"] = "yes";
  std::ofstream(dir / "done.btf" / "header.json") << header.dump();
  EXPECT_NE(errorOf(dir / "done.btf").find("'completed' is not a boolean"), std::string::npos);
}
