// A material that shows a mesh's per-vertex colours (e.g. the error-coloured
// hull of `dome-eval geom --colored-out`) in a path-traced render: Lambert
// with the colour interpolated over each triangle as albedo, optionally
// emitting it too, so the colour map reads true under any lighting.
//
// The colour at a shading point comes from its triangle (ShadingPoint's
// triangleId, in the order of the mesh file as readMesh gives it, which is
// how the scene loads the same file) and the barycentrics of its position
// there. PLY colours are sRGB in [0, 1]; the albedo is their linear value.
#pragma once
#include "dome/datasets/mesh.h"
#include "dome/render/material.h"

#include <memory>

namespace dome::eval {

class VertexColorsMaterial final : public render::Material {
 public:
  // `mesh` must have one colour per vertex (std::invalid_argument otherwise).
  // emission: radiance = emission x linear colour (0: reflect only).
  VertexColorsMaterial(std::shared_ptr<const TriangleMesh> mesh, float albedoScale = 1.f, float emission = 0.f);

  // The linear colour at a point of triangle `triangle`.
  render::RGB colorAt(unsigned triangle, const render::Vec3& position) const;

  render::RGB evaluate(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override;
  std::optional<render::BsdfSample> sample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                           const render::Vec2& u2, float uc) const override;
  float pdf(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override;
  render::RGB albedo(const render::ShadingPoint& sp) const override;
  render::RGB emitted(const render::ShadingPoint& sp, const render::Vec3& wo) const override;

 private:
  std::shared_ptr<const TriangleMesh> mesh_;
  float albedoScale_, emission_;
};

// Make "vertex_colors" a material type of the renderer's scene files:
// {"type": "vertex_colors", "file": "hull_error.ply", "albedo_scale": 1, "glow": 0}
// ("file": the mesh whose colours are shown: the mesh entry's own file;
// "glow": the emission factor, not "emission", which the scene format
// already reads for every type as a constant radiance).
void registerVertexColorsMaterialType();

}  // namespace dome::eval
