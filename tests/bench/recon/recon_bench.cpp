// Reconstruction benchmarks: hierarchical vs per-voxel CPU carving, the GL
// carver, and marching cubes with refinement. Compare figures within one run.
#include "dome/recon/carve.h"
#include "dome/recon/carve_gl.h"
#include "dome/recon/marching_cubes.h"
#include "recon/bench_scene.h"

#include <benchmark/benchmark.h>

#include <memory>

namespace {

using namespace dome;
using namespace dome::recon;

const bench::BenchScene& scene() {
  static const bench::BenchScene s = bench::makeBenchScene();
  return s;
}
const SilhouetteViews& views() {
  static const SilhouetteViews v(scene().rig.cameras, scene().masks);
  return v;
}
VoxelGrid grid(int resolution) {
  static const Eigen::AlignedBox3d box = hullBounds(views());
  return gridForBox(box, resolution);
}

// Mask pyramids included: the views are rebuilt in every iteration.
void BM_CarveHierarchical(benchmark::State& state) {
  VoxelGrid g = grid(int(state.range(0)));
  size_t inside = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<Camera> cameras = scene().rig.cameras;
    std::vector<Mask> masks = scene().masks;
    state.ResumeTiming();
    SilhouetteViews v(std::move(cameras), std::move(masks));
    Occupancy occ = carveHierarchical(v, g);
    inside = occ.insideCount();
    state.PauseTiming();
    { SilhouetteViews drop = std::move(v); }  // freeing the masks (118 MB) is not carving
    state.ResumeTiming();
  }
  state.counters["voxels"] = double(g.count());
  state.counters["inside"] = double(inside);
}
BENCHMARK(BM_CarveHierarchical)->Arg(128)->Arg(256)->Arg(512)->MinTime(2.0)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CarvePerVoxel(benchmark::State& state) {
  VoxelGrid g = grid(int(state.range(0)));
  const SilhouetteViews& v = views();
  for (auto _ : state) benchmark::DoNotOptimize(carvePerVoxel(v, g).inside.data());
}
BENCHMARK(BM_CarvePerVoxel)->Arg(256)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CarveGl(benchmark::State& state) {
  // One carver per platform (arg 3: 0 auto, 1 the EGL device platform forced).
  static std::unique_ptr<GlCarver> carvers[2];
  std::unique_ptr<GlCarver>& gl = carvers[state.range(3) != 0];
  try {
    if (!gl) gl = std::make_unique<GlCarver>(state.range(3) ? GlPlatform::Device : GlPlatform::Auto);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  VoxelGrid g = grid(int(state.range(0)));
  GlCarveOptions o{state.range(1) ? GlPrecision::Double : GlPrecision::Float};
  CarveOptions c{state.range(2) != 0, 0};
  for (auto _ : state) benchmark::DoNotOptimize(gl->carve(views(), g, c, o).inside.data());
  state.SetLabel(gl->description() + (state.range(1) ? " fp64" : " fp32") + (c.conservative ? " conservative" : ""));
}
// Args: resolution, fp64, conservative, device platform forced.
BENCHMARK(BM_CarveGl)
    ->Args({128, 1, 0, 0})
    ->Args({128, 1, 0, 1})
    ->Args({256, 1, 0, 0})
    ->Args({256, 0, 0, 0})
    ->Args({128, 1, 1, 0})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_MarchingCubesRefined(benchmark::State& state) {
  VoxelGrid g = grid(int(state.range(0)));
  static Occupancy occ;
  if (occ.grid.dims != g.dims) occ = carveHierarchical(views(), g);
  size_t triangles = 0;
  for (auto _ : state) triangles = marchingCubes(occ, &views()).triangleCount();
  state.counters["triangles"] = double(triangles);
}
BENCHMARK(BM_MarchingCubesRefined)->Arg(256)->Arg(512)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
