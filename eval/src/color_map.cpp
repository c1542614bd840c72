#include "dome/eval/color_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace dome::eval {
namespace {

// viridis at t = k / 16, k = 0..16 (values of matplotlib 3.6's colour table).
constexpr std::array<std::array<float, 3>, 17> kViridis = {{
    {0.2670f, 0.0049f, 0.3294f}, {0.2823f, 0.0950f, 0.4173f}, {0.2788f, 0.1755f, 0.4834f},
    {0.2590f, 0.2515f, 0.5247f}, {0.2297f, 0.3224f, 0.5457f}, {0.1994f, 0.3876f, 0.5546f},
    {0.1727f, 0.4488f, 0.5579f}, {0.1490f, 0.5081f, 0.5573f}, {0.1276f, 0.5669f, 0.5506f},
    {0.1206f, 0.6258f, 0.5335f}, {0.1579f, 0.6838f, 0.5017f}, {0.2461f, 0.7389f, 0.4520f},
    {0.3692f, 0.7889f, 0.3829f}, {0.5160f, 0.8312f, 0.2943f}, {0.6785f, 0.8637f, 0.1895f},
    {0.8456f, 0.8873f, 0.0997f}, {0.9932f, 0.9062f, 0.1439f},
}};

}  // namespace

Eigen::Vector3f viridis(double t) {
  if (std::isnan(t)) return Eigen::Vector3f::Zero();
  const double x = std::clamp(t, 0.0, 1.0) * double(kViridis.size() - 1);
  const size_t i = std::min(size_t(x), kViridis.size() - 2);
  const float f = float(x - double(i));
  Eigen::Vector3f a(kViridis[i][0], kViridis[i][1], kViridis[i][2]);
  Eigen::Vector3f b(kViridis[i + 1][0], kViridis[i + 1][1], kViridis[i + 1][2]);
  return (1 - f) * a + f * b;
}

Image falseColorImage(const std::vector<float>& values, int width, int height, double lo, double hi,
                      const std::vector<uint8_t>& mask) {
  if (values.size() != size_t(width) * size_t(height)) throw std::invalid_argument("falseColorImage: size mismatch");
  const double range = hi > lo ? hi - lo : 1.0;
  Image image(width, height, 0.f);
  for (size_t i = 0; i < values.size(); ++i) {
    if ((!mask.empty() && !mask[i]) || std::isnan(values[i])) continue;
    Eigen::Vector3f c = viridis((double(values[i]) - lo) / range);
    // The PNG writer applies the sRGB curve; undo it so the file holds the map's sRGB values.
    for (int k = 0; k < 3; ++k) image.pixels[3 * i + size_t(k)] = linearFromSrgb(c[k]);
  }
  return image;
}

}  // namespace dome::eval
