#include "dome/render/film.h"
#include "support/temp_dir.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>

namespace dome::render {
namespace {

TEST(Film, ExrHasColourAndAovLayers) {
  dome::test::TempDir dir;
  Film f(4, 3, true);
  for (size_t i = 0; i < f.color.pixels.size(); ++i) {
    f.color.pixels[i] = 0.1f * float(i);
    f.albedo.pixels[i] = 0.5f, f.normal.pixels[i] = -1.f, f.depth.pixels[i] = 2.f, f.variance.pixels[i] = 1e-3f;
  }
  writeFilmExr(dir / "f.exr", f, {false, true});
  auto in = OIIO::ImageInput::open((dir / "f.exr").string());
  ASSERT_TRUE(in);
  const auto& spec = in->spec();
  EXPECT_EQ(spec.nchannels, 15);
  EXPECT_EQ(spec.format, OIIO::TypeDesc::FLOAT);
  std::vector<std::string> names(spec.channelnames.begin(), spec.channelnames.end());
  for (std::string c : {"R", "albedo.R", "normal.G", "depth.B", "variance.R"})
    EXPECT_NE(std::find(names.begin(), names.end(), c), names.end()) << c;
  // The colour round-trips exactly in float.
  Image back = readImage(dir / "f.exr");
  for (size_t i = 0; i < back.pixels.size(); ++i) ASSERT_FLOAT_EQ(back.pixels[i], f.color.pixels[i]);
  writeFilmExr(dir / "h.exr", f, {true, false});
  auto half = OIIO::ImageInput::open((dir / "h.exr").string());
  ASSERT_TRUE(half);
  EXPECT_EQ(half->spec().nchannels, 3);
  EXPECT_EQ(half->spec().format, OIIO::TypeDesc::HALF);
}

TEST(Film, ToneMappingAndPng) {
  Image im(2, 1);
  im.pixels = {0.25f, 1.f, 4.f, 0.f, -1.f, 100.f};
  Image clamp = toneMap(im, {1, ToneCurve::Clamp});
  EXPECT_FLOAT_EQ(clamp.pixels[0], 0.5f);
  EXPECT_FLOAT_EQ(clamp.pixels[1], 1.f);
  EXPECT_FLOAT_EQ(clamp.pixels[4], 0.f);
  Image filmic = toneMap(im, {0, ToneCurve::Filmic});
  EXPECT_LT(filmic.pixels[2], 1.f);               // 4 is not clipped
  EXPECT_GT(filmic.pixels[2], filmic.pixels[1]);  // monotonic
  EXPECT_NEAR(filmic.pixels[5], 1.f, 1e-2f);      // saturates
  EXPECT_FLOAT_EQ(filmic.pixels[3], 0.f);
  dome::test::TempDir dir;
  writeFilmPng(dir / "t.png", im, {0, ToneCurve::Filmic});
  Image back = readImage(dir / "t.png");
  EXPECT_NEAR(back.pixels[2], filmic.pixels[2], 0.01f);  // sRGB undone on read
}

}  // namespace
}  // namespace dome::render
