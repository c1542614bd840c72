#include "dome/render/svbrdf.h"

#include <algorithm>
#include <cmath>

namespace dome::render {

Texture Texture::load(const std::filesystem::path& path, ImageTransfer transfer) {
  return Texture(readImage(path, transfer));
}

RGB Texture::lookup(const Vec2& uv) const {
  if (!image_) return constant_;
  const Image& im = *image_;
  // Texel centres at (i + 0.5) / w; v = 0 is the bottom row.
  float x = uv.x() * float(im.width) - 0.5f;
  float y = (1 - uv.y()) * float(im.height) - 0.5f;
  float fx = std::floor(x), fy = std::floor(y);
  float tx = x - fx, ty = y - fy;
  auto wrap = [](long i, int n) { long m = i % n; return int(m < 0 ? m + n : m); };
  int x0 = wrap(long(fx), im.width), x1 = wrap(long(fx) + 1, im.width);
  int y0 = wrap(long(fy), im.height), y1 = wrap(long(fy) + 1, im.height);
  auto texel = [&](int xi, int yi) { const float* p = im.at(xi, yi); return RGB(p[0], p[1], p[2]); };
  return (1 - ty) * ((1 - tx) * texel(x0, y0) + tx * texel(x1, y0)) + ty * ((1 - tx) * texel(x0, y1) + tx * texel(x1, y1));
}

Frame SvbrdfMaterial::perturbedFrame(const ShadingPoint& sp) const {
  if (maps_.normal.empty()) return Frame{};
  RGB c = maps_.normal.lookup(sp.uv);
  Vec3 n(2 * c[0] - 1, 2 * c[1] - 1, 2 * c[2] - 1);
  n.z() = std::max(n.z(), 1e-3f);  // keep the perturbed normal in the upper hemisphere
  n.normalize();
  return shadingFrame(n, Vec3::UnitX());
}

PlasticLobes SvbrdfMaterial::lobesAt(const ShadingPoint& sp) const {
  PlasticLobes l;
  l.diffuse = maps_.albedo.lookup(sp.uv).max(0.f);
  l.specularTint = maps_.specular.lookup(sp.uv).max(0.f);
  float alpha = std::max(1e-4f, alphaFromRoughness(std::clamp(maps_.roughness.lookup(sp.uv)[0], 0.f, 1.f)));
  l.distribution = GgxDistribution(alpha, alpha);
  l.eta = maps_.eta;
  return l;
}

RGB SvbrdfMaterial::evaluate(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi) const {
  if (wo.z() <= 0 || wi.z() <= 0) return RGB::Zero();
  Frame f = perturbedFrame(sp);
  return evaluatePlastic(lobesAt(sp), f.toLocal(wo), f.toLocal(wi));
}

std::optional<BsdfSample> SvbrdfMaterial::sample(const ShadingPoint& sp, const Vec3& wo, const Vec2& u2,
                                                 float uc) const {
  if (wo.z() <= 0) return std::nullopt;
  Frame f = perturbedFrame(sp);
  auto s = samplePlastic(lobesAt(sp), f.toLocal(wo), u2, uc);
  if (!s) return std::nullopt;
  s->wi = f.fromLocal(s->wi);
  if (s->wi.z() <= 0) return std::nullopt;  // below the unperturbed surface: lost
  return s;
}

float SvbrdfMaterial::pdf(const ShadingPoint& sp, const Vec3& wo, const Vec3& wi) const {
  if (wo.z() <= 0 || wi.z() <= 0) return 0.f;
  Frame f = perturbedFrame(sp);
  return pdfPlastic(lobesAt(sp), f.toLocal(wo), f.toLocal(wi));
}

}  // namespace dome::render
