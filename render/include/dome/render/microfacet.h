// The anisotropic GGX (Trowbridge-Reitz) microfacet distribution with the
// height-correlated Smith masking-shadowing term, and sampling of its visible
// normals (Heitz 2018, "Sampling the GGX Distribution of Visible Normals").
// Directions are local (z = macro normal).
#pragma once
#include "dome/render/frame.h"

namespace dome::render {

struct GgxDistribution {
  float alphaX = 0.5f, alphaY = 0.5f;

  GgxDistribution() = default;
  GgxDistribution(float ax, float ay) : alphaX(ax), alphaY(ay) {}
  // Below this the lobe is treated as a perfect mirror.
  bool effectivelySmooth() const { return alphaX < 1e-3f && alphaY < 1e-3f; }

  float D(const Vec3& wm) const;                       // normal distribution, integrates to 1 over projected area
  float lambda(const Vec3& w) const;                   // Smith Lambda
  float G1(const Vec3& w) const { return 1 / (1 + lambda(w)); }
  float G(const Vec3& wo, const Vec3& wi) const { return 1 / (1 + lambda(wo) + lambda(wi)); }
  float visibleD(const Vec3& w, const Vec3& wm) const;  // D_w(wm) = G1(w) max(0, w.wm) D(wm) / w.z
  Vec3 sampleVisibleNormal(const Vec3& w, const Vec2& u) const;  // w.z > 0; density visibleD
};

// Perceptual roughness r in [0, 1] to alpha (alpha = r^2, as Disney and Blender do).
inline float alphaFromRoughness(float r) { return r * r; }

// Unpolarised Fresnel reflectance of a conductor with complex IOR eta + i k.
float fresnelConductor(float cosTheta, float eta, float k);
// Of a dielectric of relative IOR eta seen from outside (cosTheta > 0).
float fresnelDielectric(float cosTheta, float eta);
inline RGB fresnelSchlick(float cosTheta, const RGB& f0) {
  float m = 1 - cosTheta, m2 = m * m;
  return f0 + (RGB::Ones() - f0) * (m2 * m2 * m);
}

Vec3 reflect(const Vec3& w, const Vec3& n);  // mirror w about n (both pointing away)

}  // namespace dome::render
