#include "dome/render/environment.h"

#include "dome/datasets/error.h"

#include <algorithm>
#include <cmath>

namespace dome::render {

Vec2 latLongFromDirection(const Vec3& d) {
  float u = 0.5f - std::atan2(d.y(), d.x()) / (2 * kPi);
  u -= std::floor(u);
  if (u >= 1) u = 0;
  float v = std::acos(std::clamp(d.z(), -1.f, 1.f)) / kPi;
  return {u, std::min(v, std::nextafter(1.f, 0.f))};
}

Vec3 directionFromLatLong(const Vec2& uv) {
  float phi = 2 * kPi * (0.5f - uv.x());
  float theta = kPi * uv.y();
  float s = std::sin(theta);
  return {s * std::cos(phi), s * std::sin(phi), std::cos(theta)};
}

EnvironmentSample ConstantEnvironment::sample(const Vec2& u) const {
  return {sampleUniformSphere(u), radiance_, uniformSpherePdf()};
}

ImageEnvironment::ImageEnvironment(Image image, float rotation, float scale, EnvironmentFilter filter)
    : image_(std::move(image)), cosRot_(std::cos(rotation)), sinRot_(std::sin(rotation)), scale_(scale),
      filter_(filter) {
  if (image_.empty()) throw InputError("environment map is empty");
  int w = image_.width, h = image_.height;
  std::vector<float> lum(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float* p = image_.at(x, y);
      lum[size_t(y) * w + x] = std::max(0.f, luminance(RGB(p[0], p[1], p[2])));
    }
  std::vector<float> values(size_t(w) * h);
  for (int y = 0; y < h; ++y) {
    float sinTheta = std::sin(kPi * (float(y) + 0.5f) / float(h));
    for (int x = 0; x < w; ++x) {
      float l = lum[size_t(y) * w + x];
      if (filter_ == EnvironmentFilter::Bilinear) {
        // The integral of the bilinearly interpolated map over this pixel:
        // the separable kernel [1 6 1] / 8 (positive wherever the lookup can
        // be, so every direction with radiance can be drawn).
        const float k[3] = {1.f / 8, 6.f / 8, 1.f / 8};
        l = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            int yy = std::clamp(y + dy, 0, h - 1), xx = (x + dx + w) % w;
            l += k[dy + 1] * k[dx + 1] * lum[size_t(yy) * w + xx];
          }
      }
      values[size_t(y) * w + x] = l * sinTheta;
    }
  }
  distribution_ = Distribution2D(values, w, h);
}

std::shared_ptr<ImageEnvironment> ImageEnvironment::load(const std::filesystem::path& path, float rotation,
                                                         float scale, EnvironmentFilter filter) {
  Image image = readImage(path, ImageTransfer::FromFile);
  if (image.width != 2 * image.height)
    throw InputError(path.string() + ": an environment map must be lat-long (width = 2 x height), got " +
                     std::to_string(image.width) + "x" + std::to_string(image.height));
  return std::make_shared<ImageEnvironment>(std::move(image), rotation, scale, filter);
}

Vec3 ImageEnvironment::mapFromWorld(const Vec3& d) const {
  return {cosRot_ * d.x() + sinRot_ * d.y(), -sinRot_ * d.x() + cosRot_ * d.y(), d.z()};
}
Vec3 ImageEnvironment::worldFromMap(const Vec3& d) const {
  return {cosRot_ * d.x() - sinRot_ * d.y(), sinRot_ * d.x() + cosRot_ * d.y(), d.z()};
}

