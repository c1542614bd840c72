#include "dome/render/materials.h"

#include "dome/render/sampling.h"

#include <algorithm>
#include <cmath>

namespace dome::render {

// ---- Lambert
RGB LambertMaterial::evaluate(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const {
  if (wo.z() <= 0 || wi.z() <= 0) return RGB::Zero();
  return albedo_ * (kInvPi * wi.z());
}

std::optional<BsdfSample> LambertMaterial::sample(const ShadingPoint&, const Vec3& wo, const Vec2& u2, float) const {
  if (wo.z() <= 0) return std::nullopt;
  BsdfSample s;
  s.wi = sampleCosineHemisphere(u2);
  s.pdf = cosineHemispherePdf(s.wi.z());
  if (!(s.pdf > 0)) return std::nullopt;
  s.value = albedo_;  // f cos / pdf = (albedo / pi) cos / (cos / pi)
  s.flags = kBsdfDiffuse;
  return s;
}

float LambertMaterial::pdf(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const {
  return wo.z() > 0 ? cosineHemispherePdf(wi.z()) : 0.f;
}

// ---- Conductor
RGB ConductorFresnel::operator()(float cosTheta) const {
  if (schlick) return fresnelSchlick(std::clamp(cosTheta, 0.f, 1.f), f0);
  return RGB(fresnelConductor(cosTheta, eta[0], k[0]), fresnelConductor(cosTheta, eta[1], k[1]),
             fresnelConductor(cosTheta, eta[2], k[2]));
}

RGB ConductorMaterial::evaluate(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const {
  if (wo.z() <= 0 || wi.z() <= 0 || distribution_.effectivelySmooth()) return RGB::Zero();
  Vec3 wm = wo + wi;
  if (wm.squaredNorm() == 0) return RGB::Zero();
  wm.normalize();
  // f cos_i = D G F / (4 cos_o cos_i) * cos_i
  return fresnel_(wo.dot(wm)) * (distribution_.D(wm) * distribution_.G(wo, wi) / (4 * wo.z()));
}

std::optional<BsdfSample> ConductorMaterial::sample(const ShadingPoint&, const Vec3& wo, const Vec2& u2, float) const {
  if (wo.z() <= 0) return std::nullopt;
  BsdfSample s;
  if (distribution_.effectivelySmooth()) {
    s.wi = Vec3(-wo.x(), -wo.y(), wo.z());
    s.value = fresnel_(wo.z());
    s.pdf = 1;
    s.flags = kBsdfSpecular;
    return s;
  }
  Vec3 wm = distribution_.sampleVisibleNormal(wo, u2);
  s.wi = reflect(wo, wm);
  if (s.wi.z() <= 0) return std::nullopt;
  float cosOm = wo.dot(wm);
  s.pdf = distribution_.visibleD(wo, wm) / (4 * cosOm);
  if (!(s.pdf > 0)) return std::nullopt;
  // f cos / pdf = F G / G1(wo)
  s.value = fresnel_(cosOm) * (distribution_.G(wo, s.wi) / distribution_.G1(wo));
  s.flags = kBsdfGlossy;
  return s;
}

float ConductorMaterial::pdf(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const {
  if (wo.z() <= 0 || wi.z() <= 0 || distribution_.effectivelySmooth()) return 0.f;
  Vec3 wm = wo + wi;
  if (wm.squaredNorm() == 0) return 0.f;
  wm.normalize();
  return distribution_.visibleD(wo, wm) / (4 * wo.dot(wm));
}

// ---- Rough plastic
namespace {

// Probability of sampling the coat: its reflectance at wo against the base's.
float coatProbability(const PlasticLobes& l, const Vec3& wo) {
  float fo = fresnelDielectric(wo.z(), l.eta);
  float spec = fo * luminance(l.specularTint);
  float diff = (1 - fo) * luminance(l.diffuse);
  if (spec + diff <= 0) return 0.5f;
  return std::clamp(spec / (spec + diff), 0.1f, 0.9f);
}

}  // namespace

RGB evaluatePlastic(const PlasticLobes& l, const Vec3& wo, const Vec3& wi) {
  if (wo.z() <= 0 || wi.z() <= 0) return RGB::Zero();
  RGB diffuse = l.diffuse * (kInvPi * wi.z() * (1 - fresnelDielectric(wo.z(), l.eta)) *
                             (1 - fresnelDielectric(wi.z(), l.eta)));
  if (l.distribution.effectivelySmooth()) return diffuse;
  Vec3 wm = (wo + wi).normalized();
  float spec = l.distribution.D(wm) * l.distribution.G(wo, wi) * fresnelDielectric(wo.dot(wm), l.eta) / (4 * wo.z());
  return diffuse + l.specularTint * spec;
}

float pdfPlastic(const PlasticLobes& l, const Vec3& wo, const Vec3& wi) {
  if (wo.z() <= 0 || wi.z() <= 0) return 0.f;
  float pc = coatProbability(l, wo);
  float pdf = (1 - pc) * cosineHemispherePdf(wi.z());
  if (!l.distribution.effectivelySmooth()) {
    Vec3 wm = (wo + wi).normalized();
    pdf += pc * l.distribution.visibleD(wo, wm) / (4 * wo.dot(wm));
  }
  return pdf;
}

std::optional<BsdfSample> samplePlastic(const PlasticLobes& l, const Vec3& wo, const Vec2& u2, float uc) {
  if (wo.z() <= 0) return std::nullopt;
  float pc = coatProbability(l, wo);
  BsdfSample s;
  if (l.distribution.effectivelySmooth()) {
    // A smooth coat: a delta lobe chosen with probability pc, the base otherwise.
    if (uc < pc) {
      s.wi = Vec3(-wo.x(), -wo.y(), wo.z());
      s.value = l.specularTint * (fresnelDielectric(wo.z(), l.eta) / pc);
      s.pdf = 1;
      s.flags = kBsdfSpecular;
      return s;
    }
    s.wi = sampleCosineHemisphere(u2);
    s.pdf = (1 - pc) * cosineHemispherePdf(s.wi.z());
    if (!(s.pdf > 0)) return std::nullopt;
    s.value = evaluatePlastic(l, wo, s.wi) / s.pdf;
    s.flags = kBsdfDiffuse;
    return s;
  }
  if (uc < pc) {
    s.wi = reflect(wo, l.distribution.sampleVisibleNormal(wo, u2));
    s.flags = kBsdfGlossy;
  } else {
    s.wi = sampleCosineHemisphere(u2);
    s.flags = kBsdfDiffuse;
  }
  if (s.wi.z() <= 0) return std::nullopt;
  s.pdf = pdfPlastic(l, wo, s.wi);
  if (!(s.pdf > 0)) return std::nullopt;
  s.value = evaluatePlastic(l, wo, s.wi) / s.pdf;
  return s;
}

RGB RoughPlasticMaterial::evaluate(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const {
  return evaluatePlastic(lobes_, wo, wi);
}
std::optional<BsdfSample> RoughPlasticMaterial::sample(const ShadingPoint&, const Vec3& wo, const Vec2& u2,
                                                       float uc) const {
  return samplePlastic(lobes_, wo, u2, uc);
}
float RoughPlasticMaterial::pdf(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const {
  return pdfPlastic(lobes_, wo, wi);
}

}  // namespace dome::render
