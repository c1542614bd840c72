// Packing flattened charts into one texture atlas: every chart is scaled to a
// common texel size, rotated to its minimal-area bounding rectangle (rotating
// calipers over its convex hull) and a few angles beyond, rasterised into the
// texels it needs (those it touches and its gutter), and placed by those
// texels, not its bounding rectangle (atlas_raster.h): bottom-left fill in a
// strip, in the orientation and quarter turn whose texels' centroid comes
// lowest, filling holes between earlier charts.
//
// Atlas coordinates are in texels: texel (i, j) covers [i, i+1] x [j, j+1]
// and is stored at index j * width + i.
#pragma once
#include <Eigen/Core>

#include <vector>

namespace dome::btf {

struct AtlasPackingOptions {
  double texelSize = 0;     // surface length per texel (mesh units); used when > 0
  int atlasResolution = 0;  // else: smallest texel size whose charts pack into this square
  // Gutter: the texels whose centre is within this many texels (in each
  // axis) of a chart belong to it (the texel surface fills the ones it does
  // not touch with copies of its texels) and to no other chart. A bilinear
  // lookup reads texels whose centres are less than one texel away, so 1 is
  // what level-0 lookups need to read only their chart's texels; 0 only
  // keeps charts from sharing texels.
  int gutter = 1;
  // Orientations tried per chart within a quarter turn (each in its four
  // quarter turns): the minimal rectangle's, then evenly spaced.
  int orientations = 8;
};

// The similarity that maps a chart's uv into the atlas:
// atlas = Q^quarterTurns (rotation(angle) * uv / texelSize) - origin + offset + (gutter, gutter),
// Q the counter-clockwise quarter turn (applied exactly, no trigonometry).
struct PackedChart {
  double angle = 0;                                  // radians
  int quarterTurns = 0;                              // 0..3
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  Eigen::Vector2i offset = Eigen::Vector2i::Zero();  // lower-left texel of the chart's mask
  Eigen::Vector2i size = Eigen::Vector2i::Zero();    // its mask's grid in texels, gutters included
};

struct AtlasLayout {
  int width = 0, height = 0;
  double texelSize = 0;
  int gutter = 0;
  std::vector<PackedChart> charts;
  double coveredFraction = 0;  // texels the charts touch (conservative) over the atlas
  double packedFraction = 0;   // texels of the charts' masks (gutters included) over the atlas
};

// Angle that rotates the points so that their axis-aligned bounding box has
// minimal area, the box then lying wider than tall.
double minimalAreaRectangleAngle(const std::vector<Eigen::Vector2d>& points);

// Packs charts given by their uv points (in mesh units) and triangles (over
// those points). With a texel size, the atlas is the bounding box of the
// best of 24 strip widths (any aspect); with a resolution, the square of
// that side, at the smallest texel size found by bisection whose charts pack
// into it. Throws InputError when neither is set, a resolution is too small,
// or the lists differ in length.
AtlasLayout packCharts(const std::vector<std::vector<Eigen::Vector2d>>& chartUvs,
                       const std::vector<std::vector<Eigen::Vector3i>>& chartTriangles,
                       const AtlasPackingOptions& options);

Eigen::Vector2d atlasFromChart(const AtlasLayout& layout, int chart, const Eigen::Vector2d& uv);

}  // namespace dome::btf
