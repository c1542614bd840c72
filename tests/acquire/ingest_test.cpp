#include "dome/acquire/ingest.h"
#include "dome/acquire/manifest.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"

#include "acquire/acquire_test_support.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>

namespace fs = std::filesystem;
using namespace dome;
using namespace dome::acquire;

namespace {

// "075" for whole degrees, "007.5" otherwise, as the Bonn names write them.
std::string angle(double degrees) {
  char buffer[16];
  if (std::abs(degrees - std::round(degrees)) < 1e-9)
    std::snprintf(buffer, sizeof buffer, "%03d", int(std::round(degrees)));
  else
    std::snprintf(buffer, sizeof buffer, "%05.1f", degrees);
  return buffer;
}

// Polar and azimuth angles of Bonn direction `index`, straight from the spec's table.
std::pair<double, double> bonnAngles(int index) {
  for (const DomeRing& ring : bonnDomeRings()) {
    if (index < ring.count) return {ring.thetaDeg, std::fmod(ring.phiOffsetDeg + 360.0 * index / ring.count, 360.0)};
    index -= ring.count;
  }
  return {-1, -1};
}

std::string bonnName(int camera, int light, double viewOffsetDeg = 0) {
  auto [tl, pl] = bonnAngles(light);
  auto [tv, pv] = bonnAngles(camera);
  return "tl" + angle(tl) + " pl" + angle(pl) + " tv" + angle(tv + viewOffsetDeg) + " pv" + angle(pv) + ".png";
}

Rig bonnRig(const Eigen::Vector3d& target = Eigen::Vector3d::Zero()) {
  DomeRigSpec spec;
  spec.width = 12;
  spec.height = 8;
  spec.focalPx = 20;
  spec.target = target;
  return buildDomeRig(spec);
}

const std::vector<std::pair<int, int>> kPairs = {{0, 0}, {5, 17}, {150, 3}, {62, 140}, {100, 101}, {127, 44}};

}  // namespace

TEST(Ingest, BonnNamesParseInIntegerAndDecimalForms) {
  auto a = parseBonnName("tl075 pl000 tv060 pv015.jpg");
  ASSERT_TRUE(a);
  EXPECT_DOUBLE_EQ(a->thetaLight, 75);
  EXPECT_DOUBLE_EQ(a->phiLight, 0);
  EXPECT_DOUBLE_EQ(a->thetaView, 60);
  EXPECT_DOUBLE_EQ(a->phiView, 15);
  auto b = parseBonnName("sample_tl67.5 pl007.5 tv52.5_pv352.5");
  ASSERT_TRUE(b);
  EXPECT_DOUBLE_EQ(b->thetaLight, 67.5);
  EXPECT_DOUBLE_EQ(b->phiView, 352.5);
  EXPECT_FALSE(parseBonnName("IMG_0001.JPG"));
  EXPECT_FALSE(parseBonnName("tl075 pl000 tv060.jpg"));
  EXPECT_NEAR((directionFromAngles(90, 90) - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
}

TEST(Ingest, BonnFolderLandsOnTheRightPairs) {
  test::TempDir dir;
  Eigen::Vector3d target(0.1, -0.05, 0.02);
  Rig rig = bonnRig(target);
  EXPECT_LT((rigTarget(rig) - target).norm(), 1e-9);
  for (auto [camera, light] : kPairs)
    writeImage(dir / "bonn" / bonnName(camera, light), test::pairImage(12, 8, camera % 16, light % 16), ImageTransfer::Srgb, 8);
  IngestReport report = ingestFolder(dir / "bonn", rig, dir / "capture", {});
  ASSERT_EQ(report.matches.size(), kPairs.size());
  EXPECT_LT(report.worstViewErrorDeg, 0.01);  // the names carry the dome's angles to 0.1 degree
  Capture capture = readCapture(dir / "capture");
  for (auto [camera, light] : kPairs) {
    ASSERT_TRUE(capture.hasImage(camera, light)) << camera << " " << light;
    Image expected = readImage(dir / "bonn" / bonnName(camera, light));
    EXPECT_EQ(capture.loadImage(camera, light).pixels, expected.pixels);
  }
  EXPECT_TRUE(checkManifest(dir / "capture").ok());
  EXPECT_EQ(Manifest(dir / "capture").size(), kPairs.size());
}

TEST(Ingest, ToleranceDecidesWhetherAnOffDirectionFits) {
  test::TempDir dir;
  Rig rig = bonnRig();
  // Camera 0 is the zenith; a view 1 degree off it still fits a 2-degree tolerance.
  writeImage(dir / "near" / bonnName(0, 3, 1.0), test::pairImage(12, 8, 0, 3), ImageTransfer::Srgb, 8);
  auto matches = matchIngestFolder(dir / "near", rig, {});
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].camera, 0);
  EXPECT_NEAR(matches[0].viewErrorDeg, 1.0, 1e-6);
  // Halfway between rings (theta 5.5, 0 and 11 on either side): fits no camera.
  writeImage(dir / "far" / "tl000 pl000 tv005.5 pv000.png", test::pairImage(12, 8, 0, 0), ImageTransfer::Srgb, 8);
  try {
    matchIngestFolder(dir / "far", rig, {});
    FAIL() << "accepted a direction 5.5 degrees from every camera";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("from the nearest camera"), std::string::npos) << e.what();
  }
  IngestOptions loose;
  loose.toleranceDeg = 6;
  EXPECT_EQ(matchIngestFolder(dir / "far", rig, loose).size(), 1u);
}

