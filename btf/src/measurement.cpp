#include "dome/btf/measurement.h"

#include "dome/btf/btf_file.h"
#include "dome/btf/hemisphere.h"
#include "dome/datasets/error.h"
#include "dome/datasets/ray_caster.h"

#include <Eigen/Dense>
#include <array>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>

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

float bilinearChannel(const Image& image, const Eigen::Vector2d& pixel, int c) {
  // Pixel centres are at integers (the capture spec's convention).
  double x = std::clamp(pixel.x(), 0.0, double(image.width - 1)), y = std::clamp(pixel.y(), 0.0, double(image.height - 1));
  int x0 = std::min(int(x), std::max(0, image.width - 2)), y0 = std::min(int(y), std::max(0, image.height - 2));
  int x1 = std::min(x0 + 1, image.width - 1), y1 = std::min(y0 + 1, image.height - 1);
  float fx = float(x - x0), fy = float(y - y0);
  float a = image.at(x0, y0)[c], b = image.at(x1, y0)[c], d = image.at(x0, y1)[c], e = image.at(x1, y1)[c];
  return (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * d + fx * e);
}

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

}  // namespace

void measureBtfStreaming(const Capture& capture, const TriangleMesh& hull, const TexelSurface& surface,
                         const MeasurementOptions& options, const BtfChunkSink& sink, MeasurementReport* report,
                         ProgressBar* progress) {
  auto start = std::chrono::steady_clock::now();
  const Rig& rig = capture.rig;
  const size_t nTexels = surface.size(), nCameras = rig.cameras.size(), nLights = rig.lights.size();
  const size_t nTargetLights = options.lights.size(), nTargetViews = options.views.size();
  if (surface.px.size() != nTexels || surface.nx.size() != nTexels || surface.tx.size() != nTexels ||
      surface.kind.size() != nTexels)
    throw std::invalid_argument("measureBtf: texel surface arrays do not match the atlas size");
  if (nCameras == 0 || nLights == 0) throw InputError(capture.folder.string() + ": the rig has no cameras or no lights");
  if (nCameras > 65535 || nLights > 65535) throw InputError("measureBtf: at most 65535 cameras and lights");

  // The rig's directions seen from the object's centre give the triangulations.
  Eigen::AlignedBox3f box = boundingBox(hull);
  Eigen::Vector3d centre = box.center().cast<double>();
  HemisphereTriangulation cameraTriangulation, lightTriangulation;
  try {
    cameraTriangulation = HemisphereTriangulation(rigDirections(rig, true, centre));
    lightTriangulation = HemisphereTriangulation(rigDirections(rig, false, centre));
  } catch (const std::invalid_argument& e) {
    throw InputError(capture.folder.string() + "/rig.json: the rig's directions cannot be triangulated over the "
                     "hemisphere (" + e.what() + "); BTF measurement needs a dome of cameras and lights above the object");
  }
  RayCaster caster(hull);

  std::vector<uint32_t> texels;  // covered texels, in atlas order
  for (size_t t = 0; t < nTexels; ++t)
    if (surface.kindOf(t) != TexelKind::Empty) texels.push_back(uint32_t(t));
  const size_t n = texels.size();

  // Per covered texel: which lights reach it, and the light blend of each common light direction.
  std::vector<uint8_t> lit(n * nLights, 0);
  std::vector<Blend> lightBlends(n * nTargetLights);
  #pragma omp parallel for schedule(dynamic, 64)
  for (long i = 0; i < long(n); ++i) {
    size_t t = texels[size_t(i)];
    const Eigen::Vector3f p = surface.position(t);
    TexelFrame f = frameOf(surface.normal(t), surface.tangent(t));
    Eigen::Vector3f origin = p + options.rayOffset * f.z;
    std::vector<Eigen::Vector3f> fromTexel(nLights);
    for (size_t l = 0; l < nLights; ++l) {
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
      lit[size_t(i) * nLights + l] = d.dot(f.z) > 0 && !caster.occluded(origin, d, 0.f, dist);
    }
    for (size_t k = 0; k < nTargetLights; ++k) {
      lightBlends[size_t(i) * nTargetLights + k] =
          blendFor(lightTriangulation, fromTexel, f.world(options.lights.directions[k]), options);
    }
  }

  // Pass 1, camera by camera: measurements interpolated over lights.
  std::vector<uint16_t> buffer(n * nCameras * nTargetLights * 3, 0);
  // Present bits, one padded row of bytes per texel (so threads never share a byte).
  const size_t rowBytes = (nCameras * nTargetLights + 7) / 8;
  std::vector<uint8_t> presentBits(n * rowBytes, 0);
  auto isPresent = [&](size_t i, size_t bit) { return (presentBits[i * rowBytes + bit / 8] >> (bit % 8)) & 1; };
  // For the missing entries' reasons: which cameras see each texel, which
  // (camera, light) images exist.
  std::vector<uint8_t> seen(n * nCameras, 0), imageExists(nCameras * nLights, 0);
  size_t imagesRead = 0;
  for (size_t c = 0; c < nCameras; ++c) {
    const Camera& camera = rig.cameras[c];
    std::vector<Image> images(nLights);
    std::vector<uint8_t> present(nLights, 0);
    #pragma omp parallel for schedule(dynamic, 1) reduction(+ : imagesRead)
    for (size_t l = 0; l < nLights; ++l) {
      if (!capture.hasImage(camera.id, rig.lights[l].id)) continue;
      images[l] = capture.loadImage(camera.id, rig.lights[l].id);
      present[l] = 1;
      imageExists[c * nLights + l] = 1;
      ++imagesRead;
    }
    const Eigen::Vector3f eye = camera.center().cast<float>();
    #pragma omp parallel for schedule(dynamic, 64)
    for (long i = 0; i < long(n); ++i) {
      size_t t = texels[size_t(i)];
      const Eigen::Vector3f p = surface.position(t);
      Eigen::Vector3f nrm = surface.normal(t).normalized();
      Eigen::Vector3f toEye = eye - p;
      float dist = toEye.norm();
      if (toEye.dot(nrm) <= 0) continue;
      auto pixel = projectToPixel(camera, p.cast<double>());
      if (!pixel || pixel->x() < -0.5 || pixel->y() < -0.5 || pixel->x() > camera.width - 0.5 ||
          pixel->y() > camera.height - 0.5)
        continue;
      if (caster.occluded(p + options.rayOffset * nrm, toEye / dist, 0.f, dist)) continue;
      seen[size_t(i) * nCameras + c] = 1;
      // Raw reflectance under each light.
      float raw[3 * 1024];
      std::vector<float> rawHeap;
      float* values = raw;
      if (nLights > 1024) {
        rawHeap.resize(3 * nLights);
        values = rawHeap.data();
      }
      std::vector<uint8_t> usable(nLights, 0);
      for (size_t l = 0; l < nLights; ++l) {
        if (!present[l] || !lit[size_t(i) * nLights + l]) continue;
        const Light& light = rig.lights[l];
        Eigen::Vector3f scale;
        if (light.type == Light::Type::Point) {
          float d2 = (light.position.cast<float>() - p).squaredNorm();
          scale = (d2 / light.intensity.cast<float>().array()).matrix();
        } else {
          scale = (1.f / light.irradiance.cast<float>().array()).matrix();
        }
        for (int ch = 0; ch < 3; ++ch) values[3 * l + size_t(ch)] = bilinearChannel(images[l], *pixel, ch) * scale[ch];
        usable[l] = 1;
      }
      for (size_t k = 0; k < nTargetLights; ++k) {
        const Blend& b = lightBlends[size_t(i) * nTargetLights + k];
        if (!b.valid) continue;
        Eigen::Vector3f v = Eigen::Vector3f::Zero();
        bool ok = true;
        for (int j = 0; j < 3 && ok; ++j) {
          if (b.weight[j] == 0) continue;
          ok = usable[b.index[j]];
          if (ok) v += b.weight[j] * Eigen::Vector3f(values[3 * b.index[j]], values[3 * b.index[j] + 1], values[3 * b.index[j] + 2]);
        }
        if (!ok) continue;
        size_t e = (size_t(i) * nCameras + c) * nTargetLights + k, bit = c * nTargetLights + k;
        for (int ch = 0; ch < 3; ++ch) buffer[3 * e + size_t(ch)] = floatToHalf(v[ch]);
        presentBits[size_t(i) * rowBytes + bit / 8] |= uint8_t(1u << (bit % 8));
      }
    }
    advance(progress);
  }

  // Pass 2: interpolate over cameras onto the common view directions, a
  // chunk of texels at a time, handed to the sink in atlas order.
  const size_t entries = nTargetViews * nTargetLights;
  // Why entry (view blend vb, common light k) of covered texel i is missing:
  // the first of the reasons (btf.h's order) that holds for any camera of
  // the view blend whose light-interpolated value is absent.
  auto reasonOf = [&](size_t i, const Blend& vb, size_t k) {
    const Blend& lb = lightBlends[i * nTargetLights + k];
    if (!vb.valid || !lb.valid) return MissingReason::Uncovered;
    bool occluded = false, shadowed = false, noImage = false;
    for (int j = 0; j < 3; ++j) {
      const size_t c = size_t(vb.index[j]);
      if (vb.weight[j] == 0 || isPresent(i, c * nTargetLights + k)) continue;
      if (!seen[i * nCameras + c]) {
        occluded = true;
        continue;
      }
      for (int jl = 0; jl < 3; ++jl) {
        if (lb.weight[jl] == 0) continue;
        const size_t l = size_t(lb.index[jl]);
        shadowed |= !lit[i * nLights + l];
        noImage |= !imageExists[c * nLights + l];
      }
    }
    return occluded ? MissingReason::Occluded
                    : shadowed ? MissingReason::Shadowed : noImage ? MissingReason::NoImage : MissingReason::Unspecified;
  };
  size_t missingEntries = 0, complete = 0;
  std::array<size_t, kMissingReasonCount> byReason{};
  std::vector<size_t> coveredIndex(nTexels, size_t(-1));
  for (size_t i = 0; i < n; ++i) coveredIndex[texels[i]] = i;
  const size_t chunk = std::max<size_t>(1, std::min<size_t>(nTexels, (size_t(256) << 20) / (entries * 7 + 1)));
  for (size_t first = 0; first < nTexels; first += chunk) {
    size_t count = std::min(chunk, nTexels - first);
    Btf part = makeBtf(int(count), 1, options.lights, options.views);
    // Empty texels (outside every chart) are Uncovered: no camera sees them.
    part.missing.assign(count * entries, uint8_t(MissingReason::Uncovered));
    std::array<size_t, kMissingReasonCount> partReasons{};
    #pragma omp parallel for schedule(dynamic, 16) reduction(+ : missingEntries, complete)
    for (long local = 0; local < long(count); ++local) {
      size_t t = first + size_t(local), i = coveredIndex[t];
      if (i == size_t(-1)) continue;
      std::array<size_t, kMissingReasonCount> reasons{};
      const Eigen::Vector3f p = surface.position(t);
      TexelFrame f = frameOf(surface.normal(t), surface.tangent(t));
      std::vector<Eigen::Vector3f> fromTexel(nCameras);
      for (size_t c = 0; c < nCameras; ++c) fromTexel[c] = (rig.cameras[c].center().cast<float>() - p).normalized();
      size_t missingHere = 0;
      for (size_t v = 0; v < nTargetViews; ++v) {
        Blend b = blendFor(cameraTriangulation, fromTexel, f.world(options.views.directions[v]), options);
        for (size_t k = 0; k < nTargetLights; ++k) {
          Eigen::Vector3f value = Eigen::Vector3f::Zero();
          bool ok = b.valid;
          for (int j = 0; j < 3 && ok; ++j) {
            if (b.weight[j] == 0) continue;
            size_t e = (i * nCameras + b.index[j]) * nTargetLights + k;
            ok = isPresent(i, size_t(b.index[j]) * nTargetLights + k);
            if (ok)
              for (int ch = 0; ch < 3; ++ch) value[ch] += b.weight[j] * halfToFloat(buffer[3 * e + size_t(ch)]);
          }
          uint8_t& mask = part.missing[part.entryIndex(size_t(local), v, k)];
          if (ok) {
            part.setRgb(size_t(local), v, k, value);
            mask = 0;
          } else {
            const MissingReason reason = reasonOf(i, b, k);
            mask = uint8_t(reason);
            ++reasons[size_t(reason)];
            ++missingHere;
          }
        }
      }
      missingEntries += missingHere;
      complete += missingHere == 0;
      #pragma omp critical(dome_measurement_reasons)
      for (size_t r = 0; r < reasons.size(); ++r) partReasons[r] += reasons[r];
    }
    for (size_t r = 0; r < byReason.size(); ++r) byReason[r] += partReasons[r];
    sink(first, part);
  }
  if (report) {
    report->texels = nTexels;
    report->coveredTexels = n;
    report->completeTexels = complete;
    report->entries = n * entries;
    report->missingEntries = missingEntries;
    report->missingByReason = byReason;
    report->imagesRead = imagesRead;
    report->bufferBytes = buffer.size() * sizeof(uint16_t) + presentBits.size();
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
