#include "dome/btf/atlas_packing.h"

#include "dome/btf/atlas_raster.h"
#include "dome/datasets/error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

namespace dome::btf {
namespace {

Eigen::Vector2d rotate(double angle, const Eigen::Vector2d& p) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * p.x() - s * p.y(), s * p.x() + c * p.y()};
}

// The counter-clockwise quarter turn Q applied k times (exact).
Eigen::Vector2d quarterTurn(int k, const Eigen::Vector2d& p) {
  switch (((k % 4) + 4) % 4) {
    case 1: return {-p.y(), p.x()};
    case 2: return {-p.x(), -p.y()};
    case 3: return {p.y(), -p.x()};
    default: return p;
  }
}

// Margin of the masks in texels: covers the rounding of uvs stored as floats
// in [0, 1] and multiplied back by atlases of up to ~10^4 texels.
constexpr double kMaskMargin = 2e-3;
constexpr int kStripWidths = 24;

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

namespace {

// A chart at one texel size in one orientation: rotated by `angle`, the
// texels it needs (those it touches and its gutter) in each of the four
// quarter turns.
struct Orientation {
  double angle = 0;
  Eigen::Vector2d corner = Eigen::Vector2d::Zero();  // rotated, scaled chart point at the mask's (0, 0)
  std::array<TexelMask, 4> grown;                    // gutter included, per quarter turn
  std::array<double, 4> centroidRow{};               // mean row of each turn's texels
};
using ChartMasks = std::vector<Orientation>;

struct Placement {
  int width = 0, height = 0;  // bounding box of the grown masks
  std::vector<Eigen::Vector2i> offset;
  std::vector<int> orientation, turns;
};

// Bottom-left-fill placement in a strip, lowest centre of gravity first:
// charts by decreasing area, each where the centroid of its texels comes
// lowest over all its orientations and quarter turns, each turn at its
// lowest fit (then the lower top, the leftmost, the first turn). Dropping a
// chart's centroid as far as it goes lets a blob settle into the notch
// between two below it, where the lowest bottom edge or top would leave it
// on their shoulders. Empty when a chart fits no orientation or passes maxHeight.
std::optional<Placement> packStrip(const std::vector<ChartMasks>& masks, const std::vector<int>& order, int width,
                                   int maxHeight) {
  StripOccupancy strip(width);
  Placement p;
  p.offset.assign(masks.size(), Eigen::Vector2i::Zero());
  p.orientation.assign(masks.size(), 0);
  p.turns.assign(masks.size(), 0);
  for (int c : order) {
    int bestO = -1, bestK = 0;
    Eigen::Vector2i bestAt(0, 0);
    std::array<double, 3> bestKey{};
    for (size_t o = 0; o < masks[size_t(c)].size(); ++o)
      for (int k = 0; k < 4; ++k) {
        const Orientation& orientation = masks[size_t(c)][o];
        const TexelMask& m = orientation.grown[size_t(k)];
        if (k > 0 && m.width == orientation.grown[size_t(k - 1)].width && m.set == orientation.grown[size_t(k - 1)].set)
          continue;  // same mask as the previous turn (symmetric chart)
        const Eigen::Vector2i at = strip.lowestFit(m);
        if (at.x() < 0) continue;
        const std::array<double, 3> key{at.y() + orientation.centroidRow[size_t(k)], double(at.y() + m.height), double(at.x())};
        if (bestO < 0 || key < bestKey) bestO = int(o), bestK = k, bestAt = at, bestKey = key;
      }
    if (bestO < 0) return std::nullopt;
    const TexelMask& m = masks[size_t(c)][size_t(bestO)].grown[size_t(bestK)];
    if (bestAt.y() + m.height > maxHeight) return std::nullopt;
    strip.occupy(m, bestAt);
    p.offset[size_t(c)] = bestAt;
    p.orientation[size_t(c)] = bestO;
    p.turns[size_t(c)] = bestK;
    p.width = std::max(p.width, bestAt.x() + m.width);
  }
  p.height = strip.height();
  return p;
}

}  // namespace