TEST(Ingest, IdPatternsAndClearErrors) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig(12, 8);
  writeImage(dir / "ids/cam3_light5.png", test::pairImage(12, 8, 3, 5), ImageTransfer::Srgb, 8);
  writeImage(dir / "ids/sub/cam6_light0.png", test::pairImage(12, 8, 6, 0), ImageTransfer::Srgb, 8);
  IngestOptions options;
  options.patterns = {"cam{camera}_light{light}.png", "sub/cam{camera}_light{light}.png"};
  options.copy = true;
  IngestReport report = ingestFolder(dir / "ids", rig, dir / "out", options);
  ASSERT_EQ(report.matches.size(), 2u);
  Capture capture = readCapture(dir / "out");
  EXPECT_EQ(capture.rig.images.pattern, "images/c{camera:03}/l{light:03}.png");
  EXPECT_EQ(capture.loadImage(6, 0).pixels, readImage(dir / "ids/sub/cam6_light0.png").pixels);

  auto message = [&](const IngestOptions& o) {
    try {
      matchIngestFolder(dir / "ids", rig, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  writeImage(dir / "ids/holiday.png", test::pairImage(12, 8, 0, 0), ImageTransfer::Srgb, 8);
  EXPECT_NE(message(options).find("holiday.png: name fits no pattern"), std::string::npos) << message(options);
  fs::remove(dir / "ids/holiday.png");
  writeImage(dir / "ids/cam9_light0.png", test::pairImage(12, 8, 0, 0), ImageTransfer::Srgb, 8);
  EXPECT_NE(message(options).find("camera 9"), std::string::npos);
  fs::remove(dir / "ids/cam9_light0.png");
  writeImage(dir / "ids/cam03_light5.png", test::pairImage(12, 8, 0, 0), ImageTransfer::Srgb, 8);
  EXPECT_NE(message(options).find("both give camera 3 under light 5"), std::string::npos) << message(options);
  IngestOptions badPattern;
  badPattern.patterns = {"cam{cam}.png"};
  EXPECT_THROW(matchIngestFolder(dir / "ids", rig, badPattern), InputError);
}

TEST(Ingest, ImagesOfTheWrongSizeAreRefused) {
  test::TempDir dir;
  Rig rig = bonnRig();
  writeImage(dir / "bonn" / bonnName(5, 5), test::pairImage(10, 8, 0, 0), ImageTransfer::Srgb, 8);
  EXPECT_THROW(ingestFolder(dir / "bonn", rig, dir / "out", {}), InputError);
  Rig sized = bonnRigForImages(dir / "bonn", 40);
  EXPECT_EQ(sized.cameras[0].width, 10);
  EXPECT_EQ(sized.cameras.size(), 151u);
  EXPECT_NEAR(sized.cameras[0].K(0, 0), 5 / std::tan(20 * M_PI / 180), 1e-9);
}
