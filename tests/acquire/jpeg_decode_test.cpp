#include "dome/acquire/correction.h"
#include "dome/acquire/jpeg_decode.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"

#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <turbojpeg.h>

#include <cmath>
#include <fstream>
#include <iterator>

namespace fs = std::filesystem;
using namespace dome;
using namespace dome::acquire;

namespace {

// Camera-like content: smooth shading and per-pixel noise, and optionally
// sharp saturated colour edges (where chroma upsampling differs most).
std::vector<unsigned char> testPixels(int w, int h, int channels, bool edges = true) {
  std::vector<unsigned char> out(size_t(w) * h * channels);
  Rng rng(11);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) {
        double v = 0.5 + 0.35 * std::sin(0.09 * x + 0.7 * c) * std::cos(0.05 * y) + 0.04 * (rng.uniformDouble() - 0.5);
        if (edges && (x / 13 + y / 11) % 5 == 0) v = c == 0 ? 0.95 : 0.08;  // saturated red squares
        out[(size_t(y) * w + x) * channels + c] = (unsigned char)std::lround(255 * std::clamp(v, 0.0, 1.0));
      }
  return out;
}

std::vector<unsigned char> readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A JPEG made by TurboJPEG at quality 95 with the given chroma subsampling.
fs::path writeJpeg(const fs::path& path, int w, int h, int subsampling, bool edges = true) {
  const bool grey = subsampling == TJSAMP_GRAY;
  std::vector<unsigned char> pixels = testPixels(w, h, grey ? 1 : 3, edges);
  tjhandle handle = tjInitCompress();
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  int rc = tjCompress2(handle, pixels.data(), w, 0, h, grey ? TJPF_GRAY : TJPF_RGB, &jpeg, &size, subsampling, 95, 0);
  EXPECT_EQ(rc, 0) << tjGetErrorStr2(handle);
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(jpeg), std::streamsize(size));
  tjFree(jpeg);
  tjDestroy(handle);
  return path;
}

// Decoded RGBX against OpenImageIO's decode (readEncodedImage: byte / 255):
// the largest difference in 8-bit levels and the mean.
std::pair<int, double> compareWithOiio(const std::vector<unsigned char>& rgbx, const Image& oiio) {
  int worst = 0;
  double sum = 0;
  for (size_t i = 0; i < size_t(oiio.width) * oiio.height; ++i)
    for (int c = 0; c < 3; ++c) {
      int reference = int(std::lround(oiio.pixels[i * 3 + c] * 255.f));
      int d = std::abs(int(rgbx[i * 4 + c]) - reference);
      worst = std::max(worst, d);
      sum += d;
    }
  return {worst, sum / (3.0 * oiio.width * oiio.height)};
}

}  // namespace

TEST(JpegDecode, AccurateDecodeGivesOpenImageIOsBytes) {
  test::TempDir dir;
  JpegDecoder decoder;
  // Odd sizes (partial MCUs) and every common chroma subsampling, plus grey,
  // and a JPEG written by OpenImageIO itself (through the datasets library).
  std::vector<fs::path> files = {writeJpeg(dir / "420.jpg", 97, 61, TJSAMP_420), writeJpeg(dir / "422.jpg", 64, 33, TJSAMP_422),
                                 writeJpeg(dir / "444.jpg", 45, 50, TJSAMP_444), writeJpeg(dir / "grey.jpg", 31, 17, TJSAMP_GRAY)};
  Image scene(120, 80);
  for (size_t i = 0; i < scene.pixels.size(); ++i) scene.pixels[i] = float(i % 251) / 250.f;
  writeImage(dir / "oiio.jpg", scene, ImageTransfer::Srgb, 8);
  files.push_back(dir / "oiio.jpg");
  for (const fs::path& file : files) {
    std::vector<unsigned char> bytes = readBytes(file), rgbx;
    ASSERT_TRUE(looksLikeJpeg(bytes.data(), bytes.size()));
    JpegDecoder::Header head = decoder.decodeRgbx(bytes.data(), bytes.size(), JpegDecodeMode::Accurate, rgbx, file.string());
    Image oiio = readEncodedImage(file);
    ASSERT_EQ(head.width, oiio.width) << file;
    ASSERT_EQ(head.height, oiio.height) << file;
    EXPECT_TRUE(head.rgbOrGrey);
    ASSERT_EQ(rgbx.size(), size_t(head.width) * head.height * 4);
    auto [worst, mean] = compareWithOiio(rgbx, oiio);
    EXPECT_EQ(worst, 0) << file;  // bit for bit: the same library, the same settings
  }
}

