// Distant illumination: what a ray that leaves the scene sees. Lat-long maps
// follow the capture spec (Blender's orientation): a world direction
// d = (x, y, z) is looked up at u = 0.5 - atan2(y, x) / (2 pi), v = acos(z) / pi,
// (0, 0) the top-left corner, +z the top row, +x the centre column.
#pragma once
#include "dome/datasets/image.h"
#include "dome/render/sampling.h"

#include <filesystem>
#include <memory>

namespace dome::render {

struct EnvironmentSample {
  Vec3 direction = Vec3::UnitZ();  // world, toward the environment
  RGB radiance = RGB::Zero();
  float pdf = 0;                   // solid angle
};

class Environment {
 public:
  virtual ~Environment() = default;
  virtual RGB radiance(const Vec3& direction) const = 0;
  virtual EnvironmentSample sample(const Vec2& u) const = 0;
  virtual float pdf(const Vec3& direction) const = 0;
  // Radiance and pdf together (one lookup where an implementation can share work).
  virtual EnvironmentSample evaluate(const Vec3& direction) const { return {direction, radiance(direction), pdf(direction)}; }
};

Vec2 latLongFromDirection(const Vec3& d);  // (u, v) in [0, 1)^2
Vec3 directionFromLatLong(const Vec2& uv);

class ConstantEnvironment final : public Environment {
 public:
  explicit ConstantEnvironment(const RGB& radiance) : radiance_(radiance) {}
  RGB radiance(const Vec3&) const override { return radiance_; }
  EnvironmentSample sample(const Vec2& u) const override;  // uniform over the sphere
  float pdf(const Vec3&) const override { return uniformSpherePdf(); }

 private:
  RGB radiance_;
};

enum class EnvironmentFilter { Nearest, Bilinear };

// A lat-long image, rotated about +z by `rotationRadians` (a feature at d
// moves to Rz(rotation) d) and scaled. Importance sampling draws pixels from a
// piecewise-constant 2D distribution over luminance x sin(theta) (for
// bilinear lookup, the luminance integrated over the pixel's bilinear
// footprint, a [1 6 1] / 8 kernel, so every direction with radiance can be drawn).
class ImageEnvironment final : public Environment {
 public:
  ImageEnvironment(Image image, float rotationRadians = 0, float scale = 1,
                   EnvironmentFilter filter = EnvironmentFilter::Bilinear);
  static std::shared_ptr<ImageEnvironment> load(const std::filesystem::path& path, float rotationRadians = 0,
                                                float scale = 1,
                                                EnvironmentFilter filter = EnvironmentFilter::Bilinear);
  RGB radiance(const Vec3& direction) const override;
  EnvironmentSample sample(const Vec2& u) const override;
  float pdf(const Vec3& direction) const override;
  EnvironmentSample evaluate(const Vec3& direction) const override;
  const Image& image() const { return image_; }
  // Radiance at map coordinates (u, v) (rotation not applied, scale applied).
  RGB lookup(const Vec2& uv) const;

 private:
  Vec3 mapFromWorld(const Vec3& d) const;
  Vec3 worldFromMap(const Vec3& d) const;
  Image image_;
  float cosRot_, sinRot_, scale_;
  EnvironmentFilter filter_;
  Distribution2D distribution_;
};

// A simple analytic clear sky (no file needed): a zenith-to-horizon gradient,
// a darker ground, and a sun disk; rendered to a lat-long map so it shares
// the image environment's importance sampling. Not a physical sky model.
struct SkyParameters {
  float sunElevationDegrees = 35, sunAzimuthDegrees = 45;  // azimuth from +x toward +y
  float sunAngularRadiusDegrees = 1.5f;                     // larger than the real 0.27 so a coarse map resolves it
  RGB sunRadiance = RGB(2000.f, 1850.f, 1600.f);
  RGB zenith = RGB(0.25f, 0.45f, 1.0f), horizon = RGB(0.9f, 0.95f, 1.0f), ground = RGB(0.25f, 0.22f, 0.2f);
  int width = 512;  // map width (height = width / 2)
};
Image makeSkyImage(const SkyParameters& sky);
std::shared_ptr<ImageEnvironment> makeSkyEnvironment(const SkyParameters& sky, float rotationRadians = 0);

}  // namespace dome::render
