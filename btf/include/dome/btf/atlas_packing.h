// Packing flattened charts into one texture atlas: every chart is scaled to a
// common texel size, rotated to its minimal-area bounding rectangle (rotating
// calipers over its convex hull) and placed by a bottom-left skyline packer,
// with a gutter of free texels around it.
//
// Atlas coordinates are in texels: texel (i, j) covers [i, i+1] x [j, j+1]
// and is stored at index j * width + i.
#pragma once
#include <Eigen/Core>

#include <vector>

namespace dome::btf {

struct AtlasPackingOptions {
  double texelSize = 0;     // surface length per texel (mesh units); used when > 0
  int atlasResolution = 0;  // else: largest texel size whose atlas fits this square
  int gutter = 2;           // free texels kept around every chart on each side
};

// The similarity that maps a chart's uv into the atlas:
// atlas = rotation(angle) * uv / texelSize - origin + offset + (gutter, gutter).
struct PackedChart {
  double angle = 0;                          // radians
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // min corner of the rotated, scaled chart
  Eigen::Vector2i offset = Eigen::Vector2i::Zero();  // lower-left texel of the chart's rectangle
  Eigen::Vector2i size = Eigen::Vector2i::Zero();    // rectangle in texels, gutters included
};

struct AtlasLayout {
  int width = 0, height = 0;
  double texelSize = 0;
  int gutter = 0;
  std::vector<PackedChart> charts;
  double rectangleUtilisation = 0;  // sum of rectangles (gutters included) over the atlas
};

// Angle that rotates the points so that their axis-aligned bounding box has
// minimal area, the box then lying wider than tall.
double minimalAreaRectangleAngle(const std::vector<Eigen::Vector2d>& points);

// Packs charts given by their uv points (in mesh units). Throws InputError
// when neither a texel size nor a resolution is set, or a resolution is too small.
AtlasLayout packCharts(const std::vector<std::vector<Eigen::Vector2d>>& chartUvs, const AtlasPackingOptions& options);

Eigen::Vector2d atlasFromChart(const AtlasLayout& layout, int chart, const Eigen::Vector2d& uv);

}  // namespace dome::btf
