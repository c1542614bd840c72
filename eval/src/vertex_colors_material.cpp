#include "dome/eval/vertex_colors_material.h"

#include "dome/datasets/error.h"
#include "dome/datasets/image.h"
#include "dome/render/sampling.h"
#include "dome/render/scene_file.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <stdexcept>

namespace dome::eval {

VertexColorsMaterial::VertexColorsMaterial(std::shared_ptr<const TriangleMesh> mesh, float albedoScale, float emission)
    : mesh_(std::move(mesh)), albedoScale_(albedoScale), emission_(emission) {
  if (!mesh_ || mesh_->colors.size() != mesh_->positions.size())
    throw std::invalid_argument("vertex colours material: the mesh has no colour per vertex");
}

render::RGB VertexColorsMaterial::colorAt(unsigned triangle, const render::Vec3& p) const {
  if (triangle >= mesh_->triangles.size()) return render::RGB::Zero();
  const auto& t = mesh_->triangles[triangle];
  const Eigen::Vector3f &a = mesh_->positions[size_t(t[0])], &b = mesh_->positions[size_t(t[1])],
                        &c = mesh_->positions[size_t(t[2])];
  // Barycentrics from sub-triangle areas (projected on the triangle's normal), clamped to the triangle.
  Eigen::Vector3f n = (b - a).cross(c - a);
  float area = n.squaredNorm();
  float w1 = 0, w2 = 0;
  if (area > 0) {
    w1 = std::clamp((p - a).cross(c - a).dot(n) / area, 0.f, 1.f);
    w2 = std::clamp((b - a).cross(p - a).dot(n) / area, 0.f, 1.f - w1);
  }
  Eigen::Vector3f srgb = (1 - w1 - w2) * mesh_->colors[size_t(t[0])] + w1 * mesh_->colors[size_t(t[1])] +
                         w2 * mesh_->colors[size_t(t[2])];
  return {linearFromSrgb(srgb.x()), linearFromSrgb(srgb.y()), linearFromSrgb(srgb.z())};
}

render::RGB VertexColorsMaterial::evaluate(const render::ShadingPoint& sp, const render::Vec3& wo,
                                           const render::Vec3& wi) const {
  if (wo.z() <= 0 || wi.z() <= 0) return render::RGB::Zero();
  return albedo(sp) * (render::kInvPi * wi.z());
}

std::optional<render::BsdfSample> VertexColorsMaterial::sample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                                               const render::Vec2& u2, float) const {
  if (wo.z() <= 0) return std::nullopt;
  render::BsdfSample s;
  s.wi = render::sampleCosineHemisphere(u2);
  if (s.wi.z() <= 0) return std::nullopt;
  s.pdf = render::cosineHemispherePdf(s.wi.z());
  s.value = albedo(sp);  // f cos / pdf for Lambert
  s.flags = render::kBsdfDiffuse;
  return s;
}

float VertexColorsMaterial::pdf(const render::ShadingPoint&, const render::Vec3& wo, const render::Vec3& wi) const {
  return wo.z() > 0 ? render::cosineHemispherePdf(wi.z()) : 0.f;
}

render::RGB VertexColorsMaterial::albedo(const render::ShadingPoint& sp) const {
  return (colorAt(sp.triangleId, sp.position) * albedoScale_).min(1.f);
}

render::RGB VertexColorsMaterial::emitted(const render::ShadingPoint& sp, const render::Vec3& wo) const {
  if (emission_ <= 0 || wo.z() <= 0) return render::RGB::Zero();
  return colorAt(sp.triangleId, sp.position) * emission_;
}

void registerVertexColorsMaterialType() {
  render::registerMaterialType(
      "vertex_colors", {"file", "albedo_scale", "glow"}, [](const nlohmann::json& j, const std::filesystem::path& baseDir, const std::string& where) {
        auto it = j.find("file");
        if (it == j.end() || !it->is_string()) throw InputError(where + ": key 'file': missing or not a string");
        std::filesystem::path path = it->get<std::string>();
        if (path.is_relative()) path = baseDir / path;
        auto mesh = std::make_shared<TriangleMesh>(readMesh(path));
        if (mesh->colors.size() != mesh->positions.size())
          throw InputError(path.string() + ": no colour per vertex (vertex_colors material)");
        auto number = [&](const char* key, float fallback) {
          auto k = j.find(key);
          if (k == j.end()) return fallback;
          if (!k->is_number() || k->get<double>() < 0)
            throw InputError(where + ": key '" + key + "': not a non-negative number");
          return k->get<float>();
        };
        return std::make_shared<const VertexColorsMaterial>(mesh, number("albedo_scale", 1.f), number("glow", 0.f));
      });
}

}  // namespace dome::eval
