// Parameterisation of the glmark2 bunny scaled to 0.1 m (largest extent) at
// 0.5 mm texels: segmentation, LSCM + ARAP, packing and texel surface, with
// the atlas and distortion figures as counters.
//
// DOME_PARAM_BENCH_MESH=hull.ply parameterises that mesh instead (metres,
// not rescaled), at DOME_PARAM_BENCH_TEXEL_MM millimetres, or at the texel
// size of the rig of the capture DOME_PARAM_BENCH_CAPTURE (texelSizeFromRig),
// or into a DOME_PARAM_BENCH_ATLAS square.
#include "dome/btf/parameterisation.h"
#include "dome/btf/texel_footprint.h"
#include "dome/datasets/capture.h"
#include "dome/datasets/shapes.h"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>

namespace {

dome::TriangleMesh bunny() {
  if (const char* other = std::getenv("DOME_PARAM_BENCH_MESH")) return dome::readMesh(other);
  dome::TriangleMesh m = dome::readMesh(DOME_TEST_BUNNY);
  const Eigen::AlignedBox3f box = dome::boundingBox(m);
  const float scale = 0.1f / box.sizes().maxCoeff();
  for (Eigen::Vector3f& p : m.positions) p = (p - box.center()) * scale;
  m.normals.clear();
  return m;
}

void BM_ParameteriseBunny(benchmark::State& state) {
  const dome::TriangleMesh mesh = bunny();
  dome::btf::ParameterisationOptions options;
  options.packing.texelSize = 0.0005;
  if (const char* mm = std::getenv("DOME_PARAM_BENCH_TEXEL_MM")) options.packing.texelSize = std::atof(mm) * 1e-3;
  if (const char* capture = std::getenv("DOME_PARAM_BENCH_CAPTURE"))
    options.packing.texelSize = dome::btf::texelSizeFromRig(mesh, dome::readCapture(capture, {false}).rig);
  if (const char* atlas = std::getenv("DOME_PARAM_BENCH_ATLAS")) options.packing.texelSize = 0, options.packing.atlasResolution = std::atoi(atlas);
  // Argument: the normal cone of the charts in degrees (75 is the default).
  options.segmentation.maxNormalAngleDeg = double(state.range(0));
  dome::btf::ParameterisationReport report;
  for (auto _ : state) {
    const dome::btf::AtlasParameterisation atlas = dome::btf::parameterise(mesh, options);
    report = atlas.report;
    benchmark::DoNotOptimize(atlas.texels.px.data());
  }
  state.counters["faces"] = report.faces;
  state.counters["charts"] = report.charts;
  state.counters["width"] = report.width;
  state.counters["height"] = report.height;
  state.counters["texel_mm"] = report.texelSize * 1e3;
  state.counters["used"] = report.usedFraction;
  state.counters["gutter"] = report.gutterFraction;
  state.counters["interior"] = report.utilisation;
  state.counters["seconds"] = report.seconds;
  state.counters["area_mean"] = report.overall.areaMean;
  state.counters["area_min"] = report.overall.areaMin;
  state.counters["area_max"] = report.overall.areaMax;
  state.counters["area_sym_mean"] = report.overall.areaSymmetricMean;
  state.counters["angle_mean"] = report.overall.angleMean;
  state.counters["angle_max"] = report.overall.angleMax;
  state.counters["flipped"] = report.overall.flipped;
  state.counters["invalid_charts"] = report.invalidCharts;
  int arap = 0;
  for (const auto& c : report.perChart) arap += c.arap;
  state.counters["arap_charts"] = arap;
  // DOME_PARAM_BENCH_JSON=file writes the full report (for PARAMETERISATION.md).
  if (const char* path = std::getenv("DOME_PARAM_BENCH_JSON"); path && state.range(0) == 75) std::ofstream(path) << dome::btf::reportToJson(report).dump(1);
}
BENCHMARK(BM_ParameteriseBunny)->Arg(75)->Arg(55)->Unit(benchmark::kMillisecond)->Iterations(3);

// Scaling to a large, uniform mesh: an icosphere of radius 5 cm with
// 20 * 4^k faces (k = 7: 327,680 faces), 0.5 mm texels.
void BM_ParameteriseIcosphere(benchmark::State& state) {
  dome::TriangleMesh mesh = dome::makeIcosphere(0.05, int(state.range(0)));
  mesh.normals.clear();
  dome::btf::ParameterisationOptions options;
  options.packing.texelSize = 0.0005;
  dome::btf::ParameterisationReport report;
  for (auto _ : state) report = dome::btf::parameterise(mesh, options).report;
  state.counters["faces"] = report.faces;
  state.counters["charts"] = report.charts;
  state.counters["used"] = report.usedFraction;
  state.counters["gutter"] = report.gutterFraction;
  state.counters["area_sym_mean"] = report.overall.areaSymmetricMean;
  state.counters["angle_mean"] = report.overall.angleMean;
  state.counters["flipped"] = report.overall.flipped;
}
BENCHMARK(BM_ParameteriseIcosphere)->Arg(5)->Arg(7)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
