#include "dome/btf/atlas_packing.h"

#include "dome/datasets/error.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>

namespace dome::btf {
namespace {

Eigen::Vector2d rotate(double angle, const Eigen::Vector2d& p) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * p.x() - s * p.y(), s * p.x() + c * p.y()};
}

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain, counter-clockwise, collinear points dropped.
std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
  if (p.size() < 3) return p;
  std::vector<Eigen::Vector2d> hull(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], p[i - 1]) <= 0) --k;
    hull[k++] = p[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

struct Placement {
  int width = 0, height = 0;
  std::vector<Eigen::Vector2i> offset;
};

// Bottom-left skyline packing into a strip of the given width: each
// rectangle (tallest first) goes where its bottom is lowest, leftmost on ties.
Placement skylinePack(const std::vector<Eigen::Vector2i>& sizes, int width) {
  Placement out;
  out.width = width;
  out.offset.assign(sizes.size(), Eigen::Vector2i::Zero());
  std::vector<int> order(sizes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return sizes[a].y() != sizes[b].y() ? sizes[a].y() > sizes[b].y() : sizes[a].x() > sizes[b].x();
  });
  std::vector<int> skyline(width, 0);
  for (int r : order) {
    const int w = sizes[r].x();
    int bestX = 0, bestY = std::numeric_limits<int>::max();
    std::deque<int> window;  // indices of decreasing heights: sliding-window maximum
    for (int x = 0; x < width; ++x) {
      while (!window.empty() && skyline[window.back()] <= skyline[x]) window.pop_back();
      window.push_back(x);
      if (window.front() <= x - w) window.pop_front();
      if (x >= w - 1 && skyline[window.front()] < bestY) bestY = skyline[window.front()], bestX = x - w + 1;
    }
    out.offset[r] = {bestX, bestY};
    for (int x = bestX; x < bestX + w; ++x) skyline[x] = bestY + sizes[r].y();
    out.height = std::max(out.height, bestY + sizes[r].y());
  }
  return out;
}

}  // namespace

double minimalAreaRectangleAngle(const std::vector<Eigen::Vector2d>& points) {
  const std::vector<Eigen::Vector2d> hull = convexHull(points);
  if (hull.size() < 3) {
    if (hull.size() == 2) return -std::atan2(hull[1].y() - hull[0].y(), hull[1].x() - hull[0].x());
    return 0;
  }
  // The minimal rectangle has a side along a hull edge (Freeman & Shapira 1975).
  double bestAngle = 0, bestArea = std::numeric_limits<double>::infinity();
  Eigen::Vector2d bestExtent(0, 0);
  for (size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d e = hull[(i + 1) % hull.size()] - hull[i];
    const double angle = -std::atan2(e.y(), e.x());
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const Eigen::Vector2d& p : hull) {
      const Eigen::Vector2d q = rotate(angle, p);
      lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    }
    const double area = (hi - lo).prod();
    if (area < bestArea * (1 - 1e-12)) bestArea = area, bestAngle = angle, bestExtent = hi - lo;
  }
  if (bestExtent.y() > bestExtent.x()) bestAngle += M_PI / 2;
  return bestAngle;
}

