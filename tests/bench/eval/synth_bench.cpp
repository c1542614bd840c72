// Synthetic capture speed: rays per second of the capture renderer (one
// camera under all 151 flashes: shared camera rays, one shadow ray per hit and
// light) against a raw Embree loop over the same rays (rtcIntersect1 for the
// camera rays, rtcOccluded1 from each hit to each light) in the same run.
// Goal: the capture at least 70% of the raw loop's rays per second.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include "dome/eval/synthetic_capture.h"

using namespace dome;
using namespace dome::eval;

namespace {

struct Fixture {
  SynthSpec spec;
  GroundTruth truth;
  std::unique_ptr<render::Scene> scene;
  Fixture() {
    spec.object.shape = "echinite";
    spec.material = makeMesoMaterial("leather");
    spec.width = 256;
    spec.height = 192;
    truth = makeGroundTruth(spec);
    scene = makeGroundTruthScene(truth);
  }
  static Fixture& get() {
    static Fixture f;
    return f;
  }
};

std::vector<const Light*> allLights(const Rig& rig) {
  std::vector<const Light*> lights;
  for (const Light& l : rig.lights) lights.push_back(&l);
  return lights;
}

void BM_CaptureCamera(benchmark::State& state) {
  Fixture& f = Fixture::get();
  CaptureRenderer renderer(*f.scene, f.spec);
  auto lights = allLights(f.truth.rig);
  const Camera& camera = f.truth.rig.cameras[size_t(state.range(0))];
  uint64_t before = renderer.raysTraced();
  for (auto _ : state) benchmark::DoNotOptimize(renderer.renderCamera(camera, lights));
  state.counters["rays/s"] = benchmark::Counter(double(renderer.raysTraced() - before), benchmark::Counter::kIsRate);
}

void BM_RawEmbreeSameRays(benchmark::State& state) {
  Fixture& f = Fixture::get();
  RTCScene scene = static_cast<RTCScene>(f.scene->embreeScene());
  const Camera& camera = f.truth.rig.cameras[size_t(state.range(0))];
  const Rig& rig = f.truth.rig;
  uint64_t rays = 0;
  for (auto _ : state) {
    #pragma omp parallel for schedule(dynamic, 2) reduction(+ : rays)
    for (int y = 0; y < camera.height; ++y) {
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      for (int x = 0; x < camera.width; ++x) {
        Ray r = worldRayFromPixel(camera, {double(x), double(y)});
        RTCRayHit rh{};
        rh.ray.org_x = float(r.origin.x()), rh.ray.org_y = float(r.origin.y()), rh.ray.org_z = float(r.origin.z());
        rh.ray.dir_x = float(r.direction.x()), rh.ray.dir_y = float(r.direction.y()), rh.ray.dir_z = float(r.direction.z());
        rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.mask = ~0u;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &context, &rh);
        ++rays;
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
        Eigen::Vector3f n = Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
        Eigen::Vector3f d = r.direction.cast<float>();
        if (n.dot(d) > 0) n = -n;
        Eigen::Vector3f p = r.origin.cast<float>() + rh.ray.tfar * d + 1e-5f * n;
        for (const Light& light : rig.lights) {
          Eigen::Vector3f toLight = light.position.cast<float>() - p;
          float dist = toLight.norm();
          toLight /= dist;
          if (toLight.dot(n) <= 0) continue;  // the capture sends no ray toward a light behind the surface
          RTCRay ray{};
          ray.org_x = p.x(), ray.org_y = p.y(), ray.org_z = p.z();
          ray.dir_x = toLight.x(), ray.dir_y = toLight.y(), ray.dir_z = toLight.z();
          ray.tnear = 0, ray.tfar = dist, ray.mask = ~0u;
          rtcOccluded1(scene, &context, &ray);
          ++rays;
        }
      }
    }
  }
  state.counters["rays/s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
}

}  // namespace

// Camera 0 looks straight down; camera 80 is on the 52.5-degree ring.
BENCHMARK(BM_CaptureCamera)->Arg(0)->Arg(80)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RawEmbreeSameRays)->Arg(0)->Arg(80)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
