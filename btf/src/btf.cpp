#include "dome/btf/btf.h"

#include "dome/datasets/dome_layout.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dome::btf {

DirectionLayout bonnLayout(int rings) {
  DirectionLayout layout;
  layout.name = rings == 10 ? "bonn151" : "bonn-rings" + std::to_string(rings);
  for (const Eigen::Vector3d& d : bonnDomeDirections(rings)) layout.directions.push_back(d.cast<float>());
  return layout;
}

Eigen::Vector3f Btf::rgb(size_t texel, size_t view, size_t light) const {
  const uint16_t* v = &values[3 * entryIndex(texel, view, light)];
  return {halfToFloat(v[0]), halfToFloat(v[1]), halfToFloat(v[2])};
}

void Btf::setRgb(size_t texel, size_t view, size_t light, const Eigen::Vector3f& rgb) {
  uint16_t* v = &values[3 * entryIndex(texel, view, light)];
  for (int c = 0; c < 3; ++c) v[c] = floatToHalf(rgb[c]);
}

const char* missingReasonName(MissingReason reason) {
  switch (reason) {
    case MissingReason::Present: return "present";
    case MissingReason::Unspecified: return "unspecified";
    case MissingReason::Uncovered: return "uncovered";
    case MissingReason::Occluded: return "occluded";
    case MissingReason::Shadowed: return "shadowed";
    case MissingReason::NoImage: return "no_image";
  }
  return "unknown";
}

bool sameDirections(const DirectionLayout& a, const DirectionLayout& b, float tolerance) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if ((a.directions[i] - b.directions[i]).norm() > tolerance) return false;
  return true;
}

bool Btf::hasMissing() const { return std::any_of(missing.begin(), missing.end(), [](uint8_t m) { return m != 0; }); }

size_t Btf::missingCount() const { return size_t(std::count_if(missing.begin(), missing.end(), [](uint8_t m) { return m != 0; })); }

Btf makeBtf(int width, int height, DirectionLayout lights, DirectionLayout views) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("BTF atlas size must be positive");
  Btf btf;
  btf.width = width;
  btf.height = height;
  btf.lights = std::move(lights);
  btf.views = std::move(views);
  btf.values.assign(btf.texelCount() * btf.dimension(), 0);
  return btf;
}

void checkBtf(const Btf& btf) {
  if (btf.width <= 0 || btf.height <= 0) throw std::invalid_argument("BTF atlas size must be positive");
  if (btf.lights.size() == 0 || btf.views.size() == 0) throw std::invalid_argument("BTF has no light or view directions");
  if (btf.values.size() != btf.texelCount() * btf.dimension())
    throw std::invalid_argument("BTF values: " + std::to_string(btf.values.size()) + " entries, expected " +
                                std::to_string(btf.texelCount() * btf.dimension()));
  if (!btf.missing.empty() && btf.missing.size() != btf.texelCount() * btf.entriesPerTexel())
    throw std::invalid_argument("BTF missing mask has the wrong size");
  for (const auto* layout : {&btf.lights, &btf.views})
    for (const Eigen::Vector3f& d : layout->directions)
      if (std::abs(d.norm() - 1.0f) > 1e-4f) throw std::invalid_argument("BTF direction is not a unit vector");
}

RowMatrixXf texelMatrix(const Btf& btf, size_t firstTexel, size_t count) {
  count = std::min(count, btf.texelCount() - firstTexel);
  size_t d = btf.dimension();
  RowMatrixXf rows{Eigen::Index(count), Eigen::Index(d)};
#pragma omp parallel for schedule(static)
  for (long long t = 0; t < (long long)count; ++t) {
    const uint16_t* src = &btf.values[(firstTexel + size_t(t)) * d];
    float* dst = rows.row(Eigen::Index(t)).data();
    for (size_t i = 0; i < d; ++i) dst[i] = halfToFloat(src[i]);
  }
  return rows;
}

void setTexels(Btf& btf, const RowMatrixXf& rows, size_t firstTexel) {
  size_t d = btf.dimension();
  if (size_t(rows.cols()) != d || firstTexel + size_t(rows.rows()) > btf.texelCount())
    throw std::invalid_argument("setTexels: matrix does not fit the BTF");
#pragma omp parallel for schedule(static)
  for (long long t = 0; t < (long long)rows.rows(); ++t) {
    uint16_t* dst = &btf.values[(firstTexel + size_t(t)) * d];
    const float* src = rows.row(Eigen::Index(t)).data();
    for (size_t i = 0; i < d; ++i) dst[i] = floatToHalf(src[i]);
  }
}

std::vector<uint8_t> completeTexels(const Btf& btf) {
  std::vector<uint8_t> complete(btf.texelCount(), 1);
  if (btf.missing.empty()) return complete;
  size_t e = btf.entriesPerTexel();
  for (size_t t = 0; t < btf.texelCount(); ++t)
    for (size_t i = 0; i < e; ++i)
      if (btf.missing[t * e + i]) {
        complete[t] = 0;
        break;
      }
  return complete;
}

BtfError compareBtf(const Btf& reference, const Btf& test) {
  if (reference.values.size() != test.values.size()) throw std::invalid_argument("compareBtf: sizes differ");
  double sum = 0, peak = 0;
  size_t n = 0;
  size_t e = reference.texelCount() * reference.entriesPerTexel();
  for (size_t i = 0; i < e; ++i) {
    if (!reference.missing.empty() && reference.missing[i]) continue;
    for (int c = 0; c < 3; ++c) {
      double a = halfToFloat(reference.values[3 * i + size_t(c)]), b = halfToFloat(test.values[3 * i + size_t(c)]);
      sum += (a - b) * (a - b);
      peak = std::max(peak, std::abs(a));
      ++n;
    }
  }
  BtfError error;
  error.entries = n;
  error.rmse = n ? std::sqrt(sum / double(n)) : 0.0;
  error.peak = peak;
  error.psnr = error.rmse > 0 ? 20.0 * std::log10(peak / error.rmse) : INFINITY;
  return error;
}

}  // namespace dome::btf
