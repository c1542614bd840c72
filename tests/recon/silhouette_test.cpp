#include "dome/recon/silhouette.h"

#include "dome/datasets/error.h"
#include "dome/datasets/random.h"
#include "recon/synthetic.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

namespace dome::recon {
namespace {

Image disc(int w, int h, double cx, double cy, double r, float inside, float outside) {
  Image image(w, h, outside);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (std::hypot(x - cx, y - cy) < r)
        for (int c = 0; c < 3; ++c) image.at(x, y)[c] = inside;
  return image;
}

TEST(Silhouette, OtsuSplitsDarkBackgroundFromLitObject) {
  // Background a decade or more below the object, with a highlight on it.
  Image image = disc(80, 60, 40, 30, 18, 0.2f, 0.001f);
  for (int y = 26; y < 30; ++y)
    for (int x = 36; x < 40; ++x)
      for (int c = 0; c < 3; ++c) image.at(x, y)[c] = 5.f;
  double t = otsuLogLuminanceThreshold(image);
  EXPECT_GT(t, 0.001);
  EXPECT_LT(t, 0.2);
  Mask m = thresholdLuminance(image, t);
  Mask truth = thresholdLuminance(disc(80, 60, 40, 30, 18, 1.f, 0.f), 0.5);
  EXPECT_EQ(m.pixels, truth.pixels);
}

TEST(Silhouette, FixedThresholdIsOnLinearLuminance) {
  Image image(4, 1);
  const float values[4] = {0.0f, 0.09f, 0.11f, 1.0f};
  for (int x = 0; x < 4; ++x)
    for (int c = 0; c < 3; ++c) image.at(x, 0)[c] = values[x];
  SilhouetteOptions options;
  options.threshold = 0.1;
  options.minComponentArea = 0;
  options.maxHoleArea = 0;
  Mask m = silhouetteFromImage(image, options);
  EXPECT_EQ(m.pixels, (std::vector<uint8_t>{0, 0, 1, 1}));
}

TEST(Silhouette, CleanupRemovesSpecksAndSmallHolesButKeepsRealHoles) {
  Mask m = thresholdLuminance(disc(100, 100, 50, 50, 30, 1.f, 0.f), 0.5);
  Mask ring = thresholdLuminance(disc(100, 100, 50, 50, 12, 1.f, 0.f), 0.5);  // a large real hole
  for (size_t i = 0; i < m.pixels.size(); ++i) m.pixels[i] &= !ring.pixels[i];
  Mask expected = m;
  m.at(5, 5) = 1, m.at(6, 5) = 1;       // speck outside
  m.at(50, 25) = 0, m.at(51, 25) = 0;   // pinhole in the object
  SilhouetteOptions options;
  cleanMask(m, options);
  EXPECT_EQ(m.pixels, expected.pixels);
}

TEST(Silhouette, OpeningAndClosing) {
  Mask m = thresholdLuminance(disc(60, 60, 30, 30, 15, 1.f, 0.f), 0.5);
  Mask base = m;
  for (int x = 0; x < 60; ++x) m.at(x, 5) = 1;  // a 1-px line: opening removes it
  for (int y = 20; y < 40; ++y) m.at(30, y) = 0; // a 1-px crack: closing fills it
  SilhouetteOptions options;
  options.openRadius = 1;
  options.closeRadius = 1;
  options.minComponentArea = 0;
  options.maxHoleArea = 0;
  cleanMask(m, options);
  size_t differing = 0;
  for (size_t i = 0; i < m.pixels.size(); ++i) differing += m.pixels[i] != base.pixels[i];
  EXPECT_LT(differing, 12u);  // the disc's outline may lose a few corner pixels to the opening
  for (int x = 0; x < 10; ++x) EXPECT_EQ(m.at(x, 5), 0);
  for (int y = 20; y < 40; ++y) EXPECT_EQ(m.at(30, y), 1);
}

TEST(Silhouette, DegenerateMasksAreDiagnosed) {
  EXPECT_EQ(diagnoseMask(Mask(10, 10, 0)), MaskProblem::Empty);
  EXPECT_EQ(diagnoseMask(Mask(10, 10, 1)), MaskProblem::Full);
  Mask cross(10, 10, 0);
  for (int i = 0; i < 10; ++i) cross.at(i, 5) = 1, cross.at(5, i) = 1;
  EXPECT_EQ(diagnoseMask(cross), MaskProblem::TouchesAllBorders);
  Mask ok(10, 10, 0);
  ok.at(4, 4) = 1;
  EXPECT_EQ(diagnoseMask(ok), MaskProblem::None);
}

TEST(Silhouette, MaskPngRoundTrip) {
  test::TempDir dir;
  Rng rng(2);
  Mask m(37, 23);
  for (auto& p : m.pixels) p = rng.uniformInt(2);
  writeMaskPng(maskPath(dir.path(), 7), m);
  EXPECT_TRUE(std::filesystem::exists(dir / "c007.png"));
  Mask back = readMask(maskPath(dir.path(), 7));
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.pixels, m.pixels);
}

TEST(Silhouette, CaptureWithADegenerateCameraStopsOrSkips) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig(2, 64, 48, 70);
  test::writeFlashCapture(dir.path(), rig, makeIcosphere(0.1, 3, Eigen::Vector3d(0, 0, 0.1)));
  Capture capture = readCapture(dir.path());
  // Black out camera 3's image: an empty mask.
  writeExr(capture.imagePath(3, *rig.cameras[3].flash), Image(64, 48, 0.f));
  try {
    silhouettesFromCapture(capture, {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera 3: empty mask"), std::string::npos) << e.what();
  }
  SilhouetteSourceOptions skip;
  skip.skipDegenerate = true;
  Silhouettes s = silhouettesFromCapture(capture, skip);
  EXPECT_EQ(s.cameras.size(), rig.cameras.size() - 1);
  ASSERT_EQ(s.skipped.size(), 1u);
  for (const Camera& c : s.cameras) EXPECT_NE(c.id, 3);
}

TEST(Silhouette, ACameraWithoutItsFlashImageIsNamedAmongTheSkipped) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig(2, 64, 48, 70);
  test::writeFlashCapture(dir.path(), rig, makeIcosphere(0.1, 3, Eigen::Vector3d(0, 0, 0.1)));
  std::filesystem::remove(readCapture(dir.path()).imagePath(2, *rig.cameras[2].flash));
  Capture capture = readCapture(dir.path());
  Silhouettes s = silhouettesFromCapture(capture, {});
  EXPECT_EQ(s.cameras.size(), rig.cameras.size() - 1);
  for (const Camera& c : s.cameras) EXPECT_NE(c.id, 2);
  ASSERT_EQ(s.skipped.size(), 1u);
  EXPECT_NE(s.skipped[0].find("camera 2: no image under its own flash"), std::string::npos) << s.skipped[0];
}

TEST(Silhouette, MasksFromFilesReplaceThresholding) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig(2, 64, 48, 70);
  test::writeFlashCapture(dir / "capture", rig, makeIcosphere(0.1, 3, Eigen::Vector3d(0, 0, 0.1)));
  Capture capture = readCapture(dir / "capture");
  Silhouettes fromImages = silhouettesFromCapture(capture, {});
  for (size_t v = 0; v < fromImages.cameras.size(); ++v)
    writeMaskPng(maskPath(dir / "masks", fromImages.cameras[v].id), fromImages.masks[v]);
  SilhouetteSourceOptions options;
  options.maskFolder = dir / "masks";
  Silhouettes fromFiles = silhouettesFromCapture(capture, options);
  ASSERT_EQ(fromFiles.masks.size(), fromImages.masks.size());
  for (size_t v = 0; v < fromFiles.masks.size(); ++v) EXPECT_EQ(fromFiles.masks[v].pixels, fromImages.masks[v].pixels);
  std::filesystem::remove(maskPath(dir / "masks", 2));
  EXPECT_THROW(silhouettesFromCapture(capture, options), InputError);
}

}  // namespace
}  // namespace dome::recon
