// Synthetic capture speed: rays per second of the capture renderer (one
// camera under all 151 flashes: shared camera rays, one shadow ray per hit and
// light) against a raw Embree loop over the same rays (rtcIntersect1 for the
// camera rays, rtcOccluded1 from each hit to each light) in the same run.
// Goal: the capture at least 70% of the raw loop's rays per second.
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include "dome/eval/synthetic_capture.h"

#include <optional>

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

// The camera ray through pixel (x, y) traced with rtcIntersect1: on a hit,
// the point pushed 1e-5 off the surface toward the camera and the normal
// faced that way (both raw loops start their shadow rays there).
struct CameraHit {
  Eigen::Vector3f point, normal;
};
std::optional<CameraHit> traceCameraRay(RTCScene scene, RTCIntersectContext& context, const Camera& camera, int x, int y) {
  Ray r = worldRayFromPixel(camera, {double(x), double(y)});
  RTCRayHit rh{};
  rh.ray.org_x = float(r.origin.x()), rh.ray.org_y = float(r.origin.y()), rh.ray.org_z = float(r.origin.z());
  rh.ray.dir_x = float(r.direction.x()), rh.ray.dir_y = float(r.direction.y()), rh.ray.dir_z = float(r.direction.z());
  rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.mask = ~0u;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  Eigen::Vector3f n = Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
  Eigen::Vector3f d = r.direction.cast<float>();
  if (n.dot(d) > 0) n = -n;
  return CameraHit{r.origin.cast<float>() + rh.ray.tfar * d + 1e-5f * n, n};
}

void BM_CaptureCamera(benchmark::State& state) {
  Fixture& f = Fixture::get();
  CaptureRenderer renderer(*f.scene, f.spec);
  auto lights = allLights(f.truth.rig);
  const Camera& camera = f.truth.rig.cameras[size_t(state.range(0))];
  uint64_t before = renderer.raysTraced();
  // As the capture does camera after camera: the image buffers are reused.
  std::vector<Image> images;
  for (auto _ : state) {
    renderer.renderCamera(camera, lights, images);
    benchmark::DoNotOptimize(images.data());
  }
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
        std::optional<CameraHit> hit = traceCameraRay(scene, context, camera, x, y);
        ++rays;
        if (!hit) continue;
        const Eigen::Vector3f &p = hit->point, &n = hit->normal;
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

// The same rays with the shadow rays in packets: per image row, the rays of
// 16 consecutive pixels toward one light (rtcOccluded16; coherent: they share
// the light and neighbouring origins), with Embree's default (incoherent)
// context or told they are coherent (second argument 1). Not the issue's
// baseline (that is the rtcOccluded1 loop above): it shows what packets alone
// would give (on this machine's Embree 3.13 they are slower than single rays,
// so the capture traces single rays).
void BM_RawEmbreePackets(benchmark::State& state) {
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
      if (state.range(1)) context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      std::vector<Eigen::Vector3f> points(size_t(camera.width)), normals(size_t(camera.width));
      std::vector<char> hit(size_t(camera.width), 0);
      for (int x = 0; x < camera.width; ++x) {
        std::optional<CameraHit> h = traceCameraRay(scene, context, camera, x, y);
        ++rays;
        if (!h) continue;
        points[size_t(x)] = h->point;
        normals[size_t(x)] = h->normal;
        hit[size_t(x)] = 1;
      }
      for (const Light& light : rig.lights) {
        Eigen::Vector3f target = light.position.cast<float>();
        for (int x0 = 0; x0 < camera.width; x0 += 16) {
          alignas(64) int valid[16];
          alignas(64) RTCRay16 packet;
          int n = 0;
          for (int k = 0; k < 16; ++k) {
            int x = x0 + k;
            valid[k] = 0;
            if (x >= camera.width || !hit[size_t(x)]) continue;
            const Eigen::Vector3f& p = points[size_t(x)];
            Eigen::Vector3f toLight = target - p;
            float dist = toLight.norm();
            toLight /= dist;
            if (toLight.dot(normals[size_t(x)]) <= 0) continue;
            valid[k] = -1;
            packet.org_x[k] = p.x(), packet.org_y[k] = p.y(), packet.org_z[k] = p.z();
            packet.dir_x[k] = toLight.x(), packet.dir_y[k] = toLight.y(), packet.dir_z[k] = toLight.z();
            packet.tnear[k] = 0, packet.tfar[k] = dist, packet.mask[k] = ~0u, packet.time[k] = 0, packet.flags[k] = 0;
            ++n;
          }
          if (n == 0) continue;
          rtcOccluded16(valid, scene, &context, &packet);
          rays += uint64_t(n);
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
BENCHMARK(BM_RawEmbreePackets)->Args({0, 0})->Args({0, 1})->Args({80, 0})->Args({80, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
