#include "dome/datasets/json_keys.h"

#include "support/input_error.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace dome {
namespace {

std::string errorOf(const nlohmann::json& j, std::initializer_list<const char*> known) {
  return test::inputErrorOf([&] { requireKnownKeys(j, known, "file.json: camera"); });
}

TEST(JsonKeys, KnownKeysPassAndOthersAreNamed) {
  EXPECT_EQ(errorOf({{"eye", 1}, {"fovY", 2}}, {"eye", "target", "fovY"}), "");
  EXPECT_EQ(errorOf(nlohmann::json::object(), {"eye"}), "");
  // Not an object: left to the reader, which says what it expected.
  EXPECT_EQ(errorOf(nlohmann::json::array({1, 2}), {"eye"}), "");
  EXPECT_EQ(errorOf(3.5, {"eye"}), "");
  // One letter off, one missing, one swapped, case: the nearest key is offered.
  EXPECT_EQ(errorOf({{"fov", 2}}, {"eye", "fovY"}), "file.json: camera: unknown key \"fov\" (did you mean \"fovY\"?)");
  EXPECT_EQ(errorOf({{"taregt", 2}}, {"eye", "target"}),
            "file.json: camera: unknown key \"taregt\" (did you mean \"target\"?)");
  EXPECT_EQ(errorOf({{"FovY", 2}}, {"eye", "fovY"}), "file.json: camera: unknown key \"FovY\" (did you mean \"fovY\"?)");
  // Nothing close: the known keys, sorted.
  EXPECT_EQ(errorOf({{"position", 2}}, {"up", "eye", "target"}),
            "file.json: camera: unknown key \"position\" (known keys: eye, target, up)");
}

TEST(JsonKeys, TheClosestOfSeveralCandidatesIsOffered) {
  EXPECT_NE(errorOf({{"roughnessu", 1}}, {"roughness", "roughnessU", "roughnessV"}).find("\"roughnessU\"?"),
            std::string::npos);
  EXPECT_NE(errorOf({{"sunRadiance", 1}, {"sunRadious", 1}}, {"sunRadius", "sunRadiance"}).find("\"sunRadius\"?"),
            std::string::npos);
}

}  // namespace
}  // namespace dome
