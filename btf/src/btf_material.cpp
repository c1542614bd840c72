#include "dome/btf/btf_material.h"

#include "dome/btf/btf_file.h"
#include "dome/datasets/error.h"
#include "dome/render/scene_file.h"

#include <nlohmann/json.hpp>

#include <cmath>

namespace dome::btf {

BtfMaterial::BtfMaterial(std::shared_ptr<const Btf> btf) : btf_(std::move(btf)), evaluator_(*btf_) {}

namespace {
// The renderer's uv has v up from the image's bottom row; the atlas's texel
// rows count v up from 0 as well (btf.h), so uv maps through unchanged.
Eigen::Vector2f atlasUv(const render::ShadingPoint& sp) { return {sp.uv.x(), sp.uv.y()}; }
}  // namespace

render::RGB BtfMaterial::evaluate(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const {
  if (wo.z() <= 0 || wi.z() <= 0) return render::RGB::Zero();
  Eigen::Vector3f v = evaluator_.evaluate(atlasUv(sp), wi, wo);
  return v.cwiseMax(0.f).array();
}

std::optional<render::BsdfSample> BtfMaterial::sample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                                      const render::Vec2& u2, float) const {
  if (wo.z() <= 0) return std::nullopt;
  // Cosine-weighted hemisphere by Malley's method: a uniform disk point lifted up.
  float r = std::sqrt(u2.x()), phi = 2.f * float(M_PI) * u2.y();
  render::Vec3 wi(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.f, 1.f - u2.x())));
  float pdf = wi.z() / float(M_PI);
  if (!(pdf > 0)) return std::nullopt;
  render::BsdfSample s;
  s.wi = wi;
  s.pdf = pdf;
  s.value = evaluate(sp, wo, wi) / pdf;
  s.flags = render::kBsdfDiffuse;
  return s;
}

float BtfMaterial::pdf(const render::ShadingPoint&, const render::Vec3& wo, const render::Vec3& wi) const {
  return wo.z() > 0 && wi.z() > 0 ? wi.z() / float(M_PI) : 0.f;
}

render::RGB BtfMaterial::albedo(const render::ShadingPoint& sp) const {
  Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  return (float(M_PI) * evaluator_.evaluate(atlasUv(sp), up, up)).cwiseMax(0.f).array();
}

void registerBtfMaterialType() {
  render::registerMaterialType(
      "btf", [](const nlohmann::json& j, const std::filesystem::path& baseDir, const std::string& where) {
        auto it = j.find("file");
        if (it == j.end() || !it->is_string()) throw InputError(where + ": key 'file': missing or not a string");
        std::filesystem::path path = it->get<std::string>();
        if (path.is_relative()) path = baseDir / path;
        auto btf = std::make_shared<const Btf>(readBtf(path));
        if (btf->hasMissing())
          throw InputError(path.string() + ": the BTF has missing entries; run `dome-btf complete` first");
        return std::make_shared<const BtfMaterial>(btf);
      });
}

}  // namespace dome::btf
