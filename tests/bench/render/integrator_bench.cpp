// Rays per second of the integrator (shading, sampling, NEE, MIS included)
// against a raw Embree rtcIntersect1 / rtcOccluded1 loop over exactly the
// rays the integrator traced, single-threaded, on the glmark2 bunny under a
// blender-data HDR. The gap is the shading overhead. Camera rays are made
// before timing (neither loop pays for them). Two framings: the scene of
// cycles_compare.py (most camera rays miss the bunny, and a miss costs Embree
// almost nothing but still costs the integrator an environment lookup), and
// a close-up that the bunny fills.
#include "dome/datasets/mesh.h"
#include "dome/render/integrator.h"
#include "dome/render/materials.h"

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <memory>

namespace {

using namespace dome;
using namespace dome::render;

struct Fixture {
  std::unique_ptr<Scene> scene;
  Camera camera;
  RenderSettings settings;
  std::vector<Vec3> cameraRays;  // per pixel, through its centre
  std::vector<TracedRay> rays;   // what one pass of the integrator traced
};

Fixture& fixture(bool conductor, bool closeUp) {
  static std::unique_ptr<Fixture> f[4];
  auto& slot = f[(conductor ? 1 : 0) + (closeUp ? 2 : 0)];
  if (slot) return *slot;
  slot = std::make_unique<Fixture>();
  slot->scene = std::make_unique<Scene>();
  TriangleMesh bunny = readMesh(DOME_TEST_BUNNY);
  for (auto& p : bunny.positions) p = Eigen::Vector3f(p.x(), -p.z(), p.y());  // y-up to z-up
  std::shared_ptr<const Material> m;
  if (conductor) m = std::make_shared<ConductorMaterial>(GgxDistribution(0.09f, 0.09f), ConductorFresnel::fromF0(RGB::Ones()));
  else m = std::make_shared<LambertMaterial>(RGB::Constant(0.8f));
  slot->scene->addMesh(bunny, m, NormalMode::Smooth);
  slot->scene->setEnvironment(ImageEnvironment::load(std::string(DOME_TEST_HDR_DIR) + "/forest.exr"));
  slot->scene->commit();
  slot->camera = closeUp ? makeLookAtCamera({0, -1.5, 0.55}, {0, 0, 0.1}, {0, 0, 1}, 30, 128, 96)
                        : makeLookAtCamera({0, -3.4, 1.2}, {0, 0, 0}, {0, 0, 1}, 40, 128, 96);
  slot->settings.maxDepth = 8;
  for (int y = 0; y < slot->camera.height; ++y)
    for (int x = 0; x < slot->camera.width; ++x)
      slot->cameraRays.push_back(worldRayFromPixel(slot->camera, Eigen::Vector2d(x, y)).direction.cast<float>());
  return *slot;
}

// One pass of the integrator over every pixel; records the rays when asked.
uint64_t integratorPass(Fixture& f, uint32_t sampleIndex, std::vector<TracedRay>* log) {
  const Vec3 eye = f.camera.center().cast<float>();
  uint64_t rays = 0;
  for (size_t p = 0; p < f.cameraRays.size(); ++p) {
    SobolSampler sampler(7, p, sampleIndex);
    RGB L = pathRadiance(*f.scene, eye, f.cameraRays[p], sampler, f.settings, nullptr, &rays, log);
    benchmark::DoNotOptimize(L);
  }
  return rays;
}

// The integrator over every pixel of a 128x96 image, one sample each.
template <bool Conductor, bool CloseUp>
void BM_Integrator(benchmark::State& state) {
  Fixture& f = fixture(Conductor, CloseUp);
  if (f.rays.empty()) integratorPass(f, 0, &f.rays);
  uint64_t rays = 0;
  uint32_t pass = 0;
  for (auto _ : state) rays += integratorPass(f, pass++, nullptr);
  state.counters["rays/s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
}

// The same rays (as recorded by the integrator's first pass) through raw Embree.
template <bool Conductor, bool CloseUp>
void BM_RawEmbree(benchmark::State& state) {
  Fixture& f = fixture(Conductor, CloseUp);
  if (f.rays.empty()) integratorPass(f, 0, &f.rays);
  auto scene = static_cast<RTCScene>(f.scene->embreeScene());
  uint64_t rays = 0;
  for (auto _ : state) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (const TracedRay& r : f.rays) {
      if (r.shadow) {
        RTCRay ray;
        ray.org_x = r.origin.x(), ray.org_y = r.origin.y(), ray.org_z = r.origin.z();
        ray.dir_x = r.direction.x(), ray.dir_y = r.direction.y(), ray.dir_z = r.direction.z();
        ray.tnear = 0, ray.tfar = r.tMax, ray.mask = ~0u, ray.flags = 0, ray.time = 0;
        rtcOccluded1(scene, &context, &ray);
        benchmark::DoNotOptimize(ray.tfar);
      } else {
        RTCRayHit rh;
        rh.ray.org_x = r.origin.x(), rh.ray.org_y = r.origin.y(), rh.ray.org_z = r.origin.z();
        rh.ray.dir_x = r.direction.x(), rh.ray.dir_y = r.direction.y(), rh.ray.dir_z = r.direction.z();
        rh.ray.tnear = 0, rh.ray.tfar = r.tMax, rh.ray.mask = ~0u, rh.ray.flags = 0, rh.ray.time = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID, rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &context, &rh);
        benchmark::DoNotOptimize(rh.hit.geomID);
      }
    }
    rays += f.rays.size();
  }
  state.counters["rays/s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
}

BENCHMARK_TEMPLATE(BM_Integrator, false, false)->Name("Integrator/lambert")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_RawEmbree, false, false)->Name("RawEmbree/lambert")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Integrator, true, false)->Name("Integrator/conductor")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_RawEmbree, true, false)->Name("RawEmbree/conductor")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Integrator, false, true)->Name("Integrator/lambert/closeup")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_RawEmbree, false, true)->Name("RawEmbree/lambert/closeup")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_Integrator, true, true)->Name("Integrator/conductor/closeup")->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_RawEmbree, true, true)->Name("RawEmbree/conductor/closeup")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
