#include "dome/datasets/image.h"

#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>
#include <fstream>

#include "dome/datasets/error.h"
#include "dome/datasets/random.h"
#include "support/temp_dir.h"

using namespace dome;

namespace {
Image randomImage(int w, int h, float scale, uint64_t seed) {
  Image image(w, h);
  Rng rng(seed);
  for (float& v : image.pixels) v = rng.uniformFloat() * scale;
  return image;
}
}  // namespace

TEST(ImageIo, ExrFloatRoundTripIsExact) {
  test::TempDir dir;
  Image image = randomImage(37, 23, 1000.f, 1);
  writeExr(dir / "a.exr", image, {false, "zip"});
  Image back = readImage(dir / "a.exr");
  ASSERT_EQ(back.width, 37);
  ASSERT_EQ(back.height, 23);
  EXPECT_EQ(back.pixels, image.pixels);
}

TEST(ImageIo, ExrHalfRoundTripWithinHalfPrecision) {
  test::TempDir dir;
  Image image = randomImage(16, 9, 50.f, 2);
  for (const char* compression : {"none", "piz", "zip"}) {
    writeExr(dir / "h.exr", image, {true, compression});
    Image back = readImage(dir / "h.exr");
    for (size_t i = 0; i < image.pixels.size(); ++i)
      EXPECT_NEAR(back.pixels[i], image.pixels[i], std::abs(image.pixels[i]) * 0.001f + 1e-7f) << compression;
  }
}

TEST(ImageIo, ExrLayersAreNamedChannels) {
  test::TempDir dir;
  Image image = randomImage(8, 8, 1.f, 3), albedo = randomImage(8, 8, 1.f, 4);
  writeExr(dir / "l.exr", image, {false, "zip"}, {{"albedo", &albedo}});
  auto input = OIIO::ImageInput::open((dir / "l.exr").string());
  ASSERT_TRUE(input);
  ASSERT_EQ(input->spec().nchannels, 6);
  EXPECT_NE(input->spec().channelindex("albedo.R"), -1);
  Image back = readImage(dir / "l.exr");
  EXPECT_EQ(back.pixels, image.pixels);
}

TEST(ImageIo, PngSrgbLinearisationWithin1Over255) {
  test::TempDir dir;
  Image image = randomImage(64, 32, 1.f, 5);
  writePngSrgb(dir / "a.png", image);
  Image back = readImage(dir / "a.png", ImageTransfer::Srgb);
  for (size_t i = 0; i < image.pixels.size(); ++i)
    EXPECT_NEAR(srgbFromLinear(back.pixels[i]), srgbFromLinear(image.pixels[i]), 0.5f / 255.f + 1e-6f);
  // FromFile knows an 8-bit PNG is sRGB.
  Image automatic = readImage(dir / "a.png");
  EXPECT_EQ(automatic.pixels, back.pixels);
}

TEST(ImageIo, SrgbCurveIsTheStandard) {
  EXPECT_NEAR(linearFromSrgb(0.5f), 0.214041f, 1e-5f);
  EXPECT_NEAR(srgbFromLinear(0.214041f), 0.5f, 1e-5f);
  EXPECT_FLOAT_EQ(linearFromSrgb(0.04f), 0.04f / 12.92f);
  for (int i = 0; i <= 255; ++i) EXPECT_NEAR(srgbFromLinear(linearFromSrgb(i / 255.f)), i / 255.f, 1e-6f);
}

TEST(ImageIo, SixteenBitLinearTiff) {
  test::TempDir dir;
  Image image = randomImage(10, 10, 1.f, 6);
  writeImage(dir / "a.tif", image, ImageTransfer::Linear, 16);
  Image back = readImage(dir / "a.tif", ImageTransfer::Linear);
  for (size_t i = 0; i < image.pixels.size(); ++i) EXPECT_NEAR(back.pixels[i], image.pixels[i], 0.5f / 65535.f + 1e-7f);
}

TEST(ImageIo, JpegAndHdrReadable) {
  test::TempDir dir;
  Image image(20, 10, 0.5f);
  writeImage(dir / "a.jpg", image, ImageTransfer::Srgb, 8);
  Image jpeg = readImage(dir / "a.jpg", ImageTransfer::Srgb);
  for (float v : jpeg.pixels) EXPECT_NEAR(v, 0.5f, 0.02f);
  // Radiance HDR through OpenImageIO directly, then ours.
  {
    auto out = OIIO::ImageOutput::create("hdr");
    OIIO::ImageSpec spec(4, 2, 3, OIIO::TypeDesc::FLOAT);
    std::vector<float> data(24, 3.0f);
    ASSERT_TRUE(out->open((dir / "a.hdr").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, data.data()));
    out->close();
  }
  Image hdr = readImage(dir / "a.hdr");
  for (float v : hdr.pixels) EXPECT_NEAR(v, 3.0f, 0.03f);
}

TEST(ImageIo, ErrorsNameTheFile) {
  test::TempDir dir;
  try {
    readImage(dir / "missing.exr");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.exr"), std::string::npos);
  }
  std::ofstream(dir / "garbage.exr") << "not an image";
  EXPECT_THROW(readImage(dir / "garbage.exr"), InputError);
}

TEST(ImageIo, WritesLeaveNoPartialFiles) {
  test::TempDir dir;
  writeExr(dir / "x.exr", Image(4, 4, 1.f));
  int files = 0;
  for (auto& entry : std::filesystem::directory_iterator(dir.path())) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "x.exr");
  }
  EXPECT_EQ(files, 1);
}
