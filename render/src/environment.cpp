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
  buildSurfaceSampling(values);
  texels_.resize(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float* p = image_.at(x, y);
      float pdfUv = distribution_.pdf(Vec2((float(x) + 0.5f) / float(w), (float(y) + 0.5f) / float(h)));
      texels_[size_t(y) * w + x] = {p[0] * scale_, p[1] * scale_, p[2] * scale_, pdfUv / (2 * kPi * kPi)};
    }
}

namespace {

// Octahedral map of unit vectors onto [0, 1]^2 (continuous over the sphere).
Vec2 octahedralFromDirection(const Vec3& n) {
  Vec3 p = n / (std::abs(n.x()) + std::abs(n.y()) + std::abs(n.z()));
  float x = p.x(), y = p.y();
  if (p.z() < 0) {
    x = (1 - std::abs(p.y())) * std::copysign(1.f, p.x());
    y = (1 - std::abs(p.x())) * std::copysign(1.f, p.y());
  }
  return {0.5f * (x + 1), 0.5f * (y + 1)};
}

Vec3 directionFromOctahedral(const Vec2& a) {
  float x = 2 * a.x() - 1, y = 2 * a.y() - 1;
  float z = 1 - std::abs(x) - std::abs(y);
  if (z < 0) {
    float ox = x;
    x = (1 - std::abs(y)) * std::copysign(1.f, ox);
    y = (1 - std::abs(ox)) * std::copysign(1.f, y);
  }
  return Vec3(x, y, z).normalized();
}

double angleBetween(const Vec3& a, const Vec3& b) {
  return std::atan2(double(a.cross(b).norm()), double(a.dot(b)));
}

// Centre direction and angular radius (largest angle from the centre, over a
// dense grid of the region including its edges, plus a margin) of a region
// given as a map from [0, 1]^2 to directions.
template <typename F>
std::pair<Vec3, double> regionBound(F&& direction) {
  Vec3 c = direction(Vec2(0.5f, 0.5f));
  const int n = 16;
  double r = 0;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) r = std::max(r, angleBetween(c, direction(Vec2(float(i) / n, float(j) / n))));
  // Between grid points the angle can exceed the sampled maximum by at most
  // half a grid step's arc; the margin covers it.
  return {c, r + 0.02};
}

// Exact inversion of a CDF of n cells (cdf[0] = 0, cdf[n] = 1) at u in [0, 1):
// the last cell whose start is <= u (so empty cells are never chosen); *x is
// the continuous position over the n cells, in [0, 1).
int invertCdf(const float* cdf, int n, float u, float* x) {
  int i = int(std::upper_bound(cdf, cdf + n + 1, u) - cdf) - 1;
  i = std::clamp(i, 0, n - 1);
  float width = cdf[i + 1] - cdf[i];
  float du = width > 0 ? std::clamp((u - cdf[i]) / width, 0.f, std::nextafter(1.f, 0.f)) : 0.5f;
  *x = std::min((float(i) + du) / float(n), std::nextafter(1.f, 0.f));
  return i;
}

}  // namespace

