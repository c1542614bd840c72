#include "dome/acquire/dome_description.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include "acquire/acquire_test_support.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace dome;
using namespace dome::acquire;
using nlohmann::json;

namespace {
json sevenCameras() {
  json cameras = json::array();
  for (int i = 0; i < 7; ++i) cameras.push_back({{"id", i}, {"port", "usb:001,00" + std::to_string(i + 2)}});
  return cameras;
}
}  // namespace

TEST(DomeDescription, ReadsABonnDomeWithSettingsFlashAndTiming) {
  json j{{"format", "dome-description"},
         {"version", 1},
         {"bonn", {{"rings", 2}, {"radius", 0.8}, {"width", 64}, {"height", 48}, {"focal_px", 80}}},
         {"images", {{"extension", "cr2"}, {"encoding", "linear"}}},
         {"settings", {{"iso", 100}, {"shutterspeed", "1/125"}}},
         {"flash", {{"widget", "flashmode"}, {"on", "Fill flash"}, {"off", "Flash off"}, {"power_widget", "flashcompensation"}, {"power", "-1"}}},
         {"timing", {{"arm", 0.1}, {"exposure", 0.3}, {"download", 1.5}}},
         {"cameras", sevenCameras()}};
  j["cameras"][3] = {{"id", 3}, {"serial", "0123"}, {"flash", 3}, {"settings", {{"iso", "200"}}}};
  DomeDescription d = domeDescriptionFromJson(j, "/lab/dome.json");
  ASSERT_EQ(d.rig.cameras.size(), 7u);
  EXPECT_EQ(d.rig.cameras[0].width, 64);
  EXPECT_NEAR(d.rig.cameras[4].center().norm(), 0.8, 1e-12);
  EXPECT_EQ(d.extension, "cr2");
  EXPECT_EQ(d.encoding, Encoding::Linear);
  EXPECT_EQ(d.settingsFor(3).at("iso"), "200");
  EXPECT_EQ(d.settingsFor(2).at("iso"), "100");
  EXPECT_EQ(d.flash.on, "Fill flash");
  EXPECT_EQ(d.flash.powerWidget, "flashcompensation");
  EXPECT_DOUBLE_EQ(d.timing.download, 1.5);
  EXPECT_EQ(d.camera(3).serial, "0123");
  EXPECT_EQ(d.cameraWithFlash(5), 5);
  EXPECT_THROW(d.camera(9), InputError);
}

TEST(DomeDescription, ReadsARigFileBesideIt) {
  test::TempDir dir;
  writeRig(dir / "calib", test::smallDomeRig());
  json j{{"rig", "calib"}, {"cameras", sevenCameras()}};
  writeFileAtomically(dir / "dome.json", j.dump());
  DomeDescription d = readDomeDescription(dir / "dome.json");
  EXPECT_EQ(d.rig.name, "small-dome");
  EXPECT_EQ(d.rig.cameras[0].width, 24);
}

TEST(DomeDescription, BadDescriptionsNameTheProblem) {
  auto message = [](const json& j) {
    try {
      domeDescriptionFromJson(j, "dome.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  json bonn{{"rings", 2}};
  json good{{"bonn", bonn}, {"cameras", sevenCameras()}};
  EXPECT_EQ(message(good), "accepted");
  json j = good;
  j["cameras"].erase(4);
  EXPECT_NE(message(j).find("rig camera 4 has no physical camera"), std::string::npos) << message(j);
  j = good;
  j["cameras"][2]["port"] = "usb:001,002";
  EXPECT_NE(message(j).find("used twice"), std::string::npos);
  j = good;
  j["cameras"][1] = {{"id", 1}};
  EXPECT_NE(message(j).find("needs 'port' or 'serial'"), std::string::npos);
  j = good;
  j["cameras"][1]["flash"] = 2;
  EXPECT_NE(message(j).find("flash of two cameras"), std::string::npos);
  j = good;
  j["cameras"].push_back({{"id", 7}, {"port", "usb:9"}});
  EXPECT_NE(message(j).find("no such camera"), std::string::npos);
  j = good;
  j.erase("bonn");
  EXPECT_NE(message(j).find("'rig'"), std::string::npos);
  // Misspelt keys (their defaults would be used without a word), by place.
  j = good;
  j["timing"] = {{"exposre", 0.5}};
  EXPECT_EQ(message(j), "dome.json: timing: unknown key \"exposre\" (did you mean \"exposure\"?)");
  j = good;
  j["bonn"]["ring"] = 3;
  EXPECT_EQ(message(j), "dome.json: bonn: unknown key \"ring\" (did you mean \"rings\"?)");
  j = good;
  j["cameras"][5]["serail"] = "77";
  EXPECT_EQ(message(j), "dome.json: cameras[5] (camera 5): unknown key \"serail\" (did you mean \"serial\"?)");
  j = good;
  j["flashes"] = json::object();
  EXPECT_EQ(message(j), "dome.json: unknown key \"flashes\" (did you mean \"flash\"?)");
  // Camera settings are gphoto2 widget names: any key is taken.
  j = good;
  j["settings"] = {{"anything-the-camera-has", "1"}};
  EXPECT_EQ(message(j), "accepted");
}
