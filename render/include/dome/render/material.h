// The material interface every stage implements (analytic BRDFs here, the
// measured BTF in btf/): evaluated and sampled in the local shading frame of
// frame.h (z = shading normal, x = tangent along the texture's u axis), with
// both directions pointing away from the surface. Materials are reflective
// and two-sided: the renderer flips the frame so that wo.z > 0.
//
// Convention: evaluate() returns f(wo, wi) * cos(theta_i), the BSDF times the
// foreshortening of the incident direction (unlike pbrt-v4, whose f excludes
// it), because a measured BTF stores exactly that product. Implementations
// must be const and thread-safe: the renderer and the synthetic-capture
// generator call them from many threads at once.
#pragma once
#include "dome/render/frame.h"

#include <cstdint>
#include <optional>

namespace dome::render {

// Where on a surface a material is queried. Everything a texture or a BTF
// lookup needs, and nothing of the renderer's internals.
struct ShadingPoint {
  Vec2 uv = Vec2::Zero();        // texture coordinates (OpenGL: v up, (0,0) bottom-left of the image)
  Vec3 position = Vec3::Zero();  // world position (for procedural or spatially varying use)
  unsigned meshId = 0, triangleId = 0;
  // A uniform number in [0, 1) drawn per path vertex, for materials that
  // filter their data stochastically (one texel or sample chosen by its
  // filter weight instead of blending all: unbiased, and cheaper); every
  // evaluate(), sample() and pdf() at one vertex sees the same value.
  float filterSample = 0.5f;
};

enum BsdfFlags : uint8_t {
  kBsdfDiffuse = 1,
  kBsdfGlossy = 2,
  kBsdfSpecular = 4,  // a delta lobe: the sample's pdf is not a density; never light-sampled or MIS-weighted
};

struct BsdfSample {
  Vec3 wi = Vec3::UnitZ();         // local, unit
  RGB value = RGB::Zero();         // sample weight f * cos(theta_i) / pdf (for delta lobes: the lobe's reflectance)
  float pdf = 0;                   // solid-angle density of wi (1 for delta lobes)
  uint8_t flags = kBsdfDiffuse;
};

// What Material::evaluatePdfSample returns.
struct EvaluatedAndSampled {
  RGB f = RGB::Zero();               // evaluate(wo, wi)
  float pdf = 0;                     // pdf(wo, wi)
  std::optional<BsdfSample> sample;  // sample(wo, u2, uc)
};

class Material {
 public:
  virtual ~Material() = default;
  // f(wo, wi) cos(theta_i); zero when either direction is below the surface or
  // for the delta part of a lobe.
  virtual RGB evaluate(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi) const = 0;
  // Draw wi given wo and three uniform numbers (u2 picks a direction, uc a lobe).
  // Nothing when the sample is lost (below the surface).
  virtual std::optional<BsdfSample> sample(const ShadingPoint& sp, const Vec3& wo, const Vec2& u2,
                                           float uc) const = 0;
  // Solid-angle density with which sample() draws wi (non-delta lobes only).
  virtual float pdf(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi) const = 0;
  // A path vertex's two queries in one call (after Mitsuba 3's
  // eval_pdf_sample): f and pdf at wi, a light sample's direction, and a
  // sample drawn with u2 and uc, each what evaluate(), pdf() and sample()
  // return. A material whose lookups wait on memory (the compressed BTF)
  // overrides it to decode both directions together; non-delta lobes only
  // (as pdf()).
  virtual EvaluatedAndSampled evaluatePdfSample(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi,
                                                const Vec2& u2, float uc) const {
    return {evaluate(sp, wo, wi), pdf(sp, wo, wi), sample(sp, wo, u2, uc)};
  }
  // Diffuse-like reflectance for the albedo AOV (and for denoisers).
  virtual RGB albedo(const ShadingPoint& sp) const = 0;
  // Union of the BsdfFlags this material can produce.
  virtual uint8_t flags() const { return kBsdfDiffuse; }
  // Radiance the surface emits toward wo (local, wo.z > 0): area light on
  // both sides, as the material is two-sided. Zero for non-emitters.
  virtual RGB emitted(const ShadingPoint& sp, const Vec3& wo) const {
    (void)sp, (void)wo;
    return RGB::Zero();
  }
};

}  // namespace dome::render
