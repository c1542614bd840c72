// The BTF as a material of the renderer: evaluate() looks the BTF up at the
// shading point's uv with wi as light and wo as view direction (the stored
// quantity f_r cos(theta_l) is exactly what the material interface returns);
// sample() draws wi from the cosine-weighted hemisphere (pdf cos / pi), so
// the renderer's MIS with light sampling does the rest.
//
// Scene file: {"type": "btf", "file": "object.btf"} (a raw, complete BTF;
// complete a measured one first: missing entries are used as stored).
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/btf_eval.h"
#include "dome/render/material.h"

#include <filesystem>
#include <memory>

namespace dome::btf {

class BtfMaterial final : public render::Material {
 public:
  explicit BtfMaterial(std::shared_ptr<const Btf> btf);
  render::RGB evaluate(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override;
  std::optional<render::BsdfSample> sample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                           const render::Vec2& u2, float uc) const override;
  float pdf(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override;
  // pi times the value at normal light and view: a Lambert surface's albedo.
  render::RGB albedo(const render::ShadingPoint& sp) const override;
  uint8_t flags() const override { return render::kBsdfDiffuse | render::kBsdfGlossy; }

 private:
  std::shared_ptr<const Btf> btf_;
  BtfEvaluator evaluator_;
};

// Make "btf" a material type of the renderer's scene files.
void registerBtfMaterialType();

}  // namespace dome::btf
