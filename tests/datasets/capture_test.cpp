#include "dome/datasets/capture.h"

#include <gtest/gtest.h>
#include <functional>
#include <nlohmann/json.hpp>

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"
#include "support/temp_dir.h"

using namespace dome;
using nlohmann::json;

namespace {

Rig sampleRig() {
  DomeRigSpec spec;
  spec.directions = bonnDomeDirections(2);
  spec.width = 32;
  spec.height = 24;
  spec.focalPx = 40;
  spec.flashOffset = 0.05;
  spec.name = "sample";
  Rig rig = buildDomeRig(spec);
  rig.cameras[1].distortion = {-0.1, 0.01, 0.001, -0.002, 0.0005};
  rig.cameras[2].flash.reset();
  Light sun;
  sun.id = 100;
  sun.type = Light::Type::Directional;
  sun.direction = Eigen::Vector3d(0.3, 0.4, 0.866).normalized();
  sun.irradiance = Eigen::Vector3d(2, 3, 4);
  rig.lights.push_back(sun);
  rig.images.encoding = Encoding::Srgb;
  rig.images.scale = 0.5;
  rig.images.pattern = "imgs/{camera:03}_{light:02}.png";
  return rig;
}

// Write a rig.json, modify one key, and expect readCapture to fail with a message containing `needles`.
void expectRejected(const std::function<void(json&)>& edit, const std::vector<std::string>& needles) {
  test::TempDir dir;
  json j = jsonFromRig(sampleRig());
  edit(j);
  writeFileAtomically(dir / "rig.json", j.dump());
  try {
    readCapture(dir.path());
    FAIL() << "accepted a bad rig.json: " << j.dump().substr(0, 200);
  } catch (const InputError& e) {
    std::string message = e.what();
    EXPECT_NE(message.find("rig.json"), std::string::npos) << message;
    for (const auto& needle : needles) EXPECT_NE(message.find(needle), std::string::npos) << message;
  }
}

}  // namespace

TEST(Capture, RoundTripKeepsEveryField) {
  test::TempDir dir;
  Rig rig = sampleRig();
  writeRig(dir.path(), rig);
  Capture back = readCapture(dir.path());
  EXPECT_EQ(back.rig.name, rig.name);
  ASSERT_EQ(back.rig.cameras.size(), rig.cameras.size());
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const Camera &a = rig.cameras[i], &b = back.rig.cameras[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.K, b.K);
    EXPECT_EQ(a.R, b.R);
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.distortion, b.distortion);
    EXPECT_EQ(a.flash, b.flash);
  }
  ASSERT_EQ(back.rig.lights.size(), rig.lights.size());
  for (size_t i = 0; i < rig.lights.size(); ++i) {
    const Light &a = rig.lights[i], &b = back.rig.lights[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.type, b.type);
    if (a.type == Light::Type::Point) {
      EXPECT_EQ(a.position, b.position);
      EXPECT_EQ(a.intensity, b.intensity);
    } else {
      EXPECT_LT((a.direction - b.direction).norm(), 1e-15);
      EXPECT_EQ(a.irradiance, b.irradiance);
    }
  }
  EXPECT_EQ(back.rig.images.pattern, rig.images.pattern);
  EXPECT_EQ(back.rig.images.encoding, rig.images.encoding);
  EXPECT_EQ(back.rig.images.scale, rig.images.scale);
}

TEST(Capture, ReadsTheSpecExampleAndIgnoresUnknownKeys) {
  test::TempDir dir;
  const char* text = R"({
    "format": "dome-capture", "version": 1, "name": "echinite-151", "extra-key": {"anything": 1},
    "cameras": [{"id": 0, "width": 640, "height": 480,
      "K": [[1200, 0, 319.5], [0, 1200, 239.5], [0, 0, 1]], "distortion": [0, 0, 0, 0, 0],
      "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [0, 0, 1.0], "flash": 0, "serial": "X"}],
    "lights": [{"id": 0, "type": "point", "position": [0, 0, 1.0], "intensity": [1, 1, 1]}],
    "images": {"pattern": "images/c{camera:03}/l{light:03}.exr", "encoding": "linear", "scale": 1.0}})";
  writeFileAtomically(dir / "rig.json", text);
  Capture c = readCapture(dir.path());
  EXPECT_EQ(c.rig.cameras.at(0).K(0, 2), 319.5);
  EXPECT_EQ(c.rig.cameras.at(0).flash, 0);
  EXPECT_EQ(c.imagePath(0, 0), dir.path() / "images/c000/l000.exr");
  EXPECT_FALSE(c.hasImage(0, 0));
  EXPECT_EQ(c.rig.cameras[0].center(), Eigen::Vector3d(0, 0, 1));
}

TEST(Capture, PatternExpansion) {
  EXPECT_EQ(expandImagePattern("images/c{camera:03}/l{light:03}.exr", 7, 42), "images/c007/l042.exr");
  EXPECT_EQ(expandImagePattern("{camera}-{light:5}.png", 7, 42), "7-00042.png");
  EXPECT_THROW(expandImagePattern("{cam}/{light}.png", 1, 2), InputError);
}

