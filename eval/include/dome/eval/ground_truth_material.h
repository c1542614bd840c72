// The renderer's material for a ground-truth mesostructure material
// (datasets/mesostructure.h): at each shading point the procedural SVBRDF is
// evaluated at the world position and shaded as the renderer's rough plastic
// (Lambert base under a dielectric GGX coat, anisotropic along the surface's u).
//
// Parameters: a dome::MesoMaterial (kind leather | fabric | wood | plain and its
// pattern parameters); positions are object space = world space in a capture.
#pragma once
#include "dome/datasets/mesostructure.h"
#include "dome/render/materials.h"

namespace dome::eval {

// The coat's IOR from its normal reflectance: F0 = ((eta - 1) / (eta + 1))^2.
float etaFromF0(double f0);
render::PlasticLobes lobesFromSvbrdf(const SvbrdfSample& sample);

class GroundTruthMaterial final : public render::Material {
 public:
  explicit GroundTruthMaterial(MesoMaterial material) : material_(std::move(material)) {}

  render::PlasticLobes lobesAt(const render::ShadingPoint& sp) const {
    return lobesFromSvbrdf(material_.svbrdf(sp.position.cast<double>()));
  }
  render::RGB evaluate(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override {
    return render::evaluatePlastic(lobesAt(sp), wo, wi);
  }
  std::optional<render::BsdfSample> sample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                           const render::Vec2& u2, float uc) const override {
    return render::samplePlastic(lobesAt(sp), wo, u2, uc);
  }
  float pdf(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override {
    return render::pdfPlastic(lobesAt(sp), wo, wi);
  }
  render::RGB albedo(const render::ShadingPoint& sp) const override { return lobesAt(sp).diffuse; }
  uint8_t flags() const override { return render::kBsdfDiffuse | render::kBsdfGlossy; }
  const MesoMaterial& description() const { return material_; }

 private:
  MesoMaterial material_;
};

// Make "groundtruth" a material type of the renderer's scene files:
// {"type": "groundtruth", "file": "groundtruth/material.json"}; registers
// eval's other material type, "vertex_colors" (vertex_colors_material.h), too.
void registerGroundTruthMaterialType();

}  // namespace dome::eval
