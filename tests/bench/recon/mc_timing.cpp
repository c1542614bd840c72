// Times marching cubes (with and without refinement) on the carved benchmark
// blob and writes the occupancy, so compare_skimage.py can run scikit-image
// on the very same volume. Usage: dome_recon_mc_timing <resolution> <out.occ> [repeats]
#include "dome/recon/carve.h"
#include "dome/recon/marching_cubes.h"
#include "recon/bench_scene.h"

#include <chrono>
#include <ctime>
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
  // Best wall time of the repeats, and the process CPU time (all threads) of that run.
  auto best = [&](const SilhouetteViews* v, int steps, size_t& triangles, double& cpu) {
    double b = 1e30;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      std::clock_t c0 = std::clock();
      MarchingCubesOptions o;
      o.refineSteps = steps;
      triangles = marchingCubes(occ, v, {}, o).triangleCount();
      double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (wall < b) b = wall, cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    }
    return b;
  };
  size_t trianglesRefined = 0, trianglesPlain = 0;
  double cpuRefined = 0, cpuPlain = 0;
  double refined = best(&views, 10, trianglesRefined, cpuRefined), plain = best(nullptr, 0, trianglesPlain, cpuPlain);
  std::printf("{\"dims\": [%d, %d, %d], \"inside\": %zu, \"triangles\": %zu, \"refinedSeconds\": %.4f, "
              "\"refinedCpuSeconds\": %.4f, \"midpointSeconds\": %.4f, \"midpointCpuSeconds\": %.4f}\n",
              grid.dims.x(), grid.dims.y(), grid.dims.z(), occ.insideCount(), trianglesRefined, refined, cpuRefined,
              plain, cpuPlain);
  return 0;
}
