#include "dome/btf/measurement.h"

#include "dome/btf/btf_file.h"
#include "dome/btf/hemisphere.h"
#include "dome/datasets/error.h"
#include "dome/datasets/parallel_error.h"
#include "dome/datasets/ray_caster.h"

#include <Eigen/Dense>
#include <array>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace dome::btf {
namespace {

// Orthonormal frame of a texel: z = n, x = t made orthogonal to n.
struct TexelFrame {
  Eigen::Vector3f x, y, z;
  Eigen::Vector3f world(const Eigen::Vector3f& local) const { return x * local.x() + y * local.y() + z * local.z(); }
};
TexelFrame frameOf(const Eigen::Vector3f& n, const Eigen::Vector3f& t) {
  TexelFrame f;
  f.z = n.normalized();
  Eigen::Vector3f x = t - t.dot(f.z) * f.z;
  if (x.squaredNorm() < 1e-12f) x = std::abs(f.z.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
  f.x = (x - x.dot(f.z) * f.z).normalized();
  f.y = f.z.cross(f.x);
  return f;
}

// Up to three measured directions and their weights for one common direction.
struct Blend {
  uint16_t index[3] = {0, 0, 0};
  float weight[3] = {0, 0, 0};
  bool valid = false;  // false: no measurement near enough (the entry is missing)
};

constexpr float kMaxExtrapolation = 0.25f;

// Barycentric weights of world direction w over the rig's triangulation,
// recomputed with the directions actually seen from the texel (parallax).
Blend blendFor(const HemisphereTriangulation& triangulation, const std::vector<Eigen::Vector3f>& fromTexel,
               const Eigen::Vector3f& w, const MeasurementOptions& options) {
  Blend blend;
  if (w.z() <= 0) return blend;  // below the dome's horizon: nothing measured there
  DirectionWeights dw = triangulation.weights(w);
  Eigen::Matrix3f D;
  for (int k = 0; k < 3; ++k) D.col(k) = fromTexel[size_t(dw.index[size_t(k)])];
  Eigen::Vector3f cone = D.colPivHouseholderQr().solve(w);
  if (!cone.allFinite()) cone = Eigen::Vector3f(dw.weight[0], dw.weight[1], dw.weight[2]);
  // Seen from the texel, w may fall just outside the triangle the rig's
  // centre puts it in (parallax, or beyond the last ring): extrapolate
  // linearly a little way, which keeps linear functions of the direction
  // (such as cos theta) exact, and clamp beyond that.
  if (cone.minCoeff() < -kMaxExtrapolation) cone = cone.cwiseMax(0.f);
  float sum = cone.sum();
  if (!(sum > 0)) return blend;
  cone /= sum;
  float nearest = -1;
  for (int k = 0; k < 3; ++k) nearest = std::max(nearest, w.dot(D.col(k)));
  if (std::acos(std::clamp(nearest, -1.f, 1.f)) > options.maxGapDeg * float(M_PI) / 180.f) return blend;
  float kept = 0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(cone[k]) < options.minWeight) cone[k] = 0;
    kept += cone[k];
  }
  for (int k = 0; k < 3; ++k) {
    blend.index[k] = uint16_t(dw.index[size_t(k)]);
    blend.weight[k] = cone[k] / kept;
  }
  blend.valid = true;
  return blend;
}

// Catmull-Rom (a = -0.5) weights of the 4 samples around fraction t.
inline void catmullRomWeights(float t, float w[4]) {
  const float t2 = t * t, t3 = t2 * t;
  w[0] = -0.5f * t3 + t2 - 0.5f * t;
  w[1] = 1.5f * t3 - 2.5f * t2 + 1.f;
  w[2] = -1.5f * t3 + 2.f * t2 + 0.5f * t;
  w[3] = 0.5f * t3 - 0.5f * t2;
}

