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
  // Light sampling for a surface with (world, unit) shading normal n: a
  // density that may favour directions above n's horizon, weighted by the
  // cosine (so next-event estimation wastes no samples below the surface).
  // sampleForSurface draws from exactly the density evaluateForSurface and
  // pdfForSurface report. By default the same as sample / evaluate / pdf.
  virtual EnvironmentSample sampleForSurface(const Vec2& u, const Vec3& n) const { (void)n; return sample(u); }
  virtual EnvironmentSample evaluateForSurface(const Vec3& direction, const Vec3& n) const {
    (void)n;
    return evaluate(direction);
  }
  virtual float pdfForSurface(const Vec3& direction, const Vec3& n) const { return evaluateForSurface(direction, n).pdf; }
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
//
// For a surface (sampleForSurface), that distribution is reweighted by an
// upper bound of the cosine factor: the map is cut into blocks and the
// normals into octahedral bins; block b is drawn for a normal in bin k with
// probability ~ mass(b) x C(k, b), C the largest max(0, n . w) over n in k and
// w in b (from the centres' angle less both angular radii), then a pixel
// within the block as before. C is positive wherever the cosine can be, so
// the density still covers every direction a reflective surface receives
// light from, and it never spends samples where the whole block is below
// the horizon of every normal in the bin.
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
  EnvironmentSample sampleForSurface(const Vec2& u, const Vec3& n) const override;
  EnvironmentSample evaluateForSurface(const Vec3& direction, const Vec3& n) const override;
  float pdfForSurface(const Vec3& direction, const Vec3& n) const override;
  const Image& image() const { return image_; }
  // Radiance at map coordinates (u, v) (rotation not applied, scale applied).
  RGB lookup(const Vec2& uv) const;

 private:
  Vec3 mapFromWorld(const Vec3& d) const;
  Vec3 worldFromMap(const Vec3& d) const;
  // Radiance (scaled) and the sampling density at the pixel, interleaved so a
  // lookup and its pdf share cache lines (a path's env queries are random
  // accesses into a map of megabytes).
  struct Texel {
    float r, g, b;
    float pdf;  // pdf over (u, v) of the pixel / (2 pi^2): divide by sin(theta) for solid angle
  };
  const Texel& texel(int x, int y) const { return texels_[size_t(y) * size_t(image_.width) + size_t(x)]; }
  RGB lookupTexels(const Vec2& uv, float* pdf) const;
  void buildSurfaceSampling(const std::vector<float>& values);
  int normalBin(const Vec3& mapNormal) const;
  Image image_;
  std::vector<Texel> texels_;
  // Surface sampling (see above).
  int blocksU_ = 0, blocksV_ = 0, normalBins_ = 0;  // normalBins_ per side of the octahedral square
  std::vector<int> blockX0_, blockY0_;              // block edges in pixels (blocksU_ + 1, blocksV_ + 1)
  std::vector<int> blockOfX_, blockOfY_;            // block column of each pixel column, row of each row
  // Per block (row-major), flat: its rows' CDF (height + 1 values), then each
  // row's CDF over its pixels (width + 1 each), normalised within the block.
  std::vector<float> blockCdf_;
  std::vector<size_t> blockCdfOffset_;
  std::vector<Distribution1D> binBlocks_;           // per normal bin, over blocks
  std::vector<float> binFactor_;                    // [bin][block]: surface pdf / plain pdf
  std::vector<bool> binLit_;                        // false where no block can light the bin's normals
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