void ImageEnvironment::buildSurfaceSampling(const std::vector<float>& values) {
  const int w = image_.width, h = image_.height;
  blocksU_ = std::min(32, w), blocksV_ = std::min(16, h);
  normalBins_ = 16;
  blockX0_.resize(size_t(blocksU_) + 1), blockY0_.resize(size_t(blocksV_) + 1);
  for (int i = 0; i <= blocksU_; ++i) blockX0_[size_t(i)] = int(int64_t(i) * w / blocksU_);
  for (int i = 0; i <= blocksV_; ++i) blockY0_[size_t(i)] = int(int64_t(i) * h / blocksV_);
  blockOfX_.resize(size_t(w)), blockOfY_.resize(size_t(h));
  for (int b = 0; b < blocksU_; ++b)
    for (int x = blockX0_[size_t(b)]; x < blockX0_[size_t(b) + 1]; ++x) blockOfX_[size_t(x)] = b;
  for (int b = 0; b < blocksV_; ++b)
    for (int y = blockY0_[size_t(b)]; y < blockY0_[size_t(b) + 1]; ++y) blockOfY_[size_t(y)] = b;

  const int blocks = blocksU_ * blocksV_;
  std::vector<double> mass(static_cast<size_t>(blocks), 0.0);
  std::vector<Vec3> blockCentre(static_cast<size_t>(blocks));
  std::vector<double> blockRadius(static_cast<size_t>(blocks));
  blockCdf_.clear();
  blockCdfOffset_.assign(static_cast<size_t>(blocks), 0);
  auto appendCdf = [&](const std::vector<double>& f) {
    double total = 0;
    for (double x : f) total += x;
    double acc = 0;
    blockCdf_.push_back(0.f);
    for (size_t i = 0; i < f.size(); ++i) {
      acc += f[i];
      blockCdf_.push_back(i + 1 == f.size() ? 1.f : float(total > 0 ? acc / total : double(i + 1) / double(f.size())));
    }
  };
  for (int by = 0; by < blocksV_; ++by)
    for (int bx = 0; bx < blocksU_; ++bx) {
      int x0 = blockX0_[size_t(bx)], x1 = blockX0_[size_t(bx) + 1], y0 = blockY0_[size_t(by)], y1 = blockY0_[size_t(by) + 1];
      size_t b = size_t(by) * blocksU_ + bx;
      blockCdfOffset_[b] = blockCdf_.size();
      std::vector<double> rows(size_t(y1 - y0), 0.0);
      std::vector<std::vector<double>> pixels(size_t(y1 - y0));
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          float f = values[size_t(y) * w + x];
          f = std::isfinite(f) ? std::max(0.f, f) : 0.f;  // as Distribution1D keeps it
          pixels[size_t(y - y0)].push_back(f);
          rows[size_t(y - y0)] += f;
        }
      double m = 0;
      for (double r : rows) m += r;
      mass[b] = m;
      appendCdf(rows);
      for (const auto& row : pixels) appendCdf(row);
      auto [c, r] = regionBound([&](const Vec2& t) {
        return directionFromLatLong(Vec2((float(x0) + t.x() * float(x1 - x0)) / float(w),
                                         (float(y0) + t.y() * float(y1 - y0)) / float(h)));
      });
      blockCentre[b] = c, blockRadius[b] = r;
    }

  // pdf_uv of the plain distribution is v / integral; for a surface in bin k
  // it is C v w h / S_k (S_k = sum_b mass_b C_kb): the ratio is the factor.
  const double plainNorm = double(distribution_.integral()) * double(w) * double(h);
  const int bins = normalBins_ * normalBins_;
  binBlocks_.clear();
  binBlocks_.reserve(size_t(bins));
  binFactor_.assign(size_t(bins) * blocks, 0.f);
  binLit_.assign(size_t(bins), false);
  std::vector<float> weights(static_cast<size_t>(blocks));
  std::vector<double> cosBound(static_cast<size_t>(blocks));
  for (int k = 0; k < bins; ++k) {
    int bu = k % normalBins_, bv = k / normalBins_;
    auto [c, r] = regionBound([&](const Vec2& t) {
      return directionFromOctahedral(Vec2((float(bu) + t.x()) / float(normalBins_), (float(bv) + t.y()) / float(normalBins_)));
    });
    double sum = 0;
    for (int b = 0; b < blocks; ++b) {
      double a = angleBetween(c, blockCentre[size_t(b)]) - r - blockRadius[size_t(b)];
      cosBound[size_t(b)] = a <= 0 ? 1.0 : (a >= M_PI / 2 ? 0.0 : std::cos(a));
      weights[size_t(b)] = float(mass[size_t(b)] * cosBound[size_t(b)]);
      sum += double(weights[size_t(b)]);
    }
    binBlocks_.emplace_back(weights);
    if (sum > 0 && plainNorm > 0) {
      binLit_[size_t(k)] = true;
      for (int b = 0; b < blocks; ++b)
        binFactor_[size_t(k) * blocks + b] = float(cosBound[size_t(b)] * plainNorm / sum);
    }
  }
}

int ImageEnvironment::normalBin(const Vec3& mapNormal) const {
  Vec2 a = octahedralFromDirection(mapNormal);
  int i = std::clamp(int(a.x() * float(normalBins_)), 0, normalBins_ - 1);
  int j = std::clamp(int(a.y() * float(normalBins_)), 0, normalBins_ - 1);
  return j * normalBins_ + i;
}