// The image at a sub-pixel position (pixel centres at integers, the capture
// spec's convention), by Catmull-Rom interpolation clamped to the range of
// the 2 x 2 pixels around it: sharper than bilinear (each texel's value
// passes through several resamplings before it is rendered, and bilinear
// sampling alone cost about 1.2 dB on a checker seen by Cycles), without
// the cubic's overshoot at edges.
float sampleChannel(const Image& image, const Eigen::Vector2d& pixel, int c) {
  const double x = std::clamp(pixel.x(), 0.0, double(image.width - 1)), y = std::clamp(pixel.y(), 0.0, double(image.height - 1));
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  float wx[4], wy[4];
  catmullRomWeights(float(x - x0), wx);
  catmullRomWeights(float(y - y0), wy);
  float sum = 0, lo = INFINITY, hi = -INFINITY;
  for (int j = 0; j < 4; ++j) {
    const int yy = std::clamp(y0 - 1 + j, 0, image.height - 1);
    float row = 0;
    for (int i = 0; i < 4; ++i) {
      const float v = image.at(std::clamp(x0 - 1 + i, 0, image.width - 1), yy)[c];
      row += wx[i] * v;
      if ((i == 1 || i == 2) && (j == 1 || j == 2)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
    sum += wy[j] * row;
  }
  return std::clamp(sum, lo, hi);
}

// Every camera's (or light's) direction from `centre`, indexed as the rig's.
std::vector<Eigen::Vector3f> rigDirections(const Rig& rig, bool cameras, const Eigen::Vector3d& centre) {
  std::vector<Eigen::Vector3f> out;
  if (cameras)
    for (const Camera& c : rig.cameras) out.push_back((c.center() - centre).normalized().cast<float>());
  else
    for (const Light& l : rig.lights)
      out.push_back(l.type == Light::Type::Point ? Eigen::Vector3f((l.position - centre).normalized().cast<float>())
                                                 : l.direction.normalized().cast<float>());
  return out;
}

// Everything the passes share.
struct Context {
  const Capture& capture;
  const TexelSurface& surface;
  const MeasurementOptions& options;
  MeasurementPlan plan;
  HemisphereTriangulation cameraTriangulation, lightTriangulation;
  RayCaster caster;
  std::vector<uint32_t> texels;  // covered texels, in atlas order
  size_t nCameras, nLights, nTargetLights, nTargetViews;
};

// One pass: covered texels [first, first + count) of ctx.texels, measured
// over every camera's images, then resampled onto the common views.
class Pass {
 public:
  Pass(const Context& ctx, size_t first, size_t count) : c_(ctx), first_(first), n_(count) {
    lit_.assign(n_ * c_.nLights, 0);
    lightBlends_.resize(n_ * c_.nTargetLights);
    buffer_.assign(n_ * c_.nCameras * c_.nTargetLights * 3, 0);
    rowBytes_ = (c_.nCameras * c_.nTargetLights + 7) / 8;
    presentBits_.assign(n_ * rowBytes_, 0);
    seen_.assign(n_ * c_.nCameras, 0);
  }

  // Which lights reach each texel, and each common light's blend.
  void light() {
    const Rig& rig = c_.capture.rig;
    FirstError error;
    #pragma omp parallel for schedule(dynamic, 64)
    for (long i = 0; i < long(n_); ++i) error.run([&] {
      size_t t = texel(size_t(i));
      const Eigen::Vector3f p = c_.surface.position(t);
      TexelFrame f = frameOf(c_.surface.normal(t), c_.surface.tangent(t));
      Eigen::Vector3f origin = p + c_.options.rayOffset * f.z;
      std::vector<Eigen::Vector3f> fromTexel(c_.nLights);
      for (size_t l = 0; l < c_.nLights; ++l) {
        const Light& light = rig.lights[l];
        Eigen::Vector3f d;
        float dist = std::numeric_limits<float>::infinity();
        if (light.type == Light::Type::Point) {
          d = light.position.cast<float>() - p;
          dist = d.norm();
          d /= dist;
        } else {
          d = light.direction.normalized().cast<float>();
        }
        fromTexel[l] = d;
        lit_[size_t(i) * c_.nLights + l] = d.dot(f.z) > 0 && !c_.caster.occluded(origin, d, 0.f, dist);
      }
      for (size_t k = 0; k < c_.nTargetLights; ++k)
        lightBlends_[size_t(i) * c_.nTargetLights + k] =
            blendFor(c_.lightTriangulation, fromTexel, f.world(c_.options.lights.directions[k]), c_.options);
    });
    error.rethrow();
  }

  // Camera c: its images, a group of lights at a time, sampled at every
  // texel it sees, then interpolated over the lights onto the common ones.
  void measureCamera(size_t c, std::vector<uint8_t>& imageExists, size_t& imagesRead) {
    const Rig& rig = c_.capture.rig;
    const Camera& camera = rig.cameras[c];
    // Where each texel falls in this camera's images (seen texels only).
    std::vector<Eigen::Vector2d> pixel(n_);
    FirstError error;
    #pragma omp parallel for schedule(dynamic, 64)
    for (long i = 0; i < long(n_); ++i) error.run([&] {
      size_t t = texel(size_t(i));
      const Eigen::Vector3f p = c_.surface.position(t);
      Eigen::Vector3f nrm = c_.surface.normal(t).normalized();
      Eigen::Vector3f toEye = camera.center().cast<float>() - p;
      float dist = toEye.norm();
      if (toEye.dot(nrm) <= 0) return;
      auto px = projectToPixel(camera, p.cast<double>());
      if (!px || px->x() < -0.5 || px->y() < -0.5 || px->x() > camera.width - 0.5 || px->y() > camera.height - 0.5)
        return;
      if (c_.caster.occluded(p + c_.options.rayOffset * nrm, toEye / dist, 0.f, dist)) return;
      seen_[size_t(i) * c_.nCameras + c] = 1;
      pixel[size_t(i)] = *px;
    });
    error.rethrow();
    // Raw reflectance per (texel, light); NaN where the light does not count
    // (no image, not lit, not seen).
    std::vector<float> raw(n_ * c_.nLights * 3, std::numeric_limits<float>::quiet_NaN());
    const size_t group = std::max<size_t>(1, c_.plan.lightsPerGroup);
    for (size_t l0 = 0; l0 < c_.nLights; l0 += group) {
      const size_t l1 = std::min(c_.nLights, l0 + group);
      std::vector<Image> images(l1 - l0);
      #pragma omp parallel for schedule(dynamic, 1) reduction(+ : imagesRead)
      for (size_t l = l0; l < l1; ++l) error.run([&] {
        if (!c_.capture.hasImage(camera.id, rig.lights[l].id)) return;
        images[l - l0] = c_.capture.loadImage(camera.id, rig.lights[l].id);
        if (c_.options.sharpenSigmaPx > 0) sharpenImage(images[l - l0], c_.options.sharpenSigmaPx, c_.options.sharpenAmount);
        imageExists[c * c_.nLights + l] = 1;
        ++imagesRead;
      });
      error.rethrow();
      #pragma omp parallel for schedule(dynamic, 64)
      for (long i = 0; i < long(n_); ++i) {
        if (!seen_[size_t(i) * c_.nCameras + c]) continue;
        const Eigen::Vector3f p = c_.surface.position(texel(size_t(i)));
        for (size_t l = l0; l < l1; ++l) {
          if (images[l - l0].empty() || !lit_[size_t(i) * c_.nLights + l]) continue;
          const Light& light = rig.lights[l];
          Eigen::Vector3f scale;
          if (light.type == Light::Type::Point) {
            float d2 = (light.position.cast<float>() - p).squaredNorm();
            scale = (d2 / light.intensity.cast<float>().array()).matrix();
          } else {
            scale = (1.f / light.irradiance.cast<float>().array()).matrix();
          }
          float* out = &raw[(size_t(i) * c_.nLights + l) * 3];
          for (int ch = 0; ch < 3; ++ch) out[ch] = sampleChannel(images[l - l0], pixel[size_t(i)], ch) * scale[ch];
        }
      }
    }
    #pragma omp parallel for schedule(dynamic, 64)
    for (long i = 0; i < long(n_); ++i) {
      if (!seen_[size_t(i) * c_.nCameras + c]) continue;
      const float* values = &raw[size_t(i) * c_.nLights * 3];
      for (size_t k = 0; k < c_.nTargetLights; ++k) {
        const Blend& b = lightBlends_[size_t(i) * c_.nTargetLights + k];
        if (!b.valid) continue;
        Eigen::Vector3f v = Eigen::Vector3f::Zero();
        bool ok = true;
        for (int j = 0; j < 3 && ok; ++j) {
          if (b.weight[j] == 0) continue;
          const float* s = values + 3 * b.index[j];
          ok = !std::isnan(s[0]);
          if (ok) v += b.weight[j] * Eigen::Vector3f(s[0], s[1], s[2]);
        }
        if (!ok) continue;
        size_t e = (size_t(i) * c_.nCameras + c) * c_.nTargetLights + k, bit = c * c_.nTargetLights + k;
        for (int ch = 0; ch < 3; ++ch) buffer_[3 * e + size_t(ch)] = floatToHalf(v[ch]);
        presentBits_[size_t(i) * rowBytes_ + bit / 8] |= uint8_t(1u << (bit % 8));
      }
    }
  }

  // Interpolation over the cameras onto the common views of atlas texels
  // [atlasFirst, atlasFirst + count) (this pass's covered texels and the
  // empty ones between them) into `part`; passIndex[t - atlasBase] is atlas
  // texel t's index in this pass, or -1 for an empty texel.
  void resampleViews(size_t atlasFirst, size_t count, const std::vector<size_t>& passIndex, size_t atlasBase, Btf& part,
                     const std::vector<uint8_t>& imageExists, size_t& missingEntries, size_t& complete,
                     std::array<size_t, kMissingReasonCount>& byReason) const {
    const Rig& rig = c_.capture.rig;
    const size_t entries = c_.nTargetViews * c_.nTargetLights;
    part.missing.assign(count * entries, uint8_t(MissingReason::Uncovered));  // empty texels: no camera sees them
    std::array<size_t, kMissingReasonCount> partReasons{};
    size_t partMissing = 0, partComplete = 0;
    #pragma omp parallel for schedule(dynamic, 16) reduction(+ : partMissing, partComplete)
    for (long local = 0; local < long(count); ++local) {
      size_t t = atlasFirst + size_t(local), i = passIndex[t - atlasBase];
      if (i == size_t(-1)) continue;
      std::array<size_t, kMissingReasonCount> reasons{};
      const Eigen::Vector3f p = c_.surface.position(t);
      TexelFrame f = frameOf(c_.surface.normal(t), c_.surface.tangent(t));
      std::vector<Eigen::Vector3f> fromTexel(c_.nCameras);
      for (size_t c = 0; c < c_.nCameras; ++c) fromTexel[c] = (rig.cameras[c].center().cast<float>() - p).normalized();
      size_t missingHere = 0;
      for (size_t v = 0; v < c_.nTargetViews; ++v) {
        Blend b = blendFor(c_.cameraTriangulation, fromTexel, f.world(c_.options.views.directions[v]), c_.options);
        for (size_t k = 0; k < c_.nTargetLights; ++k) {
          Eigen::Vector3f value = Eigen::Vector3f::Zero();
          bool ok = b.valid;
          for (int j = 0; j < 3 && ok; ++j) {
            if (b.weight[j] == 0) continue;
            size_t e = (i * c_.nCameras + b.index[j]) * c_.nTargetLights + k;
            ok = isPresent(i, size_t(b.index[j]) * c_.nTargetLights + k);
            if (ok)
              for (int ch = 0; ch < 3; ++ch) value[ch] += b.weight[j] * halfToFloat(buffer_[3 * e + size_t(ch)]);
          }
          uint8_t& mask = part.missing[part.entryIndex(size_t(local), v, k)];
          if (ok) {
            part.setRgb(size_t(local), v, k, value);
            mask = 0;
          } else {
            const MissingReason reason = reasonOf(i, b, k, imageExists);
            mask = uint8_t(reason);
            ++reasons[size_t(reason)];
            ++missingHere;
          }
        }
      }
      partMissing += missingHere;
      partComplete += missingHere == 0;
      #pragma omp critical(dome_measurement_reasons)
      for (size_t r = 0; r < reasons.size(); ++r) partReasons[r] += reasons[r];
    }
    missingEntries += partMissing;
    complete += partComplete;
    for (size_t r = 0; r < byReason.size(); ++r) byReason[r] += partReasons[r];
  }

  size_t bufferBytes() const { return buffer_.size() * sizeof(uint16_t) + presentBits_.size(); }

 private:
  size_t texel(size_t i) const { return c_.texels[first_ + i]; }
  bool isPresent(size_t i, size_t bit) const { return (presentBits_[i * rowBytes_ + bit / 8] >> (bit % 8)) & 1; }

  // Why entry (view blend vb, common light k) of pass texel i is missing: the
  // first of the reasons (btf.h's order) that holds for any camera of the
  // view blend whose light-interpolated value is absent.
  MissingReason reasonOf(size_t i, const Blend& vb, size_t k, const std::vector<uint8_t>& imageExists) const {
    const Blend& lb = lightBlends_[i * c_.nTargetLights + k];
    if (!vb.valid || !lb.valid) return MissingReason::Uncovered;
    bool occluded = false, shadowed = false, noImage = false;
    for (int j = 0; j < 3; ++j) {
      const size_t c = size_t(vb.index[j]);
      if (vb.weight[j] == 0 || isPresent(i, c * c_.nTargetLights + k)) continue;
      if (!seen_[i * c_.nCameras + c]) {
        occluded = true;
        continue;
      }
      for (int jl = 0; jl < 3; ++jl) {
        if (lb.weight[jl] == 0) continue;
        const size_t l = size_t(lb.index[jl]);
        shadowed |= !lit_[i * c_.nLights + l];
        noImage |= !imageExists[c * c_.nLights + l];
      }
    }
    return occluded ? MissingReason::Occluded
                    : shadowed ? MissingReason::Shadowed : noImage ? MissingReason::NoImage : MissingReason::Unspecified;
  }

  const Context& c_;
  size_t first_, n_, rowBytes_ = 0;
  std::vector<uint8_t> lit_, presentBits_, seen_;
  std::vector<Blend> lightBlends_;
  std::vector<uint16_t> buffer_;
};

}  // namespace

void sharpenImage(Image& image, float sigmaPx, float amount) {
  if (!(sigmaPx > 0) || image.empty()) return;
  const int r = std::max(1, int(std::ceil(3 * sigmaPx)));
  std::vector<float> kernel(size_t(2 * r + 1));
  float sum = 0;
  for (int i = -r; i <= r; ++i) sum += kernel[size_t(i + r)] = std::exp(-0.5f * float(i * i) / (sigmaPx * sigmaPx));
  for (float& k : kernel) k /= sum;
  const int w = image.width, h = image.height;
  // Separable blur with the edge pixels repeated.
  std::vector<float> tmp(image.pixels.size()), blur(image.pixels.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        float v = 0;
        for (int i = -r; i <= r; ++i) v += kernel[size_t(i + r)] * image.at(std::clamp(x + i, 0, w - 1), y)[c];
        tmp[(size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c)] = v;
      }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        float v = 0;
        for (int i = -r; i <= r; ++i)
          v += kernel[size_t(i + r)] * tmp[(size_t(std::clamp(y + i, 0, h - 1)) * size_t(w) + size_t(x)) * 3 + size_t(c)];
        blur[(size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c)] = v;
      }
  for (size_t i = 0; i < image.pixels.size(); ++i)
    image.pixels[i] = std::max(0.f, image.pixels[i] + amount * (image.pixels[i] - blur[i]));
}

