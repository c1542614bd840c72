// Analytic materials: Lambert, GGX conductor, rough plastic (GGX coat over
// Lambert). All follow material.h's conventions (evaluate = f cos(theta_i)).
#pragma once
#include "dome/render/material.h"
#include "dome/render/microfacet.h"

#include <memory>

namespace dome::render {

class LambertMaterial final : public Material {
 public:
  explicit LambertMaterial(const RGB& albedo) : albedo_(albedo) {}
  RGB evaluate(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const override;
  std::optional<BsdfSample> sample(const ShadingPoint&, const Vec3& wo, const Vec2& u2, float uc) const override;
  float pdf(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const override;
  RGB albedo(const ShadingPoint&) const override { return albedo_; }

 private:
  RGB albedo_;
};

// Fresnel of a conductor: complex IOR (eta + i k per channel) or Schlick's
// approximation from the normal-incidence reflectance F0.
struct ConductorFresnel {
  bool schlick = true;
  RGB f0 = RGB::Ones();
  RGB eta = RGB::Ones(), k = RGB::Zero();
  RGB operator()(float cosTheta) const;
  static ConductorFresnel fromF0(const RGB& f0) { return {true, f0, RGB::Ones(), RGB::Zero()}; }
  static ConductorFresnel fromIor(const RGB& eta, const RGB& k) { return {false, RGB::Ones(), eta, k}; }
};

// GGX conductor, anisotropic (alphaX along the tangent, i.e. the texture's u
// axis). Alphas below 1e-3 make a perfect mirror (a delta lobe).
class ConductorMaterial final : public Material {
 public:
  ConductorMaterial(const GgxDistribution& distribution, const ConductorFresnel& fresnel)
      : distribution_(distribution), fresnel_(fresnel) {}
  RGB evaluate(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const override;
  std::optional<BsdfSample> sample(const ShadingPoint&, const Vec3& wo, const Vec2& u2, float uc) const override;
  float pdf(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const override;
  RGB albedo(const ShadingPoint&) const override { return fresnel_(1.f); }
  uint8_t flags() const override { return distribution_.effectivelySmooth() ? kBsdfSpecular : kBsdfGlossy; }

 private:
  GgxDistribution distribution_;
  ConductorFresnel fresnel_;
};

// A dielectric GGX coat (relative IOR eta, specular tint) over a Lambert base:
// f = spec(GGX, Fresnel_dielectric) + diffuse/pi * (1 - F(cos_o)) (1 - F(cos_i)),
// the base seen through the coat's transmission both ways (no inter-reflection
// between coat and base, so slightly dark at high roughness; never gains energy).
struct PlasticLobes {
  RGB diffuse = RGB::Constant(0.5f);
  RGB specularTint = RGB::Ones();
  GgxDistribution distribution{0.1f, 0.1f};
  float eta = 1.5f;
};
RGB evaluatePlastic(const PlasticLobes& lobes, const Vec3& wo, const Vec3& wi);
std::optional<BsdfSample> samplePlastic(const PlasticLobes& lobes, const Vec3& wo, const Vec2& u2, float uc);
float pdfPlastic(const PlasticLobes& lobes, const Vec3& wo, const Vec3& wi);

class RoughPlasticMaterial final : public Material {
 public:
  explicit RoughPlasticMaterial(const PlasticLobes& lobes) : lobes_(lobes) {}
  RGB evaluate(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const override;
  std::optional<BsdfSample> sample(const ShadingPoint&, const Vec3& wo, const Vec2& u2, float uc) const override;
  float pdf(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const override;
  RGB albedo(const ShadingPoint&) const override { return lobes_.diffuse; }
  uint8_t flags() const override { return kBsdfDiffuse | kBsdfGlossy; }

 private:
  PlasticLobes lobes_;
};

// Any material that also emits a constant radiance (a diffuse area light, on
// both sides). Emission is gathered where paths hit it (material sampling:
// unbiased, no light sampling of emitters, so no MIS weight is needed).
class EmissiveMaterial final : public Material {
 public:
  EmissiveMaterial(std::shared_ptr<const Material> base, const RGB& radiance)
      : base_(std::move(base)), radiance_(radiance) {}
  RGB evaluate(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi) const override { return base_->evaluate(sp, wo, wi); }
  std::optional<BsdfSample> sample(const ShadingPoint& sp, const Vec3& wo, const Vec2& u2, float uc) const override {
    return base_->sample(sp, wo, u2, uc);
  }
  float pdf(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi) const override { return base_->pdf(sp, wo, wi); }
  EvaluatedAndSampled evaluatePdfSample(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi, const Vec2& u2,
                                        float uc) const override {
    return base_->evaluatePdfSample(sp, wo, wi, u2, uc);
  }
  RGB albedo(const ShadingPoint& sp) const override { return base_->albedo(sp); }
  uint8_t flags() const override { return base_->flags(); }
  RGB emitted(const ShadingPoint&, const Vec3& wo) const override { return wo.z() > 0 ? radiance_ : RGB::Zero(); }

 private:
  std::shared_ptr<const Material> base_;
  RGB radiance_;
};

}  // namespace dome::render
