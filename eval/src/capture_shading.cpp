// The light loop of synthetic captures: every flash of a camera at one
// prepared surface point, light by light (shadeDelta) or eight lights at a
// time in vector lanes (shadeLanes), both giving render::directLighting's
// values bit for bit.
#include "capture_shading.h"

#include "dome/eval/ground_truth_material.h"
#include "dome/render/integrator.h"
#include "dome/render/sampling.h"

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <cmath>
#include <cstring>

namespace dome::eval::capture {
namespace {

inline bool isBlack(const RGB& c) { return !(c[0] > 0 || c[1] > 0 || c[2] > 0); }

}  // namespace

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

namespace {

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
typedef float F8 __attribute__((vector_size(32)));
typedef int I8 __attribute__((vector_size(32)));

#define DOME_LANES_INLINE inline __attribute__((always_inline))
DOME_LANES_INLINE F8 splat(float v) {
  F8 r;
  for (int k = 0; k < kLightLanes; ++k) r[k] = v;  // (not 0 + v: keeps the sign of zero)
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
    for (int k = 0; k < kLightLanes; ++k) v[k] = std::sqrt(v[k]);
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
  for (size_t l0 = 0; l0 < lanes.padded; l0 += kLightLanes) {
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
    for (int k = 0; k < kLightLanes && front; ++k) {
      if (!ok[k]) continue;
      if (trace[k]) {
        ++traced;
        if (scene.occluded(p.origin, Vec3(rx[k], ry[k], rz[k]), tMax[k])) continue;
      }
      visible[k] = -1;
      anyVisible = true;
    }
    RGB* o = out + l0;
    const size_t n = std::min<size_t>(kLightLanes, lanes.count - l0);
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

}  // namespace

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

}  // namespace dome::eval::capture