TEST(JpegDecode, FastDecodeStaysWithinAStatedBound) {
  // The fast mode (libjpeg-turbo's fast integer DCT and box chroma
  // upsampling) against OpenImageIO's (= the accurate) decode, in 8-bit
  // levels. Bounds: on smooth, noisy content no sample off by more than 16
  // and a mean under 2 (the fast DCT's rounding moves most samples by a
  // level: a bias near 0.5% where the colour fit is held to 0.1%); across
  // sharp saturated colour edges up to 128 with 4:2:0 chroma (box upsampling
  // smears the edge) and 24 with 4:4:4. Measured here: 11 / 1.5 and 5 / 1.2
  // smooth, 79 / 4.3 and 13 / 1.3 with edges (4:2:0 / 4:4:4). It saves only
  // 5-15% of the decode, so the correction keeps the accurate mode.
  test::TempDir dir;
  JpegDecoder decoder;
  struct Case {
    int subsampling;
    bool edges;
    int worst;
    double mean;
  };
  for (Case k : {Case{TJSAMP_420, false, 16, 2.0}, Case{TJSAMP_444, false, 16, 2.0}, Case{TJSAMP_420, true, 128, 6.0},
                 Case{TJSAMP_444, true, 24, 2.0}}) {
    fs::path file = writeJpeg(dir / ("fast" + std::to_string(k.subsampling) + (k.edges ? "e" : "") + ".jpg"), 160, 96,
                              k.subsampling, k.edges);
    std::vector<unsigned char> bytes = readBytes(file), rgbx;
    decoder.decodeRgbx(bytes.data(), bytes.size(), JpegDecodeMode::Fast, rgbx, file.string());
    auto [worst, mean] = compareWithOiio(rgbx, readEncodedImage(file));
    EXPECT_LE(worst, k.worst) << file;
    EXPECT_LT(mean, k.mean) << file;
    EXPECT_GT(worst, 0) << "the fast mode decoded like the accurate one: its flags were not applied";
  }
}

TEST(JpegDecode, DamagedFilesAreInputErrors) {
  test::TempDir dir;
  JpegDecoder decoder;
  std::vector<unsigned char> bytes = readBytes(writeJpeg(dir / "a.jpg", 64, 48, TJSAMP_420)), rgbx;
  // Cut in half: libjpeg would pad it with grey and warn; that is an error here.
  std::vector<unsigned char> truncated(bytes.begin(), bytes.begin() + std::ptrdiff_t(bytes.size() / 2));
  EXPECT_THROW(decoder.decodeRgbx(truncated.data(), truncated.size(), JpegDecodeMode::Accurate, rgbx, "cut.jpg"), InputError);
  std::vector<unsigned char> garbage = {0xff, 0xd8, 0xff, 0x00, 0x13, 0x37};
  EXPECT_THROW(decoder.header(garbage.data(), garbage.size(), "garbage.jpg"), InputError);
  // The decoder is still usable after an error.
  JpegDecoder::Header head = decoder.decodeRgbx(bytes.data(), bytes.size(), JpegDecodeMode::Accurate, rgbx, "a.jpg");
  EXPECT_EQ(head.width, 64);
  const unsigned char png[] = {0x89, 'P', 'N', 'G'};
  EXPECT_FALSE(looksLikeJpeg(png, sizeof png));
}
