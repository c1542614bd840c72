#include "dome/eval/color_map.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dome::eval {
namespace {

TEST(Viridis, EndpointsAndClamping) {
  EXPECT_TRUE(viridis(0).isApprox(Eigen::Vector3f(0.2670f, 0.0049f, 0.3294f), 1e-6f));
  EXPECT_TRUE(viridis(1).isApprox(Eigen::Vector3f(0.9932f, 0.9062f, 0.1439f), 1e-6f));
  EXPECT_EQ(viridis(-3), viridis(0));
  EXPECT_EQ(viridis(7), viridis(1));
  EXPECT_EQ(viridis(std::nan("")), Eigen::Vector3f::Zero());
}

TEST(Viridis, LightnessIncreasesMonotonically) {
  // The point of viridis: its luminance rises with the value, so the map reads in grey.
  double previous = -1;
  for (int i = 0; i <= 256; ++i) {
    Eigen::Vector3f c = viridis(i / 256.0);
    double y = 0;
    const double weights[3] = {0.2126, 0.7152, 0.0722};
    for (int k = 0; k < 3; ++k) y += weights[k] * linearFromSrgb(c[k]);
    EXPECT_GT(y, previous) << "at " << i;
    previous = y;
  }
}

TEST(FalseColorImage, MapsRangeAndBlanksOutsideMask) {
  std::vector<float> values = {0.f, 0.5f, 1.f, 2.f};
  std::vector<uint8_t> mask = {1, 1, 1, 0};
  Image image = falseColorImage(values, 2, 2, 0.0, 1.0, mask);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(srgbFromLinear(image.at(0, 0)[k]), viridis(0)[k], 1e-5);
    EXPECT_NEAR(srgbFromLinear(image.at(1, 0)[k]), viridis(0.5)[k], 1e-5);
    EXPECT_NEAR(srgbFromLinear(image.at(0, 1)[k]), viridis(1)[k], 1e-5);
    EXPECT_EQ(image.at(1, 1)[k], 0.f);
  }
}

}  // namespace
}  // namespace dome::eval
