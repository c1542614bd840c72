#include "dome/acquire/half_exr.h"
#include "dome/datasets/image.h"

#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

namespace OIIO = OIIO_NAMESPACE;
using namespace dome;
using namespace dome::acquire;

TEST(HalfExr, OpenExrReadsTheHalvesBack) {
  test::TempDir dir;
  // Several widths and values across the half range: zero, negative zero,
  // subnormal, the largest.
  for (int w : {1, 6, 37}) {
    const int h = 5;
    const float special[] = {0.f, -0.f, 6e-8f, 65504.f, -3.25f, 1.f / 3.f, 1e-3f};
    auto valueAt = [&](int x, int y, int c) { return special[size_t(x * 3 + y * 5 + c) % 7] * float(1 + c); };
    auto path = dir / ("sub/t" + std::to_string(w) + ".exr");
    HalfExrWriter exr;
    exr.open(path, w, h, 2);  // bands of 2 rows: a partial band at the end
    for (int y = 0; y < h; ++y) {
      for (int c = 0; c < 3; ++c) {
        uint16_t* row = exr.row(y, c);
        for (int x = 0; x < w; ++x) row[x] = Imath::half(valueAt(x, y, c)).bits();
      }
      exr.finishRow(y);
    }
    EXPECT_FALSE(std::filesystem::exists(path));  // under its temporary name until committed
    exr.commit();

    auto input = OIIO::ImageInput::open(path.string());
    ASSERT_TRUE(input) << OIIO::geterror();
    const OIIO::ImageSpec& spec = input->spec();
    EXPECT_EQ(spec.width, w);
    EXPECT_EQ(spec.height, h);
    ASSERT_EQ(spec.nchannels, 3);
    EXPECT_EQ(spec.format, OIIO::TypeDesc::HALF);
    EXPECT_EQ(spec.get_string_attribute("compression"), "none");
    std::vector<uint16_t> halves(size_t(w) * h * 3);
    // OpenImageIO orders the channels R, G, B; the file stores B, G, R.
    ASSERT_TRUE(input->read_image(0, 0, 0, 3, OIIO::TypeDesc::HALF, halves.data())) << input->geterror();
    EXPECT_EQ(spec.channelnames, (std::vector<std::string>{"R", "G", "B"}));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c)
          EXPECT_EQ(halves[(size_t(y) * w + x) * 3 + c], Imath::half(valueAt(x, y, c)).bits()) << x << " " << y << " " << c;
    // The datasets library's reader (used by the later stages) agrees.
    Image read = readImage(path);
    EXPECT_EQ(read.at(w - 1, h - 1)[2], float(Imath::half(valueAt(w - 1, h - 1, 2))));
  }
}

TEST(HalfExr, UnfinishedOrFailedFilesLeaveNothing) {
  test::TempDir dir;
  {
    HalfExrWriter exr;
    exr.open(dir / "a.exr", 4, 4);
    exr.row(0, 0)[0] = 0;
    exr.finishRow(0);
    EXPECT_THROW(exr.finishRow(2), std::logic_error);  // out of order
    EXPECT_THROW(exr.commit(), std::logic_error);      // rows missing
  }  // destroyed unfinished: its temporary file goes
  std::filesystem::create_directories(dir / "blocked.exr");  // a folder where the file should go
  HalfExrWriter exr;
  exr.open(dir / "blocked.exr", 4, 1);
  exr.finishRow(0);
  EXPECT_THROW(exr.commit(), std::runtime_error);
  int left = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) left += entry.path().filename() != "blocked.exr";
  EXPECT_EQ(left, 0);
}
