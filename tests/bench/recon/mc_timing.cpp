// Times marching cubes (with and without refinement) on the carved benchmark
// blob and writes the occupancy, so compare_skimage.py can run scikit-image
// on the very same volume. Usage: dome_recon_mc_timing <resolution> <out.occ> [repeats] [--reuse]
// (--reuse: do not write <out.occ>; for profiling). The occupancy is carved
// with the carver's side output (its view sets, whose cost is part of
// dome_recon_carve_timing's figures); the refined mesh is timed with them
// ("refinedSeconds", what `dome-recon hull` does) and without them (the
// mesher classifies the views itself, as `dome-recon mesh` on an .occ file
// does: "refinedDeriveSeconds"). Both must give the same mesh (hashes).
#include "dome/recon/carve.h"
#include "dome/recon/marching_cubes.h"
#include "recon/bench_scene.h"

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>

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
  const bool reuse = argc > 4 && std::string(argv[4]) == "--reuse";
  CarveViewSets viewSets;
  Occupancy occ = carveHierarchical(views, grid, {}, nullptr, nullptr, &viewSets);
  if (!reuse) writeOccupancy(argv[2], occ);
  // Best wall time of the repeats, and the least process CPU time (all threads).
  MarchingCubesStats phases;
  // FNV-1a over the refined mesh's positions, normals and triangles: equal
  // across thread counts and versions when the output is bit-identical.
  uint64_t refinedHash = 1469598103934665603ull;
  auto hashBytes = [&](const void* data, size_t bytes) {
    for (size_t n = 0; n < bytes; ++n) refinedHash = (refinedHash ^ static_cast<const uint8_t*>(data)[n]) * 1099511628211ull;
  };
  const CarveViewSets* sets = nullptr;
  auto best = [&](const SilhouetteViews* v, int steps, size_t& triangles, double& cpu) {
    double b = 1e30;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      std::clock_t c0 = std::clock();
      MarchingCubesOptions o;
      o.refineSteps = steps;
      MarchingCubesStats stats;
      dome::TriangleMesh mesh = marchingCubes(occ, v, {}, o, &stats, nullptr, sets);
      triangles = mesh.triangleCount();
      if (v && r == 0) {
        hashBytes(mesh.positions.data(), mesh.positions.size() * sizeof(mesh.positions[0]));
        hashBytes(mesh.normals.data(), mesh.normals.size() * sizeof(mesh.normals[0]));
        hashBytes(mesh.triangles.data(), mesh.triangles.size() * sizeof(mesh.triangles[0]));
      }
      double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double used = double(std::clock() - c0) / CLOCKS_PER_SEC;
      if (wall < b) b = wall, phases = stats;
      if (r == 0 || used < cpu) cpu = used;
    }
    return b;
  };
  size_t trianglesRefined = 0, trianglesPlain = 0;
  double cpuRefined = 0, cpuPlain = 0;
  sets = &viewSets;
  double refined = best(&views, 10, trianglesRefined, cpuRefined);
  const MarchingCubesStats refinedPhases = phases;
  const uint64_t hashWithSets = refinedHash;
  refinedHash = 1469598103934665603ull;
  sets = nullptr;
  double cpuDerive = 0;
  double derive = best(&views, 10, trianglesRefined, cpuDerive);
  const MarchingCubesStats derivePhases = phases;
  const uint64_t hashDerive = refinedHash;
  double plain = best(nullptr, 0, trianglesPlain, cpuPlain);
  // The phase split of the best refined run, on stderr (stdout is the JSON).
  for (const MarchingCubesStats* p : {&refinedPhases, &derivePhases})
    std::fprintf(stderr,
                 "refined phases%s (wall s): extract %.4f, group %.4f, refine %.4f, finish %.4f, normals %.4f; "
                 "%zu bricks (%zu classified here), %zu candidate views; %zu outside-end tests (%zu rejected), "
                 "%zu walks (%zu bisected)\n",
                 p == &refinedPhases ? " with view sets" : ", views classified", p->extractSeconds, p->groupSeconds,
                 p->refineSeconds, p->finishSeconds, p->normalSeconds, p->refinedBricks, p->derivedBricks,
                 p->candidateViews, p->endTests, p->endRejections, p->walks, p->bisections);
  std::printf("{\"dims\": [%d, %d, %d], \"inside\": %zu, \"triangles\": %zu, \"refinedSeconds\": %.4f, "
              "\"refinedCpuSeconds\": %.4f, \"refinedDeriveSeconds\": %.4f, \"refinedDeriveCpuSeconds\": %.4f, "
              "\"midpointSeconds\": %.4f, \"midpointCpuSeconds\": %.4f, "
              "\"refinedHash\": \"%016llx\", \"refinedDeriveHash\": \"%016llx\"}\n",
              grid.dims.x(), grid.dims.y(), grid.dims.z(), occ.insideCount(), trianglesRefined, refined, cpuRefined,
              derive, cpuDerive, plain, cpuPlain, static_cast<unsigned long long>(hashWithSets),
              static_cast<unsigned long long>(hashDerive));
  return hashWithSets == hashDerive ? 0 : 1;
}