AtlasLayout packCharts(const std::vector<std::vector<Eigen::Vector2d>>& chartUvs,
                       const std::vector<std::vector<Eigen::Vector3i>>& chartTriangles, const AtlasPackingOptions& options) {
  if (!(options.texelSize > 0) && options.atlasResolution <= 0)
    throw InputError("atlas packing: set a texel size or an atlas resolution");
  if (options.gutter < 0) throw InputError("atlas packing: the gutter must not be negative");
  if (options.orientations < 1) throw InputError("atlas packing: at least one orientation per chart needed");
  if (chartTriangles.size() != chartUvs.size()) throw InputError("atlas packing: one triangle list per chart needed");
  const size_t n = chartUvs.size();
  const int g = options.gutter;
  // Orientations per chart: the minimal rectangle's angle and
  // options.orientations - 1 more evenly within the quarter turn, with the
  // chart's extent in each.
  struct Frame {
    double angle;
    Eigen::Vector2d lo, hi;
  };
  std::vector<std::vector<Frame>> frames(n);
  double area = 0;  // of the charts in uv, mesh units
  for (size_t c = 0; c < n; ++c) {
    const double base = minimalAreaRectangleAngle(chartUvs[c]);
    for (int o = 0; o < options.orientations; ++o) {
      Frame f{base + o * (M_PI / 2) / options.orientations, Eigen::Vector2d(1e300, 1e300), Eigen::Vector2d(-1e300, -1e300)};
      for (const Eigen::Vector2d& p : chartUvs[c]) {
        const Eigen::Vector2d q = rotate(f.angle, p);
        f.lo = f.lo.cwiseMin(q), f.hi = f.hi.cwiseMax(q);
      }
      if (chartUvs[c].empty()) f.lo = f.hi = Eigen::Vector2d::Zero();
      frames[c].push_back(f);
    }
    for (const Eigen::Vector3i& t : chartTriangles[c]) {
      const Eigen::Vector2d a = chartUvs[c][t[1]] - chartUvs[c][t[0]], b = chartUvs[c][t[2]] - chartUvs[c][t[0]];
      area += 0.5 * std::abs(a.x() * b.y() - a.y() * b.x());
    }
  }

  // The masks at a texel size: in each orientation the chart is centred in
  // the fewest texels that hold it with its margin strictly inside (a chart
  // edge on a texel border would touch the texel beyond), rasterised with
  // that margin for the rounding of the uvs the texel surface rasterises
  // again, grown by the gutter, turned.
  auto masksAt = [&](double texel) {
    std::vector<ChartMasks> masks(n, ChartMasks(size_t(options.orientations)));
    const long long jobs = (long long)(n * size_t(options.orientations));
#pragma omp parallel for schedule(dynamic)
    for (long long job = 0; job < jobs; ++job) {
      const size_t c = size_t(job) / size_t(options.orientations), o = size_t(job) % size_t(options.orientations);
      const Frame& f = frames[c][o];
      Orientation& out = masks[c][o];
      out.angle = f.angle;
      const Eigen::Vector2d extent = (f.hi - f.lo) / texel;
      const Eigen::Vector2i cells(int(std::floor(extent.x() + 4 * kMaskMargin)) + 1,
                                  int(std::floor(extent.y() + 4 * kMaskMargin)) + 1);
      out.corner = f.lo / texel - 0.5 * (cells.cast<double>() - extent);
      std::vector<Eigen::Vector2d> points;
      points.reserve(chartUvs[c].size());
      for (const Eigen::Vector2d& p : chartUvs[c]) points.push_back(rotate(f.angle, p) / texel - out.corner);
      for (Eigen::Vector2d& p : points) p += Eigen::Vector2d::Constant(g);
      const TexelMask grown = rasteriseTriangles(points, chartTriangles[c], cells.x() + 2 * g, cells.y() + 2 * g,
                                                 std::max(0.0, g - 0.5) + kMaskMargin);
      for (int k = 0; k < 4; ++k) {
        out.grown[size_t(k)] = rotateMask(grown, k);
        const TexelMask& m = out.grown[size_t(k)];
        double rows = 0;
        for (int j = 0; j < m.height; ++j)
          for (int i = 0; i < m.width; ++i) rows += m.at(i, j) ? j : 0;
        out.centroidRow[size_t(k)] = rows / double(std::max<size_t>(1, m.count()));
      }
    }
    return masks;
  };
  auto orderOf = [&](const std::vector<ChartMasks>& masks) {
    std::vector<size_t> area(n);
    for (size_t c = 0; c < n; ++c) area[c] = masks[c][0].grown[0].count();
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area[size_t(a)] > area[size_t(b)]; });
    return order;
  };
  auto layoutFrom = [&](double texel, const std::vector<ChartMasks>& masks, const Placement& placement, int width,
                        int height) {
    AtlasLayout layout;
    layout.width = width, layout.height = height;
    layout.texelSize = texel;
    layout.gutter = g;
    size_t packed = 0, covered = 0;
    for (size_t c = 0; c < n; ++c) {
      const Orientation& o = masks[c][size_t(placement.orientation[c])];
      PackedChart pc;
      pc.angle = o.angle;
      pc.quarterTurns = placement.turns[c];
      // Quarter turns of the grown mask's frame, p -> (height - p.y, p.x)
      // each: atlas = Q^k (p_own + (g, g)) + shift + offset, with p_own =
      // rotate(angle) uv / texel - corner.
      Eigen::Vector2d shift = Eigen::Vector2d::Zero();
      for (int k = 0; k < pc.quarterTurns; ++k) shift = Eigen::Vector2d(o.grown[size_t(k)].height - shift.y(), shift.x());
      const Eigen::Vector2d gg = Eigen::Vector2d::Constant(g);
      pc.origin = quarterTurn(pc.quarterTurns, o.corner - gg) - shift + gg;
      pc.offset = placement.offset[c];
      pc.size = Eigen::Vector2i(o.grown[size_t(pc.quarterTurns)].width, o.grown[size_t(pc.quarterTurns)].height);
      layout.charts.push_back(pc);
      packed += o.grown[0].count();
      // The chart's own texels, for the report.
      std::vector<Eigen::Vector2d> points;
      for (const Eigen::Vector2d& p : chartUvs[c]) points.push_back(rotate(o.angle, p) / texel - o.corner);
      covered += rasteriseTriangles(points, chartTriangles[c], o.grown[0].width - 2 * g, o.grown[0].height - 2 * g,
                                    kMaskMargin).count();
    }
    const double texels = double(width) * double(height);
    layout.packedFraction = double(packed) / texels;
    layout.coveredFraction = double(covered) / texels;
    return layout;
  };

  if (options.texelSize > 0) {
    const double texel = options.texelSize;
    const std::vector<ChartMasks> masks = masksAt(texel);
    int minWidth = 1;
    double grownArea = 0;
    for (const ChartMasks& m : masks) {
      int narrowest = std::numeric_limits<int>::max();
      for (const Orientation& o : m) narrowest = std::min({narrowest, o.grown[0].width, o.grown[0].height});
      minWidth = std::max(minWidth, narrowest);
      grownArea += double(m[0].grown[0].count());
    }
    // Strip widths from 0.8 to 1.5 times the square one; the smallest
    // bounding box wins (a slight preference for squarer atlases breaks
    // near ties). The top row of charts is ragged whatever the width, and
    // which width leaves it flattest is found only by trying.
    const std::vector<int> order = orderOf(masks);
    std::optional<Placement> best;
    double bestCost = std::numeric_limits<double>::infinity();
    for (int step = 0; step < kStripWidths; ++step) {
      const double factor = 0.8 + 0.7 * step / kStripWidths;
      const int width = std::max(minWidth, int(std::ceil(factor * std::sqrt(grownArea))));
      std::optional<Placement> p = packStrip(masks, order, width, std::numeric_limits<int>::max());
      if (!p) continue;
      const int w = std::max(1, p->width), h = std::max(1, p->height);
      const double cost = double(w) * double(h) * (1 + 1e-3 * std::abs(w - h) / std::max(w, h));
      if (cost < bestCost) bestCost = cost, best = std::move(p);
    }
    return layoutFrom(texel, masks, *best, std::max(1, best->width), std::max(1, best->height));
  }

  // A square atlas of the given resolution: bisection on the texel size for
  // the smallest that packs, from one too small (the charts' own area fills
  // the atlas) upward, to a relative 1e-3.
  const int res = options.atlasResolution;
  auto packAt = [&](double texel) {
    const std::vector<ChartMasks> masks = masksAt(texel);
    return packStrip(masks, orderOf(masks), res, res);
  };
  double low = std::sqrt(std::max(area, 1e-300)) / res, high = low;
  for (int i = 0; i < 60 && !packAt(high); ++i) high *= 2;
  if (!packAt(high))
    throw InputError("atlas packing: " + std::to_string(n) + " charts with gutter " + std::to_string(g) +
                     " do not fit a " + std::to_string(res) + " atlas");
  while (high > low * (1 + 1e-3)) {
    const double mid = std::sqrt(low * high);
    (packAt(mid) ? high : low) = mid;
  }
  const std::vector<ChartMasks> masks = masksAt(high);
  return layoutFrom(high, masks, *packStrip(masks, orderOf(masks), res, res), res, res);
}

Eigen::Vector2d atlasFromChart(const AtlasLayout& layout, int chart, const Eigen::Vector2d& uv) {
  const PackedChart& pc = layout.charts[chart];
  return quarterTurn(pc.quarterTurns, rotate(pc.angle, uv) / layout.texelSize) - pc.origin +
         pc.offset.cast<double>() + Eigen::Vector2d::Constant(layout.gutter);
}

}  // namespace dome::btf
