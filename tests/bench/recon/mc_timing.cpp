// Times marching cubes (with and without refinement) on the carved benchmark
// blob and writes the occupancy, so compare_skimage.py can run scikit-image
// on the very same volume. Usage: dome_recon_mc_timing <resolution> <out.occ> [repeats]
#include "dome/recon/carve.h"
#include "dome/recon/marching_cubes.h"
#include "recon/bench_scene.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  using namespace dome::recon;
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s <resolution> <out.occ> [repeats]\n", argv[0]);
    return 2;
  }
  const int resolution = std::atoi(argv[1]), repeats = argc > 3 ? std::atoi(argv[3]) : 3;
  dome::bench::BenchScene scene = dome::bench::makeBenchScene();
  SilhouetteViews views(scene.rig.cameras, std::move(scene.masks));
  VoxelGrid grid = gridForBox(hullBounds(views), resolution);
  Occupancy occ = carveHierarchical(views, grid);
  writeOccupancy(argv[2], occ);
  auto best = [&](const SilhouetteViews* v, int steps, size_t& triangles) {
    double b = 1e30;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      MarchingCubesOptions o;
      o.refineSteps = steps;
      triangles = marchingCubes(occ, v, {}, o).triangleCount();
      b = std::min(b, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return b;
  };
  size_t trianglesRefined = 0, trianglesPlain = 0;
  double refined = best(&views, 10, trianglesRefined), plain = best(nullptr, 0, trianglesPlain);
  std::printf("{\"dims\": [%d, %d, %d], \"inside\": %zu, \"triangles\": %zu, \"refinedSeconds\": %.4f, "
              "\"midpointSeconds\": %.4f}\n",
              grid.dims.x(), grid.dims.y(), grid.dims.z(), occ.insideCount(), trianglesRefined, refined, plain);
  return 0;
}