RGB ImageEnvironment::lookup(const Vec2& uv) const {
  int w = image_.width, h = image_.height;
  auto texel = [&](int x, int y) { const float* p = image_.at(x, y); return RGB(p[0], p[1], p[2]); };
  if (filter_ == EnvironmentFilter::Nearest) {
    int x = std::clamp(int(uv.x() * float(w)), 0, w - 1), y = std::clamp(int(uv.y() * float(h)), 0, h - 1);
    return texel(x, y) * scale_;
  }
  float x = uv.x() * float(w) - 0.5f, y = uv.y() * float(h) - 0.5f;
  float fx = std::floor(x), fy = std::floor(y);
  float tx = x - fx, ty = y - fy;
  int x0 = int(fx), x1 = x0 + 1;  // fx is in [-1, w): wrap without divisions
  if (x0 < 0) x0 += w;
  if (x1 >= w) x1 -= w;
  int y0 = std::clamp(int(fy), 0, h - 1), y1 = std::clamp(int(fy) + 1, 0, h - 1);
  RGB c = (1 - ty) * ((1 - tx) * texel(x0, y0) + tx * texel(x1, y0)) +
          ty * ((1 - tx) * texel(x0, y1) + tx * texel(x1, y1));
  return c * scale_;
}

RGB ImageEnvironment::radiance(const Vec3& direction) const {
  return lookup(latLongFromDirection(mapFromWorld(direction)));
}

EnvironmentSample ImageEnvironment::sample(const Vec2& u) const {
  EnvironmentSample s;
  float pdfUv = 0;
  Vec2 uv = distribution_.sampleContinuous(u, &pdfUv);
  float sinTheta = std::sin(kPi * uv.y());
  if (!(pdfUv > 0) || !(sinTheta > 0)) return s;
  s.direction = worldFromMap(directionFromLatLong(uv));
  // Pdf and radiance recomputed from the direction (not from uv) so that a
  // direction that rounds onto a neighbouring pixel reports exactly what pdf() says.
  EnvironmentSample e = evaluate(s.direction);
  s.pdf = e.pdf;
  s.radiance = e.radiance;
  return s;
}

EnvironmentSample ImageEnvironment::evaluate(const Vec3& direction) const {
  Vec3 d = mapFromWorld(direction);
  Vec2 uv = latLongFromDirection(d);
  float sinTheta = std::sqrt(std::max(0.f, d.x() * d.x() + d.y() * d.y()));
  float pdf = sinTheta > 0 ? distribution_.pdf(uv) / (2 * kPi * kPi * sinTheta) : 0.f;
  return {direction, lookup(uv), pdf};
}

float ImageEnvironment::pdf(const Vec3& direction) const {
  Vec3 d = mapFromWorld(direction);
  float sinTheta = std::sqrt(std::max(0.f, d.x() * d.x() + d.y() * d.y()));
  if (!(sinTheta > 0)) return 0.f;
  return distribution_.pdf(latLongFromDirection(d)) / (2 * kPi * kPi * sinTheta);
}

Image makeSkyImage(const SkyParameters& sky) {
  int w = std::max(8, sky.width), h = w / 2;
  Image image(w, h);
  float el = sky.sunElevationDegrees * kPi / 180, az = sky.sunAzimuthDegrees * kPi / 180;
  Vec3 sun(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  float cosSun = std::cos(sky.sunAngularRadiusDegrees * kPi / 180);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      Vec3 d = directionFromLatLong(Vec2((float(x) + 0.5f) / float(w), (float(y) + 0.5f) / float(h)));
      RGB c;
      if (d.z() >= 0) {
        // Brighter toward the horizon and around the sun (a soft forward-scattering halo).
        float t = std::pow(1 - d.z(), 3.f);
        c = sky.zenith * (1 - t) + sky.horizon * t;
        float cs = std::max(0.f, d.dot(sun));
        c *= 1 + 2 * std::pow(cs, 8.f);
        if (d.dot(sun) >= cosSun) c = sky.sunRadiance;
      } else {
        c = sky.ground;
      }
      float* p = image.at(x, y);
      p[0] = c[0], p[1] = c[1], p[2] = c[2];
    }
  return image;
}

std::shared_ptr<ImageEnvironment> makeSkyEnvironment(const SkyParameters& sky, float rotation) {
  return std::make_shared<ImageEnvironment>(makeSkyImage(sky), rotation, 1.f, EnvironmentFilter::Bilinear);
}

}  // namespace dome::render
