#include "dome/acquire/manifest.h"
#include "dome/acquire/sha256.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

using namespace dome;
using namespace dome::acquire;

TEST(Sha256, MatchesPublishedVectors) {
  // FIPS 180-4 examples and the empty string.
  EXPECT_EQ(sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

namespace {
ManifestEntry entry(int camera, int light, const std::string& bytes) {
  ManifestEntry e;
  e.camera = camera;
  e.light = light;
  e.file = "images/c" + std::to_string(camera) + "/l" + std::to_string(light) + ".bin";
  e.sha256 = sha256Hex(bytes);
  e.bytes = bytes.size();
  e.serial = "S" + std::to_string(camera);
  e.settings = {{"iso", "100"}};
  return e;
}
}  // namespace

TEST(Manifest, JournalSurvivesWithoutCompactionAndATornLineIsIgnored) {
  test::TempDir dir;
  {
    Manifest m(dir.path());
    m.record(entry(0, 0, "a"));
    m.record(entry(1, 0, "b"));
  }
  {
    std::ofstream journal(dir / "manifest.journal", std::ios::app);
    journal << "{\"camera\": 2, \"light\": 0, \"fi";  // killed mid-write
  }
  Manifest reopened(dir.path());
  EXPECT_EQ(reopened.size(), 2u);
  EXPECT_TRUE(reopened.has(1, 0));
  EXPECT_FALSE(reopened.has(2, 0));
  EXPECT_EQ(reopened.entries()[1].serial, "S1");
  reopened.compact({{2, 0, "camera down"}}, {2});
  EXPECT_FALSE(std::filesystem::exists(dir / "manifest.journal"));
  Manifest compacted(dir.path());
  EXPECT_EQ(compacted.size(), 2u);
  EXPECT_EQ(compacted.entries()[0].settings.at("iso"), "100");
}

TEST(Manifest, CheckFindsMissingAlteredDuplicatedAndUnlistedImages) {
  test::TempDir dir;
  writeFileAtomically(dir / "images/c0/l0.bin", "a");
  writeFileAtomically(dir / "images/c1/l0.bin", "b");
  {
    Manifest m(dir.path());
    m.record(entry(0, 0, "a"));
    m.record(entry(1, 0, "b"));
    m.compact();
  }
  EXPECT_TRUE(checkManifest(dir.path()).ok());
  EXPECT_EQ(checkManifest(dir.path()).entries, 2u);
  writeFileAtomically(dir / "images/c1/l0.bin", "c");  // same size, other bytes
  writeFileAtomically(dir / "images/c2/l0.bin", "d");  // not listed
  ManifestCheck check = checkManifest(dir.path());
  ASSERT_EQ(check.problems.size(), 2u);
  EXPECT_NE(check.problems[0].find("checksum"), std::string::npos);
  EXPECT_NE(check.problems[1].find("not in the manifest"), std::string::npos);
  // A pair journalled again with different contents is a duplicate.
  {
    std::ofstream journal(dir / "manifest.journal");
    journal << jsonFromManifestEntry(entry(0, 0, "zz")).dump() << "\n";
  }
  bool duplicate = false;
  for (const std::string& p : checkManifest(dir.path()).problems) duplicate |= p.find("listed twice") != std::string::npos;
  EXPECT_TRUE(duplicate);
}

// Hand-made inputs through the manifest fuzz target (tests/fuzz) showed
// camera 1e300 cast to int (undefined behaviour) and bytes -1e300 to
// uint64; camera 2^32 + 1 was read as camera 1 without a word.
TEST(Manifest, IdsAndSizesOutOfTheirRangeAreRefusedNamingTheKey) {
  nlohmann::json good = jsonFromManifestEntry(entry(3, 4, "abc"));
  EXPECT_EQ(manifestEntryFromJson(good, "manifest.json").light, 4);
  auto expectRefused = [&](const char* key, const nlohmann::json& value, const std::string& fragment) {
    nlohmann::json bad = good;
    bad[key] = value;
    try {
      manifestEntryFromJson(bad, "manifest.json");
      ADD_FAILURE() << "no error for " << key << " = " << value.dump();
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("manifest.json: bad image entry: key '" + std::string(key) + "'"),
                std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expectRefused("camera", 1e300, "got 1e+300");
  expectRefused("camera", 4294967297LL, "got 4294967297");
  expectRefused("light", -2147483649LL, "from -2147483648 to 2147483647");
  expectRefused("light", 2.5, "whole number");
  expectRefused("camera", "3", "whole number");
  expectRefused("bytes", -1, "from 0 to 18446744073709551615");
  expectRefused("bytes", -1e300, "got -1e+300");
  good["bytes"] = 18446744073709551615ULL;
  EXPECT_EQ(manifestEntryFromJson(good, "manifest.json").bytes, 18446744073709551615ULL);
}
