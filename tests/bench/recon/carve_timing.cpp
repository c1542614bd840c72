// Times the CPU carvers on the benchmark scene, phase by phase, with wall and
// process CPU seconds (all threads), and checks that the hierarchical carver
// equals the per-voxel definition. JSON on stdout. "seconds" is the carving
// alone (with the mask pyramids); "viewSetsSeconds" the same with the side
// output the mesher's refinement takes (CarveViewSets), which is what
// `dome-recon hull` runs.
// Usage: dome_recon_carve_timing <resolution> [repeats=3] [--per-voxel]
#include "dome/recon/carve.h"
#include "recon/bench_scene.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

namespace {

double cpuNow() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}
double wallNow() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

}  // namespace

int main(int argc, char** argv) {
  using namespace dome;
  using namespace dome::recon;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s <resolution> [repeats] [--per-voxel]\n", argv[0]);
    return 2;
  }
  const int resolution = std::atoi(argv[1]);
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 3;
  const bool perVoxel = argc > 3 && std::strcmp(argv[3], "--per-voxel") == 0;
  const bench::BenchScene scene = bench::makeBenchScene();
  const VoxelGrid grid = [&] {
    SilhouetteViews v(scene.rig.cameras, scene.masks);
    return gridForBox(hullBounds(v), resolution);
  }();
  // Best wall time (and its phase split) and, separately, the least process
  // CPU time over the repeats: on a loaded machine the latter is the steadier.
  double bestWall = 1e30, bestCpu = 1e30, satWall = 0, satCpu = 1e30, setsWall = 1e30, setsCpu = 1e30;
  CarveStats stats;
  Occupancy occ;
  for (int r = 0; r < repeats; ++r) {
    std::vector<Camera> cameras = scene.rig.cameras;
    std::vector<Mask> masks = scene.masks;
    double w0 = wallNow(), c0 = cpuNow();
    SilhouetteViews views(std::move(cameras), std::move(masks));
    double w1 = wallNow(), c1 = cpuNow();
    CarveStats s;
    Occupancy o = carveHierarchical(views, grid, {}, nullptr, &s);
    double w2 = wallNow(), c2 = cpuNow();
    bestCpu = std::min(bestCpu, c2 - c0), satCpu = std::min(satCpu, c1 - c0);
    if (w2 - w0 < bestWall) {
      bestWall = w2 - w0, satWall = w1 - w0, stats = s;
      occ = std::move(o);
    }
    // Again with the view sets (the same pyramids' cost, w1 - w0, added).
    CarveViewSets sets;
    double w3 = wallNow(), c3 = cpuNow();
    Occupancy withSets = carveHierarchical(views, grid, {}, nullptr, nullptr, &sets);
    double w4 = wallNow(), c4 = cpuNow();
    setsWall = std::min(setsWall, w4 - w3 + w1 - w0), setsCpu = std::min(setsCpu, c4 - c3 + c1 - c0);
    if (withSets.inside != occ.inside) {
      std::fprintf(stderr, "the side output changed the occupancy\n");
      return 1;
    }
  }
  std::printf("{\"dims\": [%d, %d, %d], \"inside\": %zu, \"seconds\": %.4f, \"cpuSeconds\": %.4f, "
              "\"viewsSeconds\": %.4f, \"viewsCpuSeconds\": %.4f, \"viewSetsSeconds\": %.4f, \"viewSetsCpuSeconds\": %.4f, "
              "\"nodeViewTests\": %zu, \"voxelViewTests\": %zu",
              grid.dims.x(), grid.dims.y(), grid.dims.z(), occ.insideCount(), bestWall, bestCpu, satWall, satCpu,
              setsWall, setsCpu, stats.nodeViewTests, stats.voxelViewTests);
  if (perVoxel) {
    SilhouetteViews views(scene.rig.cameras, scene.masks);
    double w0 = wallNow(), c0 = cpuNow();
    Occupancy ref = carvePerVoxel(views, grid);
    double w1 = wallNow(), c1 = cpuNow();
    size_t differing = 0;
    for (size_t i = 0; i < ref.inside.size(); ++i) differing += ref.inside[i] != occ.inside[i];
    std::printf(", \"perVoxelSeconds\": %.4f, \"perVoxelCpuSeconds\": %.4f, \"differing\": %zu, \"speedup\": %.2f, "
                "\"speedupCpu\": %.2f, \"speedupViewSets\": %.2f",
                w1 - w0, c1 - c0, differing, (w1 - w0) / bestWall, (c1 - c0) / bestCpu, (w1 - w0) / setsWall);
  }
  std::printf("}\n");
  return 0;
}
