#include "dome/recon/carve_gl.h"

#include "dome/datasets/error.h"
#include "recon/synthetic.h"

#include <gtest/gtest.h>

namespace dome::recon {
namespace {

struct GlScene {
  Rig rig;
  SilhouetteViews views;
  VoxelGrid grid;
};

GlScene scene(bool distort) {
  GlScene s;
  s.rig = test::smallDomeRig(5, 120, 90, 140);
  if (distort)
    for (size_t c = 0; c < s.rig.cameras.size(); c += 2) s.rig.cameras[c].distortion = {-0.1, 0.03, 0.001, -0.002, 0.0};
  TriangleMesh shape = mergeMeshes({makeIcosphere(0.1, 4, Eigen::Vector3d(0, 0, 0.1)),
                                    makeTorus(0.09, 0.03, 48, 16, Eigen::Vector3d(0, 0, 0.2))});
  s.views = SilhouetteViews(s.rig.cameras, test::renderMasks(shape, s.rig));
  s.grid = gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.15, -0.15, 0), Eigen::Vector3d(0.15, 0.15, 0.26)), 64);
  return s;
}

// The GL carver must run here: when EGL cannot initialise, the constructor
// throws and this test fails with the reason (it is never skipped).
TEST(CarveGl, MatchesTheCpuCarverVoxelForVoxel) {
  GlCarver gl;
  std::printf("GL carver on %s\n", gl.description().c_str());
  for (bool distort : {false, true})
    for (int tolerance : {0, 2}) {
      GlScene s = scene(distort);
      CarveOptions o{false, tolerance};
      Occupancy cpu = carveHierarchical(s.views, s.grid, o);
      Occupancy gpuDouble = gl.carve(s.views, s.grid, o, {GlPrecision::Double});
      Occupancy gpuFloat = gl.carve(s.views, s.grid, o, {GlPrecision::Float});
      size_t dd = test::differingVoxels(cpu, gpuDouble), df = test::differingVoxels(cpu, gpuFloat);
      std::printf("distortion %d tolerance %d: %zu inside of %zu; differing voxels: fp64 %zu, fp32 %zu\n", distort,
                  tolerance, cpu.insideCount(), s.grid.count(), dd, df);
      EXPECT_GT(cpu.insideCount(), 10000u);
      // fp64 evaluates the CPU's expressions exactly (IEEE +, *, / and floor).
      EXPECT_LT(double(dd), 1e-5 * s.grid.count());
      // fp32 projections carry ~1e-4 px of rounding at this image size: only
      // voxels whose centre projects that close to a pixel edge of a
      // silhouette's rim can flip, a few in a million.
      EXPECT_LT(double(df), 1e-4 * s.grid.count());
    }
}

TEST(CarveGl, ConservativeModeMatchesTheCpuCarver) {
  GlCarver gl;
  for (bool distort : {false, true})
    for (int tolerance : {0, 2}) {
      GlScene s = scene(distort);
      s.grid = gridForBox(s.grid.box(), 40);
      CarveOptions o{true, tolerance};
      Occupancy cpu = carveHierarchical(s.views, s.grid, o);
      Occupancy gpuDouble = gl.carve(s.views, s.grid, o, {GlPrecision::Double});
      Occupancy gpuFloat = gl.carve(s.views, s.grid, o, {GlPrecision::Float});
      size_t dd = test::differingVoxels(cpu, gpuDouble), df = test::differingVoxels(cpu, gpuFloat);
      std::printf("conservative, distortion %d tolerance %d: %zu inside of %zu; differing voxels: fp64 %zu, fp32 %zu\n",
                  distort, tolerance, cpu.insideCount(), s.grid.count(), dd, df);
      EXPECT_GT(cpu.insideCount(), 2000u);
      EXPECT_GT(cpu.insideCount(), carveHierarchical(s.views, s.grid, {false, tolerance}).insideCount());
      EXPECT_LT(double(dd), 1e-5 * s.grid.count());
      EXPECT_LT(double(df), 1e-3 * s.grid.count());
    }
}

// The EGL device platform (the path a GPU takes), forced: on a machine
// without a GPU it runs on Mesa's software device. Skipped only when EGL
// lists no device at all.
TEST(CarveGl, DevicePlatformMatchesTheCpuCarver) {
  const std::vector<std::string> devices = eglDevices();
  if (devices.empty()) GTEST_SKIP() << "eglQueryDevicesEXT lists no EGL device (hardware or Mesa software)";
  for (const std::string& d : devices) std::printf("EGL device: %s\n", d.c_str());
  GlCarver gl(GlPlatform::Device);
  const std::string description = gl.description();
  std::printf("GL carver on %s\n", description.c_str());
  EXPECT_EQ(description.rfind("EGL device, ", 0), 0u) << description;
  for (bool distort : {false, true}) {
    GlScene s = scene(distort);
    s.grid = gridForBox(s.grid.box(), 48);
    for (bool conservative : {false, true}) {
      CarveOptions o{conservative, distort ? 1 : 0};
      Occupancy cpu = carveHierarchical(s.views, s.grid, o);
      Occupancy gpu = gl.carve(s.views, s.grid, o, {GlPrecision::Double});
      const size_t differing = test::differingVoxels(cpu, gpu);
      std::printf("device platform, distortion %d conservative %d: %zu inside of %zu; differing voxels %zu\n", distort,
                  conservative, cpu.insideCount(), s.grid.count(), differing);
      EXPECT_GT(cpu.insideCount(), 5000u);
      EXPECT_EQ(differing, 0u);
    }
  }
}

TEST(CarveGl, PlatformNames) {
  EXPECT_EQ(parseGlPlatform("auto"), GlPlatform::Auto);
  EXPECT_EQ(parseGlPlatform("device"), GlPlatform::Device);
  EXPECT_EQ(parseGlPlatform("surfaceless"), GlPlatform::Surfaceless);
  EXPECT_THROW(parseGlPlatform("gpu"), InputError);
  GlCarver surfaceless(GlPlatform::Surfaceless);
  EXPECT_EQ(surfaceless.description().rfind("EGL surfaceless", 0), 0u) << surfaceless.description();
}

}  // namespace
}  // namespace dome::recon
