#include "dome/eval/synthetic_capture.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"
#include "dome/eval/ground_truth_material.h"
#include "dome/render/integrator.h"
#include "dome/render/sampling.h"

#include <omp.h>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <limits>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::eval {
namespace {

using render::RGB;
using render::Vec3;

json v3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

Eigen::Vector2d samplePosition(int x, int y, int s, int spp, uint64_t seed, int cameraId, size_t pixel) {
  if (spp == 1) return {double(x), double(y)};
  Rng rng(hashSeed(seed, uint64_t(cameraId) + 1, pixel), uint64_t(s));
  double jx = rng.uniformDouble(), jy = rng.uniformDouble();
  int k = int(std::lround(std::sqrt(double(spp))));
  if (k * k == spp) {
    jx = (s % k + jx) / k;
    jy = (s / k + jy) / k;
  }
  return {x - 0.5 + jx, y - 0.5 + jy};
}

inline bool isBlack(const RGB& c) { return !(c[0] > 0 || c[1] > 0 || c[2] > 0); }

// What a light's shading needs at one faced surface point, all of it
// independent of the light: computed once per camera sample and shared by
// every light. The ground-truth SVBRDF is evaluated here, once, into `lobes`.
struct ShadePoint {
  Vec3 position, origin, ng;  // the hit, its shadow-ray origin (Scene::spawnOrigin toward the faced side), faced normal
  render::Frame frame;        // faced shading frame
  Vec3 woLocal;
  render::PlasticLobes lobes;             // the rough plastic at this point (ground-truth material)
  const render::Material* other = nullptr;  // any other material: evaluated per light through its interface
  bool shadingHorizon = false;              // the mesh's render::Horizon is Shading (Scene::arrivesFrom)
  render::ShadingPoint sp;
};

// A light in the float arithmetic of render::deltaLight, converted once per camera.
struct DeltaLight {
  bool point = true;
  Vec3 position = Vec3::Zero(), direction = Vec3::UnitZ();
  RGB power = RGB::Zero();  // intensity (point) or irradiance (directional)
};

DeltaLight deltaLightOf(const Light& light) {
  DeltaLight d;
  d.point = light.type == Light::Type::Point;
  if (d.point) {
    d.position = light.position.cast<float>();
    d.power = light.intensity.cast<float>().array();
  } else {
    d.direction = light.direction.cast<float>().normalized();
    d.power = light.irradiance.cast<float>().array();
  }
  return d;
}

// A faced interaction turned into its ShadePoint; false for a purely specular
// material (delta lights do not reach it), as in render::directLighting.
bool prepareShadePoint(const render::Scene& scene, render::SurfaceInteraction si, const Vec3& wo, ShadePoint& out) {
  render::faceForward(si, wo);
  if (si.material->flags() == render::kBsdfSpecular) return false;
  out.position = si.position;
  out.ng = si.geometricNormal;
  out.frame = si.shading;
  out.woLocal = si.shading.toLocal(wo);
  // Every light in front of the point leaves from the same lifted origin
  // (Scene::spawnOrigin depends on the direction only through its side).
  out.origin = scene.spawnOrigin(si, si.geometricNormal);
  out.sp = si.shadingPoint();
  out.shadingHorizon = scene.horizon(si.meshId) == render::Horizon::Shading;
  if (const auto* gt = dynamic_cast<const GroundTruthMaterial*>(si.material)) {
    out.lobes = gt->lobesAt(out.sp);
    out.other = nullptr;
  } else {
    out.other = si.material;
  }
  return true;
}

// One delta light at a prepared point: the same values as render::directLighting
// (so re-rendering through the renderer is bit-exact). The shadow ray is
// traced as soon as the light is known to be above the geometric and the
// shading horizon, and the BRDF evaluated only when the light is visible: a
// rough plastic with those two tests passed is black only in degenerate cases,
// which give zero either way.
RGB shadeDelta(const render::Scene& scene, const ShadePoint& p, const DeltaLight& light, uint64_t& traced) {
  Vec3 wi;
  RGB incident;
  if (light.point) {
    Vec3 toLight = light.position - p.position;
    float dist2 = toLight.squaredNorm();
    if (!(dist2 > 0)) return RGB::Zero();
    wi = toLight / std::sqrt(dist2);
    incident = light.power / dist2;
  } else {
    wi = light.direction;
    incident = light.power;
  }
  if (!(p.ng.dot(wi) > 0 || (p.shadingHorizon && p.frame.z.dot(wi) > 0))) return RGB::Zero();  // Scene::arrivesFrom
  Vec3 wiLocal = p.frame.toLocal(wi);
  RGB f = RGB::Zero();
  if (p.other) {
    f = p.other->evaluate(p.sp, p.woLocal, wiLocal);
    if (isBlack(f)) return RGB::Zero();
  } else if (p.woLocal.z() <= 0 || wiLocal.z() <= 0) {
    return RGB::Zero();  // where render::evaluatePlastic is zero
  }
  ++traced;
  if (light.point) {
    Vec3 d = light.position - p.origin;
    float dist = d.norm();
    if (dist > 0 && scene.occluded(p.origin, d / dist, dist * (1 - 1e-4f))) return RGB::Zero();
  } else if (scene.occluded(p.origin, wi)) {
    return RGB::Zero();
  }
  if (!p.other) {
    f = render::evaluatePlastic(p.lobes, p.woLocal, wiLocal);
    if (isBlack(f)) return RGB::Zero();
  }
  return f * incident;
}

// ---- All lights of one point, eight at a time.
// The lanes repeat, operation for operation, the float arithmetic of
// render::deltaLight, render::evaluatePlastic, fresnelDielectric and the GGX
// terms (Eigen sums three terms as a0 + (a1 + a2)), with the light-independent
// terms (the coat's Fresnel and Smith Lambda toward wo, the GGX constants)
// computed once per point: IEEE division and square root round the same in a
// vector lane as in a scalar, so the images stay bit-identical to the
// renderer's. Where the compiler may fuse multiply-adds (-march with FMA) the
// two codes could round differently: there every light goes through
// shadeDelta and the renderer's own functions. The lanes run as two SSE
// halves, or as AVX2 where the CPU has it (no FMA is enabled for them).
#if defined(__FMA__) || defined(__FP_FAST_FMAF)
constexpr bool kLanes = false;
#else
constexpr bool kLanes = true;
#endif

// The lane helpers are always inlined: no vector crosses a function boundary,
// so GCC's note on the AVX calling convention does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"
constexpr int kLaneCount = 8;
typedef float F8 __attribute__((vector_size(32)));
typedef int I8 __attribute__((vector_size(32)));

#define DOME_LANES_INLINE inline __attribute__((always_inline))
DOME_LANES_INLINE F8 splat(float v) {
  F8 r;
  for (int k = 0; k < kLaneCount; ++k) r[k] = v;  // (not 0 + v: keeps the sign of zero)
  return r;
}
DOME_LANES_INLINE F8 load(const float* p) {
  F8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
DOME_LANES_INLINE I8 loadMask(const int* p) {
  I8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
DOME_LANES_INLINE F8 sum3(const F8& a, const F8& b, const F8& c) { return a + (b + c); }  // Eigen's order for Vector3f

// Square roots of eight lanes: SSE halves, or one AVX instruction.
struct PortableSqrt {
  static DOME_LANES_INLINE F8 sqrt(const F8& x) {
    F8 v = x;
#if defined(__SSE2__)
    __m128 half[2];
    std::memcpy(half, &v, sizeof v);
    half[0] = _mm_sqrt_ps(half[0]), half[1] = _mm_sqrt_ps(half[1]);
    std::memcpy(&v, half, sizeof v);
#else
    for (int k = 0; k < kLaneCount; ++k) v[k] = std::sqrt(v[k]);
#endif
    return v;
  }
};
#if defined(__SSE2__) && defined(__GNUC__)
struct Avx2Sqrt {
  __attribute__((target("avx2"))) static inline F8 sqrt(const F8& v) { return F8(_mm256_sqrt_ps(__m256(v))); }
};
#endif

// render::fresnelDielectric in eight lanes (eta the same for all).
template <class Ops>
DOME_LANES_INLINE F8 fresnelDielectric8(const F8& cosTheta, float eta) {
  F8 zero = splat(0), one = splat(1), e = splat(eta);
  F8 ci = cosTheta < zero ? zero : (one < cosTheta ? one : cosTheta);  // std::clamp
  F8 sin2t = (one - ci * ci) / splat(eta * eta);
  F8 ct = Ops::sqrt(one - sin2t);
  F8 rpar = (e * ci - ct) / (e * ci + ct);
  F8 rperp = (ci - e * ct) / (ci + e * ct);
  F8 f = splat(0.5f) * (rpar * rpar + rperp * rperp);
  return sin2t >= one ? one : f;
}

// The lights of a camera as lanes; padded lanes are inactive.
struct LightLanes {
  size_t count = 0, padded = 0;
  std::vector<float> x, y, z;     // point: position; directional: unit direction
  std::vector<float> r, g, b;     // intensity or irradiance
  std::vector<int> point, active;  // lane masks (-1 true, 0 false)
  explicit LightLanes(const std::vector<DeltaLight>& lights) : count(lights.size()) {
    padded = (count + kLaneCount - 1) / kLaneCount * kLaneCount;
    for (auto* v : {&x, &y, &z, &r, &g, &b}) v->assign(padded, 0.f);
    point.assign(padded, -1), active.assign(padded, 0);
    for (size_t l = 0; l < count; ++l) {
      const DeltaLight& d = lights[l];
      const Vec3& v = d.point ? d.position : d.direction;
      x[l] = v.x(), y[l] = v.y(), z[l] = v.z();
      r[l] = d.power[0], g[l] = d.power[1], b[l] = d.power[2];
      point[l] = d.point ? -1 : 0, active[l] = -1;
    }
  }
};

// The light-independent terms of render::evaluatePlastic at one point.
struct PlasticTerms {
  float oneMinusFo, onePlusLambdaO, fourWoZ, piAxAy, ax2, ay2;
  bool smooth;
  explicit PlasticTerms(const ShadePoint& p) {
    const render::GgxDistribution& d = p.lobes.distribution;
    const Vec3& wo = p.woLocal;
    oneMinusFo = 1 - render::fresnelDielectric(wo.z(), p.lobes.eta);
    onePlusLambdaO = 1 + d.lambda(wo);
    fourWoZ = 4 * wo.z();
    piAxAy = render::kPi * d.alphaX * d.alphaY;
    ax2 = d.alphaX * d.alphaX, ay2 = d.alphaY * d.alphaY;
    smooth = d.effectivelySmooth();
  }
};

// Radiance at a rough-plastic point p from every light (out[l]), the values
// shadeDelta gives light by light.
template <class Ops>
DOME_LANES_INLINE void shadeLanes(const render::Scene& scene, const ShadePoint& p, const LightLanes& lanes, RGB* out,
                                  uint64_t& traced) {
  const PlasticTerms t(p);
  const render::Frame& fr = p.frame;
  const render::GgxDistribution& ggx = p.lobes.distribution;
  const float inf = std::numeric_limits<float>::infinity(), shorten = 1 - 1e-4f;
  const F8 zero = splat(0), one = splat(1);
  const bool front = p.woLocal.z() > 0;
  for (size_t l0 = 0; l0 < lanes.padded; l0 += kLaneCount) {
    I8 point = loadMask(&lanes.point[l0]), active = loadMask(&lanes.active[l0]);
    F8 lx = load(&lanes.x[l0]), ly = load(&lanes.y[l0]), lz = load(&lanes.z[l0]);
    // Toward the light (render::deltaLight).
    F8 tx = lx - splat(p.position.x()), ty = ly - splat(p.position.y()), tz = lz - splat(p.position.z());
    F8 dist2 = sum3(tx * tx, ty * ty, tz * tz);
    F8 len = Ops::sqrt(dist2);
    F8 wx = point ? tx / len : lx, wy = point ? ty / len : ly, wz = point ? tz / len : lz;
    I8 ok = active & (point ? dist2 > zero : active);
    F8 ix = sum3(splat(fr.x.x()) * wx, splat(fr.x.y()) * wy, splat(fr.x.z()) * wz);
    F8 iy = sum3(splat(fr.y.x()) * wx, splat(fr.y.y()) * wy, splat(fr.y.z()) * wz);
    F8 iz = sum3(splat(fr.z.x()) * wx, splat(fr.z.y()) * wy, splat(fr.z.z()) * wz);
    I8 arrives = sum3(splat(p.ng.x()) * wx, splat(p.ng.y()) * wy, splat(p.ng.z()) * wz) > zero;  // Scene::arrivesFrom
    if (p.shadingHorizon) arrives |= iz > zero;
    ok &= arrives;
    ok &= iz > zero;  // where evaluatePlastic is zero (with wo below the shading horizon too)
    // The shadow rays from the cached origin (render::unoccluded).
    F8 dx = lx - splat(p.origin.x()), dy = ly - splat(p.origin.y()), dz = lz - splat(p.origin.z());
    F8 dist = Ops::sqrt(sum3(dx * dx, dy * dy, dz * dz));
    F8 rx = point ? dx / dist : wx, ry = point ? dy / dist : wy, rz = point ? dz / dist : wz;
    F8 tMax = point ? dist * splat(shorten) : splat(inf);
    I8 trace = point ? dist > zero : active;
    I8 visible = ok & 0;
    bool anyVisible = false;
    for (int k = 0; k < kLaneCount && front; ++k) {
      if (!ok[k]) continue;
      if (trace[k]) {
        ++traced;
        if (scene.occluded(p.origin, Vec3(rx[k], ry[k], rz[k]), tMax[k])) continue;
      }
      visible[k] = -1;
      anyVisible = true;
    }
    RGB* o = out + l0;
    const size_t n = std::min<size_t>(kLaneCount, lanes.count - l0);
    if (!anyVisible) {
      for (size_t k = 0; k < n; ++k) o[k] = RGB::Zero();
      continue;
    }
    // render::evaluatePlastic toward the visible lights, times the incident radiance.
    F8 fi = fresnelDielectric8<Ops>(iz, p.lobes.eta);
    F8 s = splat(render::kInvPi) * iz * splat(t.oneMinusFo) * (one - fi);
    F8 fR = splat(p.lobes.diffuse[0]) * s, fG = splat(p.lobes.diffuse[1]) * s, fB = splat(p.lobes.diffuse[2]) * s;
    if (!t.smooth) {
      const Vec3& wo = p.woLocal;
      F8 hx = splat(wo.x()) + ix, hy = splat(wo.y()) + iy, hz = splat(wo.z()) + iz;
      F8 h2 = sum3(hx * hx, hy * hy, hz * hz);
      F8 hl = Ops::sqrt(h2);
      I8 pos = h2 > zero;
      F8 mx = pos ? hx / hl : hx, my = pos ? hy / hl : hy, mz = pos ? hz / hl : hz;  // normalized()
      F8 ux = mx / splat(ggx.alphaX), uy = my / splat(ggx.alphaY);  // GgxDistribution::D
      F8 q = ux * ux + uy * uy + mz * mz;
      F8 D = mz <= zero ? zero : one / (splat(t.piAxAy) * q * q);
      F8 z2 = iz * iz;  // GgxDistribution::lambda toward wi, then G
      F8 a2 = (splat(t.ax2) * ix * ix + splat(t.ay2) * iy * iy) / z2;
      F8 lambdaI = z2 == zero ? splat(inf) : (Ops::sqrt(one + a2) - one) / splat(2);
      F8 G = one / (splat(t.onePlusLambdaO) + lambdaI);
      F8 fm = fresnelDielectric8<Ops>(sum3(splat(wo.x()) * mx, splat(wo.y()) * my, splat(wo.z()) * mz), p.lobes.eta);
      F8 spec = D * G * fm / splat(t.fourWoZ);
      fR = fR + splat(p.lobes.specularTint[0]) * spec;
      fG = fG + splat(p.lobes.specularTint[1]) * spec;
      fB = fB + splat(p.lobes.specularTint[2]) * spec;
    }
    I8 lit = visible & ((fR > zero) | (fG > zero) | (fB > zero));
    F8 d2 = point ? dist2 : one;  // incident: power / dist2 (point), power (directional)
    F8 pr = load(&lanes.r[l0]), pg = load(&lanes.g[l0]), pb = load(&lanes.b[l0]);
    F8 er = lit ? fR * (point ? pr / d2 : pr) : zero;
    F8 eg = lit ? fG * (point ? pg / d2 : pg) : zero;
    F8 eb = lit ? fB * (point ? pb / d2 : pb) : zero;
    for (size_t k = 0; k < n; ++k) o[k] = RGB(er[k], eg[k], eb[k]);
  }
}

void shadeLanesPortable(const render::Scene& scene, const ShadePoint& p, const LightLanes& lanes, RGB* out,
                        uint64_t& traced) {
  shadeLanes<PortableSqrt>(scene, p, lanes, out, traced);
}
#if defined(__SSE2__) && defined(__GNUC__)
__attribute__((target("avx2"))) void shadeLanesAvx2(const render::Scene& scene, const ShadePoint& p,
                                                   const LightLanes& lanes, RGB* out, uint64_t& traced) {
  shadeLanes<Avx2Sqrt>(scene, p, lanes, out, traced);
}
bool haveAvx2() {
  static const bool avx2 = (__builtin_cpu_init(), __builtin_cpu_supports("avx2"));
  return avx2;
}
#endif

// Radiance at p from every light (out[l]), as shadeDelta gives it light by light.
void shadeAllLights(const render::Scene& scene, const ShadePoint& p, const std::vector<DeltaLight>& lights,
                    const LightLanes& lanes, RGB* out, uint64_t& traced) {
  if (!kLanes || p.other) {
    for (size_t l = 0; l < lights.size(); ++l) out[l] = shadeDelta(scene, p, lights[l], traced);
    return;
  }
#if defined(__SSE2__) && defined(__GNUC__)
  if (haveAvx2()) return shadeLanesAvx2(scene, p, lanes, out, traced);
#endif
  shadeLanesPortable(scene, p, lanes, out, traced);
}

}  // namespace

Eigen::Vector2d captureSamplePosition(int x, int y, int s, int spp, uint64_t seed, int cameraId) {
  // The pixel index is y * (a width that does not matter here): use x and y directly.
  return samplePosition(x, y, s, spp, seed, cameraId, (uint64_t(y) << 32) | uint64_t(x));
}

GroundTruth makeGroundTruth(const SynthSpec& spec) {
  GroundTruth truth;
  truth.material = spec.material;
  double maxEdge = spec.material.kind == MesoMaterial::Kind::Plain ? 0.0 : spec.material.featureSize();
  truth.base = makeGroundTruthObject(spec.object, maxEdge);
  assignSurfaceUvs(truth.base, truth.base, spec.material);
  if (spec.displaced && spec.material.maxHeight() > 0) {
    truth.surface = displaceMesh(truth.base, spec.material);
    truth.surface.uvs = truth.base.uvs;
  } else {
    truth.surface = truth.base;
  }

  DomeRigSpec rigSpec;
  rigSpec.directions = bonnDomeDirections(spec.rings);
  rigSpec.radius = spec.radius;
  rigSpec.target = spec.target;
  rigSpec.width = spec.width;
  rigSpec.height = spec.height;
  rigSpec.flashOffset = spec.flashOffset;
  rigSpec.flashIntensity = spec.flashIntensity;
  rigSpec.name = spec.name;
  rigSpec.focalPx = spec.focalPx;
  if (rigSpec.focalPx <= 0) {
    double r = 0;
    for (const auto& p : truth.surface.positions) r = std::max(r, (p.cast<double>() - spec.target).norm());
    if (!(r < spec.radius)) throw InputError("the object (radius " + std::to_string(r) + " m) does not fit in the dome");
    rigSpec.focalPx = 0.4 * std::min(spec.width, spec.height) * std::sqrt(spec.radius * spec.radius - r * r) / r;
  }
  truth.rig = buildDomeRig(rigSpec);
  truth.rig.images.pattern = "images/c{camera:03}/l{light:03}" + spec.sensor.fileExtension();
  truth.rig.images.encoding = spec.sensor.srgbEncoded() ? Encoding::Srgb : Encoding::Linear;
  truth.rig.images.scale = 1.0 / spec.sensor.exposure;
  truth.parameters = jsonFromSynthSpec(spec);
  truth.parameters["focal_px_used"] = rigSpec.focalPx;
  return truth;
}

void writeGroundTruth(const GroundTruth& truth, const fs::path& folder) {
  fs::create_directories(folder);
  writePly(folder / "base.ply", truth.base);
  writePly(folder / "surface.ply", truth.surface);
  json material = jsonFromMesoMaterial(truth.material);
  material["svbrdf_evaluated_at"] = "world position on surface.ply";
  writeFileAtomically(folder / "material.json", material.dump(2) + "\n");
  writeFileAtomically(folder / "generator.json", truth.parameters.dump(2) + "\n");
}

GroundTruth readGroundTruth(const fs::path& captureFolder) {
  fs::path folder = captureFolder / "groundtruth";
  if (!fs::is_directory(folder)) throw InputError(folder.string() + ": no ground truth (not a synthetic capture)");
  GroundTruth truth;
  truth.rig = readCapture(captureFolder, {false}).rig;
  truth.base = readMesh(folder / "base.ply");
  truth.surface = readMesh(folder / "surface.ply");
  fs::path materialFile = folder / "material.json";
  json material;
  try {
    material = json::parse(readFile(materialFile));
  } catch (const json::parse_error& e) {
    throw InputError(materialFile.string() + ": not valid JSON: " + e.what());
  }
  truth.material = mesoMaterialFromJson(material, materialFile.string());
  fs::path generator = folder / "generator.json";
  if (fs::exists(generator)) truth.parameters = json::parse(readFile(generator), nullptr, false);
  return truth;
}

std::unique_ptr<render::Scene> makeGroundTruthScene(const GroundTruth& truth) {
  auto scene = std::make_unique<render::Scene>();
  scene->addMesh(truth.surface, std::make_shared<GroundTruthMaterial>(truth.material), render::NormalMode::FromMesh);
  scene->commit();
  return scene;
}

namespace {

// Copy floats to memory that is not read again soon: non-temporal stores on
// x86 (16-byte aligned blocks; the ragged ends stored normally).
void streamFloats(float* dst, const float* src, size_t n) {
#if defined(__SSE2__)
  size_t i = 0;
  while (i < n && (reinterpret_cast<uintptr_t>(dst + i) & 15)) dst[i] = src[i], ++i;
  for (; i + 4 <= n; i += 4) _mm_stream_ps(dst + i, _mm_loadu_ps(src + i));
  for (; i < n; ++i) dst[i] = src[i];
#else
  std::memcpy(dst, src, n * sizeof(float));
#endif
}
// Non-temporal stores are weakly ordered: fence them before others read the images.
void finishStreaming() {
#if defined(__SSE2__)
  _mm_sfence();
#endif
}

}  // namespace

CaptureRenderer::CaptureRenderer(const render::Scene& scene, const SynthSpec& spec) : scene_(scene), spec_(spec) {}

std::vector<Image> CaptureRenderer::renderCamera(const Camera& camera, const std::vector<const Light*>& lights) const {
  std::vector<Image> images;
  renderCamera(camera, lights, images);
  return images;
}

void CaptureRenderer::renderCamera(const Camera& camera, const std::vector<const Light*>& lights,
                                   std::vector<Image>& images) const {
  const int w = camera.width, h = camera.height, spp = std::max(1, spec_.samplesPerPixel);
  const size_t count = size_t(w) * h * spp;
  // Per camera sample: whether its ray hit, and its prepared primary point and
  // bounce (indices into its row's points; -1 none, -2 a bounce hit with no
  // point to shade), the bounce's weight.
  std::vector<char> hit(count, 0);
  std::vector<int> primary(count, -1), secondary(count, -1);
  std::vector<RGB> bounceWeight(spec_.interreflection ? count : 0, RGB::Zero());
  // Prepared points, row by row: the thread that traces a row appends them;
  // the light phase, also row by row, reads them there.
  std::vector<std::vector<ShadePoint>> rowPoints(static_cast<size_t>(h));
  uint64_t rays = 0;
  // Camera rays: traced once, shared by every light.
  #pragma omp parallel for schedule(dynamic, 2) reduction(+ : rays)
  for (int y = 0; y < h; ++y) {
    std::vector<ShadePoint>& points = rowPoints[size_t(y)];
    for (int x = 0; x < w; ++x) {
      size_t pixel = size_t(y) * w + x;
      for (int s = 0; s < spp; ++s) {
        size_t i = pixel * spp + size_t(s);
        Ray ray = worldRayFromPixel(camera, captureSamplePosition(x, y, s, spp, spec_.seed, camera.id));
        Vec3 o = ray.origin.cast<float>(), d = ray.direction.cast<float>();
        ++rays;
        std::optional<render::SurfaceInteraction> first = scene_.intersect(o, d);
        if (!first) continue;
        hit[i] = 1;
        Vec3 wo = -d;
        ShadePoint p;
        if (prepareShadePoint(scene_, *first, wo, p)) {
          primary[i] = int(points.size());
          points.push_back(p);
        }
        if (!spec_.interreflection) continue;
        // One bounce, sampled from the material at the primary hit; it is
        // the same for every light, so shared too.
        render::SurfaceInteraction faced = *first;
        render::faceForward(faced, wo);
        Rng rng(hashSeed(spec_.seed, uint64_t(camera.id) + 1, pixel), uint64_t(s) + (1ull << 32));
        render::Vec2 u2(rng.uniformFloat(), rng.uniformFloat());
        float uc = rng.uniformFloat();
        Vec3 woLocal = faced.shading.toLocal(wo);
        std::optional<render::BsdfSample> bs;
        if (primary[i] >= 0 && !points.back().other)  // the ground-truth SVBRDF, already evaluated
          bs = render::samplePlastic(points.back().lobes, woLocal, u2, uc);
        else
          bs = faced.material->sample(faced.shadingPoint(), woLocal, u2, uc);
        if (!bs || bs->pdf <= 0 || (bs->flags & render::kBsdfSpecular)) continue;
        Vec3 wi = faced.shading.fromLocal(bs->wi);
        if (faced.geometricNormal.dot(wi) <= 0) continue;
        ++rays;
        std::optional<render::SurfaceInteraction> second = scene_.intersect(scene_.spawnOrigin(faced, wi), wi);
        if (!second) continue;
        bounceWeight[i] = bs->value;
        secondary[i] = -2;  // a bounce hit, not (yet) a prepared point
        if (prepareShadePoint(scene_, *second, -wi, p)) {
          secondary[i] = int(points.size());
          points.push_back(p);
        }
      }
    }
  }
  const size_t nl = lights.size();
  std::vector<DeltaLight> deltaLights(nl);
  for (size_t l = 0; l < nl; ++l) deltaLights[l] = deltaLightOf(*lights[l]);
  // Reuse the caller's buffers: every pixel is written below.
  images.resize(nl);
  for (Image& image : images)
    if (image.width != w || image.height != h || image.pixels.size() != size_t(w) * h * 3) image = Image(w, h);

  // Pixel by pixel, all lights at once: the shadow rays of one point leave
  // from one origin one after another, as coherent as rays can be.
  const float weight = 1.f / float(spp);
  const LightLanes lanes(deltaLights);
  uint64_t shadowRays = 0;
  // The images are written a chunk of a row at a time, contiguously per
  // image and past the caches (a camera's images far exceed them): written
  // pixel by pixel, 151 images' cache lines would evict the BVH the shadow
  // rays need.
  const int chunk = 32;
  #pragma omp parallel for schedule(dynamic, 2) reduction(+ : shadowRays)
  for (int y = 0; y < h; ++y) {
    std::vector<RGB> sum(nl), direct(lanes.padded), bounced(lanes.padded);
    std::vector<float> block(nl * chunk * 3);  // [light][pixel of the chunk][channel]
    const std::vector<ShadePoint>& points = rowPoints[size_t(y)];
    for (int x0 = 0; x0 < w; x0 += chunk) {
      const int n = std::min(chunk, w - x0);
      std::fill(block.begin(), block.end(), 0.f);
      for (int k = 0; k < n; ++k) {
        size_t pixel = size_t(y) * w + size_t(x0 + k);
        bool any = false;
        for (int s = 0; s < spp && !any; ++s) any = hit[pixel * spp + size_t(s)];
        if (!any) continue;  // black in every image
        std::fill(sum.begin(), sum.end(), RGB::Zero());
        for (int s = 0; s < spp; ++s) {
          size_t i = pixel * spp + size_t(s);
          if (!hit[i]) continue;
          if (primary[i] >= 0)
            shadeAllLights(scene_, points[size_t(primary[i])], deltaLights, lanes, direct.data(), shadowRays);
          else
            std::fill(direct.begin(), direct.end(), RGB::Zero());
          if (secondary[i] == -1) {
            for (size_t l = 0; l < nl; ++l) sum[l] += direct[l];
            continue;
          }
          if (secondary[i] >= 0)
            shadeAllLights(scene_, points[size_t(secondary[i])], deltaLights, lanes, bounced.data(), shadowRays);
          else
            std::fill(bounced.begin(), bounced.end(), RGB::Zero());
          for (size_t l = 0; l < nl; ++l) sum[l] += direct[l] + bounceWeight[i] * bounced[l];
        }
        for (size_t l = 0; l < nl; ++l) {
          float* out = &block[(l * chunk + size_t(k)) * 3];
          for (int c = 0; c < 3; ++c) out[c] = sum[l][c] * weight;
        }
      }
      for (size_t l = 0; l < nl; ++l) streamFloats(images[l].at(x0, y), &block[l * chunk * 3], size_t(n) * 3);
    }
    finishStreaming();
  }
  // Camera and bounce rays, and the shadow rays actually traced.
  rays_ += rays + shadowRays;
}

std::vector<std::pair<int, int>> selectedPairs(const SynthSpec& spec, const Rig& rig) {
  std::vector<std::pair<int, int>> pairs;
  switch (spec.pairs) {
    case SynthSpec::Pairs::Diagonal:
      for (const Camera& c : rig.cameras)
        if (c.flash) pairs.push_back({c.id, *c.flash});
      break;
    case SynthSpec::Pairs::All:
      for (const Camera& c : rig.cameras)
        for (const Light& l : rig.lights) pairs.push_back({c.id, l.id});
      break;
    case SynthSpec::Pairs::List:
      for (auto [c, l] : spec.pairList) {
        if (rig.cameraIndex(c) < 0) throw InputError("pair list: no camera " + std::to_string(c) + " in the rig");
        if (rig.lightIndex(l) < 0) throw InputError("pair list: no light " + std::to_string(l) + " in the rig");
        pairs.push_back({c, l});
      }
      break;
  }
  return pairs;
}

SynthResult writeSyntheticCapture(const SynthSpec& spec, const fs::path& folder, ProgressBar* progress) {
  auto start = std::chrono::steady_clock::now();
  GroundTruth truth = makeGroundTruth(spec);
  std::vector<std::pair<int, int>> pairs = selectedPairs(spec, truth.rig);
  if (fs::exists(folder / "rig.json")) fs::remove(folder / "rig.json");  // incomplete until written again
  fs::create_directories(folder);
  writeGroundTruth(truth, folder / "groundtruth");
  std::unique_ptr<render::Scene> scene = makeGroundTruthScene(truth);
  CaptureRenderer renderer(*scene, spec);
  Capture capture{folder, truth.rig};
  std::vector<Image> images;  // reused from camera to camera

  std::map<int, std::vector<int>> lightsOf;  // camera id -> light ids, in the order asked
  for (auto [c, l] : pairs) lightsOf[c].push_back(l);
  SynthResult result;
  for (const auto& [cameraId, lightIds] : lightsOf) {
    std::vector<const Light*> lights;
    for (int id : lightIds) lights.push_back(&truth.rig.light(id));
    renderer.renderCamera(truth.rig.camera(cameraId), lights, images);
    #pragma omp parallel for schedule(dynamic, 1)
    for (size_t l = 0; l < images.size(); ++l) {
      Image& image = images[l];
      if (!spec.sensor.isIdentity())
        applySensor(spec.sensor, image, spec.seed, (uint64_t(cameraId) << 20) + uint64_t(lightIds[l]));
      fs::path path = capture.imagePath(cameraId, lightIds[l]);
      fs::create_directories(path.parent_path());
      switch (spec.sensor.quantisation) {
        case SensorModel::Quantisation::None: writeExr(path, image, {spec.halfFloat, "zip"}); break;
        case SensorModel::Quantisation::Srgb8: writeImage(path, image, ImageTransfer::Srgb, 8); break;
        case SensorModel::Quantisation::Linear16: writeImage(path, image, ImageTransfer::Linear, 16); break;
      }
      advance(progress);
    }
    result.images += images.size();
  }
  json extra{{"generator", "dome-eval synth"}, {"groundtruth", "groundtruth/"}};
  writeRig(folder, truth.rig, extra);
  result.rays = renderer.raysTraced();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

json jsonFromSynthSpec(const SynthSpec& spec) {
  json pairs = json::array();
  for (auto [c, l] : spec.pairList) pairs.push_back({c, l});
  const char* pairMode = spec.pairs == SynthSpec::Pairs::Diagonal ? "diagonal"
                         : spec.pairs == SynthSpec::Pairs::All    ? "all"
                                                                  : "list";
  const char* quantisation = spec.sensor.quantisation == SensorModel::Quantisation::None     ? "none"
                             : spec.sensor.quantisation == SensorModel::Quantisation::Srgb8 ? "srgb8"
                                                                                            : "linear16";
  return {{"object", jsonFromObjectSpec(spec.object)},
          {"material", jsonFromMesoMaterial(spec.material)},
          {"displaced", spec.displaced},
          {"rings", spec.rings},
          {"radius", spec.radius},
          {"target", v3(spec.target)},
          {"width", spec.width},
          {"height", spec.height},
          {"focal_px", spec.focalPx},
          {"flash_offset", spec.flashOffset},
          {"flash_intensity", v3(spec.flashIntensity)},
          {"pairs", pairMode},
          {"pair_list", pairs},
          {"samples_per_pixel", spec.samplesPerPixel},
          {"interreflection", spec.interreflection},
          {"sensor",
           {{"exposure", spec.sensor.exposure},
            {"noise", spec.sensor.noise},
            {"full_well_electrons", spec.sensor.fullWellElectrons},
            {"read_noise", spec.sensor.readNoise},
            {"quantisation", quantisation}}},
          {"half_float", spec.halfFloat},
          {"seed", spec.seed},
          {"name", spec.name}};
}

}  // namespace dome::eval
