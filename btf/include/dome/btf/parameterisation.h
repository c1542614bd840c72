// Texture-atlas parameterisation of a mesh for BTF measurement: charts
// (chart_segmentation.h), flattened by LSCM + ARAP (chart_flattening.h),
// split further while a chart flips, overlaps itself or exceeds the
// distortion bounds, packed into one atlas (atlas_packing.h), and sampled per
// texel (texel_surface.h). Lengths are in mesh units (metres for the dome).
#pragma once
#include "dome/btf/atlas_packing.h"
#include "dome/btf/chart_flattening.h"
#include "dome/btf/chart_segmentation.h"
#include "dome/btf/map_distortion.h"
#include "dome/btf/texel_surface.h"
#include "dome/datasets/mesh.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <vector>

namespace dome::btf {

struct ParameterisationOptions {
  ChartSegmentationOptions segmentation;
  ChartFlatteningOptions flattening;
  AtlasPackingOptions packing;           // texelSize (e.g. 0.0005 for 0.5 mm) or atlasResolution
  double maxChartAngleDistortion = 1.2;  // a chart whose mean sigma1/sigma2 exceeds this is split
  double maxChartAreaDistortion = 1.5;   // ... or whose mean max(a, 1/a) (own scale) does
  int maxSplitRounds = 12;
};

struct ChartReport {
  int faces = 0;
  bool arap = false;          // ARAP refinement kept (else the LSCM map)
  DistortionStats distortion; // normalised by the atlas's global scale
};

struct ParameterisationReport {
  int charts = 0, faces = 0;
  int width = 0, height = 0;
  double texelSize = 0;
  int gutter = 0;
  double utilisation = 0;     // Interior texels over all texels
  double usedFraction = 0;    // Interior and Edge texels (those that carry surface samples) over all texels
  double gutterFraction = 0;  // Gutter texels over all texels
  double filledFraction = 0;  // Interior, Edge and Gutter texels over all texels
  double packedFraction = 0;  // the packer's chart masks (gutters included) over all texels
  int splitRounds = 0;
  int invalidCharts = 0;            // charts left with flips or overlaps (0 unless a lone triangle degenerates)
  DistortionStats overall;          // over the whole atlas map
  std::vector<ChartReport> perChart;
  double seconds = 0;  // wall time of parameterise()
};

struct AtlasParameterisation {
  // The mesh with vertices split along chart seams, one uv per vertex in
  // [0, 1]^2 (atlas / (width, height)), normals of the input mesh; its
  // triangles are those of the input, in the same order.
  TriangleMesh uvMesh;
  std::vector<int> inputVertex;   // input vertex of each uvMesh vertex
  std::vector<int> chartOfFace;   // per triangle
  AtlasLayout layout;
  TexelSurface texels;
  ParameterisationReport report;
};

// Throws InputError on an empty mesh or packing options that cannot be met.
AtlasParameterisation parameterise(const TriangleMesh& mesh, const ParameterisationOptions& options);

nlohmann::json distortionToJson(const DistortionStats& d);
// Overall figures and one entry per chart.
nlohmann::json reportToJson(const ParameterisationReport& report);

// The uv mesh as binary PLY (x y z nx ny nz s t), written atomically.
void writeUvMesh(const std::filesystem::path& path, const AtlasParameterisation& atlas);

}  // namespace dome::btf