MeasurementPlan planMeasurement(const Rig& rig, size_t coveredTexels, const MeasurementOptions& options) {
  // Fewer texels per pass than this would read every image again for too little.
  constexpr size_t kMinTexelsPerPass = 16;
  const size_t nCameras = rig.cameras.size(), nLights = rig.lights.size();
  const size_t nTL = options.lights.size(), entries = nTL * options.views.size();
  MeasurementPlan plan;
  plan.coveredTexels = coveredTexels;
  plan.bytesPerTexel = nCameras * nTL * 3 * sizeof(uint16_t) + (nCameras * nTL + 7) / 8 + nLights +
                       nTL * sizeof(Blend) + nCameras + nLights * 3 * sizeof(float) + sizeof(Eigen::Vector2d);
  size_t imageBytes = 0;  // the largest image of the rig, as float RGB
  for (const Camera& c : rig.cameras) imageBytes = std::max(imageBytes, size_t(c.width) * size_t(c.height) * 3 * sizeof(float));
  const size_t budget = options.memoryBytes;
  const size_t perOutputTexel = entries * 7 + 1;  // half RGB + mask byte
  plan.outputBytes = std::min<size_t>(size_t(256) << 20, budget ? budget / 8 : size_t(256) << 20);
  plan.outputBytes = std::max(plan.outputBytes, perOutputTexel);
  // Decoding holds one image per thread beside the group.
  const size_t decoding = size_t(std::max(1, omp_get_max_threads())) * imageBytes;
  auto peak = [&](size_t lights, size_t texels) {
    return plan.outputBytes + decoding + lights * imageBytes + texels * plan.bytesPerTexel;
  };
  plan.lightsPerGroup = nLights;
  plan.texelsPerPass = std::max<size_t>(1, coveredTexels);
  if (budget > 0 && peak(nLights, coveredTexels) > budget) {
    // Fewer images at a time costs nothing but smaller batches; fewer texels
    // per pass costs a re-read of every image. So images go first.
    size_t groupBudget = budget / 8;
    plan.lightsPerGroup = std::clamp<size_t>(groupBudget / std::max<size_t>(1, imageBytes), 1, nLights);
    const size_t fixed = peak(plan.lightsPerGroup, 0);
    const size_t minimum = std::min<size_t>(std::max<size_t>(1, coveredTexels), kMinTexelsPerPass);
    if (fixed + minimum * plan.bytesPerTexel > budget) {
      char message[512];
      std::snprintf(message, sizeof message,
                    "BTF measurement of %zu covered texels at %zu x %zu common directions needs at least %.2f GB "
                    "(%.1f KB per texel and pass, %zu images of %.1f MB at a time), more than the memory budget of "
                    "%.2f GB: raise --memory, or use fewer texels (--texel-size) or directions",
                    coveredTexels, options.views.size(), nTL, double(fixed + minimum * plan.bytesPerTexel) / 1e9,
                    double(plan.bytesPerTexel) / 1e3, plan.lightsPerGroup, double(imageBytes) / 1e6, double(budget) / 1e9);
      throw InputError(message);
    }
    plan.texelsPerPass = std::min(std::max<size_t>(1, coveredTexels), (budget - fixed) / plan.bytesPerTexel);
  }
  plan.passes = coveredTexels == 0 ? 1 : (coveredTexels + plan.texelsPerPass - 1) / plan.texelsPerPass;
  plan.peakBytes = peak(plan.lightsPerGroup, std::min(plan.texelsPerPass, coveredTexels));
  return plan;
}