EnvironmentSample ImageEnvironment::sampleForSurface(const Vec2& u, const Vec3& n) const {
  EnvironmentSample s;
  int k = normalBin(mapFromWorld(n));
  if (!binLit_[size_t(k)]) return s;
  const Distribution1D& bins = binBlocks_[size_t(k)];
  int b;
  float x = bins.sampleContinuous(u.y(), nullptr, &b);
  // The number's position within the chosen block's share, reused for the row.
  float ur = std::clamp(x * float(bins.count()) - float(b), 0.f, std::nextafter(1.f, 0.f));
  int bx = b % blocksU_, by = b / blocksU_;
  int x0 = blockX0_[size_t(bx)], x1 = blockX0_[size_t(bx) + 1], y0 = blockY0_[size_t(by)], y1 = blockY0_[size_t(by) + 1];
  int bw = x1 - x0, bh = y1 - y0;
  const float* rowCdf = blockCdf_.data() + blockCdfOffset_[size_t(b)];
  float ty, tx;
  int row = invertCdf(rowCdf, bh, ur, &ty);
  invertCdf(rowCdf + (bh + 1) + size_t(row) * (bw + 1), bw, u.x(), &tx);
  Vec2 uv((float(x0) + tx * float(bw)) / float(image_.width), (float(y0) + ty * float(bh)) / float(image_.height));
  if (!(std::sin(kPi * uv.y()) > 0)) return s;
  s.direction = worldFromMap(directionFromLatLong(uv));
  // As in sample(): pdf and radiance from the direction itself.
  EnvironmentSample e = evaluateForSurface(s.direction, n);
  s.pdf = e.pdf;
  s.radiance = e.radiance;
  return s;
}

EnvironmentSample ImageEnvironment::evaluateForSurface(const Vec3& direction, const Vec3& n) const {
  Vec3 d = mapFromWorld(direction);
  Vec2 uv = latLongFromDirection(d);
  float sinTheta = std::sqrt(std::max(0.f, d.x() * d.x() + d.y() * d.y()));
  float pdfTexel;
  RGB L = lookupTexels(uv, &pdfTexel);
  int w = image_.width, h = image_.height;
  int px = std::clamp(int(uv.x() * float(w)), 0, w - 1), py = std::clamp(int(uv.y() * float(h)), 0, h - 1);
  int b = blockOfY_[size_t(py)] * blocksU_ + blockOfX_[size_t(px)];
  float factor = binFactor_[size_t(normalBin(mapFromWorld(n))) * size_t(blocksU_ * blocksV_) + size_t(b)];
  return {direction, L, sinTheta > 0 ? pdfTexel * factor / sinTheta : 0.f};
}

float ImageEnvironment::pdfForSurface(const Vec3& direction, const Vec3& n) const {
  return evaluateForSurface(direction, n).pdf;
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

RGB ImageEnvironment::lookupTexels(const Vec2& uv, float* pdf) const {
  const int w = image_.width, h = image_.height;
  auto rgb = [](const Texel& t) { return RGB(t.r, t.g, t.b); };
  // The pixel holding uv: its density is the sampling distribution's (piecewise constant).
  int px = std::clamp(int(uv.x() * float(w)), 0, w - 1), py = std::clamp(int(uv.y() * float(h)), 0, h - 1);
  if (pdf) *pdf = texel(px, py).pdf;
  if (filter_ == EnvironmentFilter::Nearest) return rgb(texel(px, py));
  float x = uv.x() * float(w) - 0.5f, y = uv.y() * float(h) - 0.5f;
  float fx = std::floor(x), fy = std::floor(y);
  float tx = x - fx, ty = y - fy;
  int x0 = int(fx), x1 = x0 + 1;  // fx is in [-1, w): wrap without divisions
  if (x0 < 0) x0 += w;
  if (x1 >= w) x1 -= w;
  int y0 = std::clamp(int(fy), 0, h - 1), y1 = std::clamp(int(fy) + 1, 0, h - 1);
  return (1 - ty) * ((1 - tx) * rgb(texel(x0, y0)) + tx * rgb(texel(x1, y0))) +
         ty * ((1 - tx) * rgb(texel(x0, y1)) + tx * rgb(texel(x1, y1)));
}

RGB ImageEnvironment::lookup(const Vec2& uv) const { return lookupTexels(uv, nullptr); }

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
  float pdfTexel;
  RGB L = lookupTexels(uv, &pdfTexel);
  return {direction, L, sinTheta > 0 ? pdfTexel / sinTheta : 0.f};
}

float ImageEnvironment::pdf(const Vec3& direction) const {
  Vec3 d = mapFromWorld(direction);
  float sinTheta = std::sqrt(std::max(0.f, d.x() * d.x() + d.y() * d.y()));
  if (!(sinTheta > 0)) return 0.f;
  Vec2 uv = latLongFromDirection(d);
  int w = image_.width, h = image_.height;
  return texel(std::clamp(int(uv.x() * float(w)), 0, w - 1), std::clamp(int(uv.y() * float(h)), 0, h - 1)).pdf / sinTheta;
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