TEST(Capture, RejectsUnknownVersion) { expectRejected([](json& j) { j["version"] = 2; }, {"version", "2"}); }
TEST(Capture, RejectsMissingKey) {
  expectRejected([](json& j) { j["cameras"][1].erase("K"); }, {"'K'", "missing", "camera 1"});
  expectRejected([](json& j) { j.erase("images"); }, {"'images'", "missing"});
  expectRejected([](json& j) { j["lights"][3].erase("intensity"); }, {"'intensity'", "light 3"});
}
TEST(Capture, RejectsMistypedKey) {
  expectRejected([](json& j) { j["cameras"][2]["width"] = "wide"; }, {"'width'", "camera 2"});
  expectRejected([](json& j) { j["cameras"][0]["t"] = {1, 2}; }, {"'t'", "camera 0"});
  expectRejected([](json& j) { j["lights"][1]["type"] = "spot"; }, {"'type'", "light 1"});
  expectRejected([](json& j) { j["images"]["scale"] = "one"; }, {"'scale'"});
}
// get<int>() wrapped integers past 32 bits: camera 4294967297 was read as
// camera 1, width 4294967328 as 32 and version 4294967297 as version 1.
TEST(Capture, RejectsIntegersPastInt) {
  expectRejected([](json& j) { j["cameras"][1]["id"] = 4294967297LL; }, {"'id'", "4294967297"});
  expectRejected([](json& j) { j["cameras"][0]["width"] = 4294967328LL; }, {"'width'", "camera 0"});
  expectRejected([](json& j) { j["lights"][0]["id"] = -2147483649LL; }, {"'id'", "-2147483649"});
  expectRejected([](json& j) { j["version"] = 4294967297LL; }, {"version", "4294967297"});
  expectRejected([](json& j) { j["version"] = 18446744073709551615ULL; }, {"version"});
}
TEST(Capture, RejectsNonRotation) {
  expectRejected([](json& j) { j["cameras"][4]["R"][0][0] = 1.001; }, {"'R'", "rotation", "camera 4"});
  expectRejected([](json& j) { j["cameras"][0]["R"] = {{1, 0, 0}, {0, 1, 0}, {0, 0, -1}}; }, {"'R'", "camera 0"});
}
TEST(Capture, AcceptsRotationWithinTolerance) {
  test::TempDir dir;
  json j = jsonFromRig(sampleRig());
  j["cameras"][0]["R"] = {{1, 0, 0}, {0, 1, 0.00002}, {0, -0.00002, 1}};
  writeFileAtomically(dir / "rig.json", j.dump());
  EXPECT_NO_THROW(readCapture(dir.path()));
}
TEST(Capture, RejectsNonPositiveFocalLength) {
  expectRejected([](json& j) { j["cameras"][3]["K"][0][0] = 0; }, {"'K'", "focal", "camera 3"});
  expectRejected([](json& j) { j["cameras"][3]["K"][1][1] = -5; }, {"'K'", "focal", "camera 3"});
}
TEST(Capture, RejectsDuplicateIds) {
  expectRejected([](json& j) { j["cameras"][5]["id"] = 2; }, {"duplicate", "camera 2"});
  expectRejected([](json& j) { j["lights"][6]["id"] = 0; }, {"duplicate", "light 0"});
}
TEST(Capture, RejectsFlashOfUnknownLight) {
  expectRejected([](json& j) { j["cameras"][1]["flash"] = 77; }, {"'flash'", "77", "camera 1"});
}
TEST(Capture, RejectsPatternOutsideFolder) {
  expectRejected([](json& j) { j["images"]["pattern"] = "../c{camera:03}/l{light:03}.exr"; }, {"'pattern'", "outside"});
  expectRejected([](json& j) { j["images"]["pattern"] = "/tmp/c{camera:03}/l{light:03}.exr"; }, {"'pattern'", "outside"});
  expectRejected([](json& j) { j["images"]["pattern"] = "c{camera:03}.exr"; }, {"'pattern'"});
}
TEST(Capture, RejectsUnknownEncoding) {
  expectRejected([](json& j) { j["images"]["encoding"] = "log"; }, {"'encoding'", "log"});
}

TEST(Capture, RejectsImageOfWrongSizeNamingFileAndCamera) {
  test::TempDir dir;
  Rig rig = sampleRig();
  rig.images.pattern = "images/c{camera:03}/l{light:03}.exr";
  rig.images.encoding = Encoding::Linear;
  writeRig(dir.path(), rig);
  Capture capture{dir.path(), rig};
  writeExr(capture.imagePath(3, 3), Image(32, 24, 0.5f));
  writeExr(capture.imagePath(4, 1), Image(31, 24, 0.5f));
  try {
    readCapture(dir.path());
    FAIL() << "accepted an image of the wrong size";
  } catch (const InputError& e) {
    std::string message = e.what();
    EXPECT_NE(message.find("c004/l001.exr"), std::string::npos) << message;
    EXPECT_NE(message.find("camera 4"), std::string::npos) << message;
  }
  EXPECT_THROW(capture.loadImage(4, 1), InputError);
}

TEST(Capture, LoadImageLinearisesAndScales) {
  test::TempDir dir;
  Rig rig = sampleRig();  // sRGB PNGs, scale 0.5
  Capture capture{dir.path(), rig};
  writeRig(dir.path(), rig);
  Image image(32, 24, 0.25f);
  writeImage(capture.imagePath(0, 0), image, ImageTransfer::Srgb, 8);
  Image back = readCapture(dir.path()).loadImage(0, 0);
  for (float v : back.pixels) EXPECT_NEAR(v, 0.125f, 0.5f * 0.25f * 0.02f);
  try {
    capture.loadImage(0, 5);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera 0 under light 5"), std::string::npos) << e.what();
  }
}

TEST(Capture, RejectsFolderWithoutRig) {
  test::TempDir dir;
  EXPECT_THROW(readCapture(dir.path()), InputError);
  EXPECT_THROW(readCapture(dir / "nope"), InputError);
  writeFileAtomically(dir / "rig.json", "{ not json");
  EXPECT_THROW(readCapture(dir.path()), InputError);
}