size_t coveredTexelCount(const TexelSurface& surface) {
  size_t n = 0;
  for (size_t t = 0; t < surface.size(); ++t) n += surface.kindOf(t) != TexelKind::Empty;
  return n;
}

void measureBtfStreaming(const Capture& capture, const TriangleMesh& hull, const TexelSurface& surface,
                         const MeasurementOptions& options, const BtfChunkSink& sink, MeasurementReport* report,
                         ProgressBar* progress) {
  auto start = std::chrono::steady_clock::now();
  const Rig& rig = capture.rig;
  const size_t nTexels = surface.size(), nCameras = rig.cameras.size(), nLights = rig.lights.size();
  if (surface.px.size() != nTexels || surface.nx.size() != nTexels || surface.tx.size() != nTexels ||
      surface.kind.size() != nTexels)
    throw std::invalid_argument("measureBtf: texel surface arrays do not match the atlas size");
  if (nCameras == 0 || nLights == 0) throw InputError(capture.folder.string() + ": the rig has no cameras or no lights");
  if (nCameras > 65535 || nLights > 65535) throw InputError("measureBtf: at most 65535 cameras and lights");
  for (const Eigen::Vector3f& p : hull.positions)
    if (!p.allFinite()) throw InputError("measureBtf: the hull has a vertex that is not finite");

  // The rig's directions seen from the object's centre give the triangulations.
  Eigen::Vector3d centre = boundingBox(hull).center().cast<double>();
  Context ctx{capture, surface, options, MeasurementPlan{}, {}, {}, RayCaster(hull), {},
              nCameras, nLights, options.lights.size(), options.views.size()};
  try {
    ctx.cameraTriangulation = HemisphereTriangulation(rigDirections(rig, true, centre));
    ctx.lightTriangulation = HemisphereTriangulation(rigDirections(rig, false, centre));
  } catch (const std::invalid_argument& e) {
    throw InputError(capture.folder.string() + "/rig.json: the rig's directions cannot be triangulated over the "
                     "hemisphere (" + e.what() + "); BTF measurement needs a dome of cameras and lights above the object");
  }
  for (size_t t = 0; t < nTexels; ++t)
    if (surface.kindOf(t) != TexelKind::Empty) ctx.texels.push_back(uint32_t(t));
  const size_t n = ctx.texels.size();
  ctx.plan = planMeasurement(rig, n, options);
  const MeasurementPlan& plan = ctx.plan;

  const size_t entries = ctx.nTargetViews * ctx.nTargetLights;
  const size_t outputChunk = std::max<size_t>(1, plan.outputBytes / (entries * 7 + 1));
  std::vector<uint8_t> imageExists(nCameras * nLights, 0);
  size_t imagesRead = 0, missingEntries = 0, complete = 0, bufferBytes = 0, atlasNext = 0, first = 0;
  std::array<size_t, kMissingReasonCount> byReason{};
  do {
    const size_t count = std::min(plan.texelsPerPass, n - first);
    Pass pass(ctx, first, count);
    pass.light();
    for (size_t c = 0; c < nCameras; ++c) {
      pass.measureCamera(c, imageExists, imagesRead);
      advance(progress);
    }
    bufferBytes = std::max(bufferBytes, pass.bufferBytes());
    // This pass writes the atlas up to the next pass's first texel.
    const size_t atlasEnd = first + count >= n ? nTexels : ctx.texels[first + count];
    std::vector<size_t> index(atlasEnd - atlasNext, size_t(-1));
    for (size_t i = 0; i < count; ++i) index[ctx.texels[first + i] - atlasNext] = i;
    for (size_t a = atlasNext; a < atlasEnd; a += outputChunk) {
      const size_t part = std::min(outputChunk, atlasEnd - a);
      Btf chunk = makeBtf(int(part), 1, options.lights, options.views);
      pass.resampleViews(a, part, index, atlasNext, chunk, imageExists, missingEntries, complete, byReason);
      sink(a, chunk);
    }
    atlasNext = atlasEnd;
    first += count;
  } while (first < n);
  if (report) {
    report->texels = nTexels;
    report->coveredTexels = n;
    report->completeTexels = complete;
    report->entries = n * entries;
    report->missingEntries = missingEntries;
    report->missingByReason = byReason;
    report->imagesRead = imagesRead;
    report->bufferBytes = bufferBytes;
    report->passes = plan.passes;
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
}

Btf measureBtf(const Capture& capture, const TriangleMesh& hull, const TexelSurface& surface,
               const MeasurementOptions& options, MeasurementReport* report, ProgressBar* progress) {
  Btf btf = makeBtf(surface.width, surface.height, options.lights, options.views);
  btf.missing.assign(btf.texelCount() * btf.entriesPerTexel(), 1);
  if (btf.texelCount() == 0) return btf;
  const size_t dimension = btf.dimension(), entries = btf.entriesPerTexel();
  measureBtfStreaming(capture, hull, surface, options,
                      [&](size_t first, const Btf& part) {
                        std::copy(part.values.begin(), part.values.end(), btf.values.begin() + first * dimension);
                        std::copy(part.missing.begin(), part.missing.end(), btf.missing.begin() + first * entries);
                      },
                      report, progress);
  return btf;
}

void measureBtfToFile(const Capture& capture, const TriangleMesh& hull, const TexelSurface& surface,
                      const MeasurementOptions& options, const std::filesystem::path& path,
                      MeasurementReport* report, ProgressBar* progress) {
  BtfStreamWriter writer(path, surface.width, surface.height, options.lights, options.views);
  measureBtfStreaming(capture, hull, surface, options,
                      [&](size_t, const Btf& part) {
                        writer.write(part.texelCount(), part.values.data(), part.missing.data());
                      },
                      report, progress);
  writer.commit();
}

}  // namespace dome::btf