AtlasLayout packCharts(const std::vector<std::vector<Eigen::Vector2d>>& chartUvs, const AtlasPackingOptions& options) {
  if (!(options.texelSize > 0) && options.atlasResolution <= 0)
    throw InputError("atlas packing: set a texel size or an atlas resolution");
  if (options.gutter < 0) throw InputError("atlas packing: the gutter must not be negative");
  const size_t n = chartUvs.size();
  std::vector<double> angle(n);
  std::vector<Eigen::Vector2d> lo(n), hi(n);
  double area = 0;  // of the bounding rectangles, in mesh units
  for (size_t c = 0; c < n; ++c) {
    angle[c] = minimalAreaRectangleAngle(chartUvs[c]);
    lo[c] = Eigen::Vector2d(1e300, 1e300), hi[c] = -lo[c];
    for (const Eigen::Vector2d& p : chartUvs[c]) {
      const Eigen::Vector2d q = rotate(angle[c], p);
      lo[c] = lo[c].cwiseMin(q), hi[c] = hi[c].cwiseMax(q);
    }
    if (chartUvs[c].empty()) lo[c] = hi[c] = Eigen::Vector2d::Zero();
    area += (hi[c] - lo[c]).prod();
  }
  // Rectangle of a chart: floor(extent) + 1 texels hold it wherever it
  // starts inside its first texel; the gutter is added on both sides.
  auto sizesAt = [&](double texel) {
    std::vector<Eigen::Vector2i> sizes(n);
    for (size_t c = 0; c < n; ++c) {
      const Eigen::Vector2d extent = (hi[c] - lo[c]) / texel;
      sizes[c] = Eigen::Vector2i(int(std::floor(extent.x())) + 1, int(std::floor(extent.y())) + 1) +
                 Eigen::Vector2i::Constant(2 * options.gutter);
    }
    return sizes;
  };
  auto layoutFrom = [&](double texel, const std::vector<Eigen::Vector2i>& sizes, const Placement& placement) {
    AtlasLayout layout;
    layout.width = placement.width;
    layout.height = std::max(1, placement.height);
    layout.texelSize = texel;
    layout.gutter = options.gutter;
    double used = 0;
    for (size_t c = 0; c < n; ++c) {
      PackedChart pc;
      pc.angle = angle[c];
      pc.origin = lo[c] / texel;
      pc.offset = placement.offset[c];
      pc.size = sizes[c];
      layout.charts.push_back(pc);
      used += double(sizes[c].x()) * sizes[c].y();
    }
    layout.rectangleUtilisation = used / (double(layout.width) * layout.height);
    return layout;
  };

  if (options.texelSize > 0) {
    const double texel = options.texelSize;
    const std::vector<Eigen::Vector2i> sizes = sizesAt(texel);
    int maxWidth = 1;
    double rectArea = 0;
    for (const Eigen::Vector2i& s : sizes) maxWidth = std::max(maxWidth, s.x()), rectArea += double(s.x()) * s.y();
    // A few strip widths around the square one; the smallest atlas wins.
    Placement best;
    double bestArea = std::numeric_limits<double>::infinity();
    for (double factor : {0.9, 1.0, 1.1, 1.25, 1.5}) {
      const int width = std::max(maxWidth, int(std::ceil(factor * std::sqrt(rectArea))));
      Placement p = skylinePack(sizes, width);
      const double a = double(width) * std::max(1, p.height) * (1 + 1e-3 * std::abs(width - p.height) / width);
      if (a < bestArea) bestArea = a, best = std::move(p);
    }
    return layoutFrom(texel, sizes, best);
  }

  // Square atlas of the given resolution: bisection on the texel size, from
  // one that cannot fit (the charts' area alone fills the atlas) upward.
  const int res = options.atlasResolution;
  auto fits = [&](double texel, Placement* out) {
    const std::vector<Eigen::Vector2i> sizes = sizesAt(texel);
    for (const Eigen::Vector2i& s : sizes)
      if (s.x() > res || s.y() > res) return false;
    Placement p = skylinePack(sizes, res);
    if (p.height > res) return false;
    if (out) *out = std::move(p);
    return true;
  };
  double low = std::sqrt(std::max(area, 1e-300)) / res, high = low;
  for (int i = 0; i < 60 && !fits(high, nullptr); ++i) high *= 2;
  if (!fits(high, nullptr))
    throw InputError("atlas packing: " + std::to_string(n) + " charts with gutter " + std::to_string(options.gutter) +
                     " do not fit a " + std::to_string(res) + " atlas");
  for (int i = 0; i < 40; ++i) {
    const double mid = std::sqrt(low * high);
    (fits(mid, nullptr) ? high : low) = mid;
  }
  Placement placement;
  fits(high, &placement);
  placement.width = res;
  placement.height = res;
  return layoutFrom(high, sizesAt(high), placement);
}

Eigen::Vector2d atlasFromChart(const AtlasLayout& layout, int chart, const Eigen::Vector2d& uv) {
  const PackedChart& pc = layout.charts[chart];
  return rotate(pc.angle, uv) / layout.texelSize - pc.origin + pc.offset.cast<double>() +
         Eigen::Vector2d::Constant(layout.gutter);
}

}  // namespace dome::btf
