// Textured SVBRDF: rough plastic whose diffuse albedo, roughness, specular
// reflectance and shading normal vary over the surface, from texture maps
// (read with OpenImageIO) or in-memory Images.
#pragma once
#include "dome/datasets/image.h"
#include "dome/render/materials.h"

#include <filesystem>
#include <memory>

namespace dome::render {

// An RGB texture with bilinear filtering, wrapping in u and v; uv (0, 0) is
// the image's bottom-left corner (OpenGL, OBJ). A texture is an image, a
// constant, or empty (default-constructed: "no map", looks up as 1).
class Texture {
 public:
  Texture() = default;
  explicit Texture(const RGB& constant) : constant_(constant), present_(true) {}
  explicit Texture(Image image) : image_(std::make_shared<const Image>(std::move(image))), present_(true) {}
  // Colour maps undo sRGB (ImageTransfer::FromFile); data maps (roughness,
  // normals) must be read as Linear.
  static Texture load(const std::filesystem::path& path, ImageTransfer transfer);
  RGB lookup(const Vec2& uv) const;
  bool isConstant() const { return !image_; }
  bool empty() const { return !present_; }

 private:
  std::shared_ptr<const Image> image_;
  RGB constant_ = RGB::Ones();
  bool present_ = false;
};

struct SvbrdfMaps {
  Texture albedo{RGB::Constant(0.5f)};     // diffuse albedo
  Texture roughness{RGB::Constant(0.5f)};  // perceptual roughness (red channel), alpha = r^2
  Texture specular{RGB::Ones()};           // tint of the dielectric coat's reflection
  Texture normal;                          // tangent-space normal map, RGB in [0,1] -> [-1,1]; empty: none
  float eta = 1.5f;
};

class SvbrdfMaterial final : public Material {
 public:
  explicit SvbrdfMaterial(SvbrdfMaps maps) : maps_(std::move(maps)) {}
  RGB evaluate(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const override;
  std::optional<BsdfSample> sample(const ShadingPoint&, const Vec3& wo, const Vec2& u2, float uc) const override;
  float pdf(const ShadingPoint&, const Vec3& wo, const Vec3& wi) const override;
  RGB albedo(const ShadingPoint& sp) const override { return maps_.albedo.lookup(sp.uv); }
  uint8_t flags() const override { return kBsdfDiffuse | kBsdfGlossy; }

  // The normal-mapped frame, expressed in the material's local frame.
  Frame perturbedFrame(const ShadingPoint& sp) const;

 private:
  PlasticLobes lobesAt(const ShadingPoint& sp) const;
  SvbrdfMaps maps_;
};

}  // namespace dome::render
