#include "dome/render/sampling.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dome::render {

Vec2 sampleUniformDiskConcentric(const Vec2& u) {
  // Shirley-Chiu: squares to disks without folding, so strata stay compact.
  Vec2 o = 2 * u - Vec2(1, 1);
  if (o.x() == 0 && o.y() == 0) return Vec2::Zero();
  float r, theta;
  if (std::abs(o.x()) > std::abs(o.y())) {
    r = o.x();
    theta = kPi / 4 * (o.y() / o.x());
  } else {
    r = o.y();
    theta = kPi / 2 - kPi / 4 * (o.x() / o.y());
  }
  return r * Vec2(std::cos(theta), std::sin(theta));
}

Vec3 sampleCosineHemisphere(const Vec2& u) {
  Vec2 d = sampleUniformDiskConcentric(u);
  float z = std::sqrt(std::max(0.f, 1 - d.squaredNorm()));
  return {d.x(), d.y(), z};
}

Vec3 sampleUniformSphere(const Vec2& u) {
  float z = 1 - 2 * u.x();
  float r = std::sqrt(std::max(0.f, 1 - z * z));
  float phi = 2 * kPi * u.y();
  return {r * std::cos(phi), r * std::sin(phi), z};
}

Distribution1D::Distribution1D(std::vector<float> values) : func_(std::move(values)) {
  if (func_.empty()) throw std::invalid_argument("Distribution1D: no values");
  size_t n = func_.size();
  cdf_.assign(n + 1, 0.f);
  double sum = 0;  // double: large maps lose precision in float sums
  std::vector<double> acc(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i) {
    func_[i] = std::isfinite(func_[i]) ? std::max(0.f, func_[i]) : 0.f;
    sum += func_[i];
    acc[i + 1] = sum;
  }
  integral_ = float(sum / double(n));
  for (size_t i = 1; i <= n; ++i) cdf_[i] = sum > 0 ? float(acc[i] / sum) : float(i) / float(n);
  cdf_[n] = 1.f;
  // guide_[j] = the last i with cdf[i] <= j / n, i.e. where upper_bound lands for u = j / n.
  guide_.resize(n);
  size_t i = 0;
  for (size_t j = 0; j < n; ++j) {
    float u = float(j) / float(n);
    while (i + 1 < n && cdf_[i + 1] <= u) ++i;
    guide_[j] = int(i);
  }
}

float Distribution1D::sampleContinuous(float u, float* pdf, int* cell) const {
  int n = count();
  // The last index i < n with cdf[i] <= u (or 0), then past zero-width cells:
  // from the guide entry below u, whose cell starts at or below u, forward.
  int i;
  int j = std::clamp(int(u * float(n)), 0, n - 1);
  while (j > 0 && float(j) / float(n) > u) --j;  // u * n may round up across an entry
  i = guide_[size_t(j)];
  if (!(u >= 0)) i = 0;
  while (i < n - 1 && cdf_[size_t(i) + 1] <= u) ++i;
  float width = cdf_[size_t(i) + 1] - cdf_[size_t(i)];
  float du = width > 0 ? (u - cdf_[size_t(i)]) / width : 0.5f;
  du = std::clamp(du, 0.f, std::nextafter(1.f, 0.f));
  if (pdf) *pdf = integral_ > 0 ? func_[size_t(i)] / integral_ : 1.f;
  if (cell) *cell = i;
  // Float rounding must not move x out of its cell (pdf() would then disagree).
  float x = std::min((float(i) + du) / float(n), std::nextafter(1.f, 0.f));
  while (x > 0 && int(x * float(n)) > i) x = std::nextafter(x, 0.f);
  while (int(x * float(n)) < i) x = std::nextafter(x, 1.f);
  return x;
}

float Distribution1D::pdf(float x) const {
  int n = count();
  int i = std::clamp(int(x * float(n)), 0, n - 1);
  return integral_ > 0 ? func_[size_t(i)] / integral_ : 1.f;
}

Distribution2D::Distribution2D(const std::vector<float>& values, int nu, int nv) {
  if (nu <= 0 || nv <= 0 || values.size() != size_t(nu) * size_t(nv))
    throw std::invalid_argument("Distribution2D: size mismatch");
  conditional_.reserve(size_t(nv));
  std::vector<float> rowIntegrals(static_cast<size_t>(nv), 0.f);
  for (int v = 0; v < nv; ++v) {
    conditional_.emplace_back(std::vector<float>(values.begin() + ptrdiff_t(v) * nu, values.begin() + ptrdiff_t(v + 1) * nu));
    rowIntegrals[size_t(v)] = conditional_.back().integral();
  }
  marginal_ = Distribution1D(rowIntegrals);
}

Vec2 Distribution2D::sampleContinuous(const Vec2& u, float* pdf) const {
  float pdfV, pdfU;
  int row;
  float v = marginal_.sampleContinuous(u.y(), &pdfV, &row);
  float uu = conditional_[size_t(row)].sampleContinuous(u.x(), &pdfU);
  if (pdf) *pdf = marginal_.integral() > 0 ? pdfV * pdfU : 0.f;
  return {uu, v};
}

float Distribution2D::pdf(const Vec2& p) const {
  if (!(marginal_.integral() > 0)) return 0.f;
  int nu = conditional_[0].count(), nv = marginal_.count();
  int iu = std::clamp(int(p.x() * float(nu)), 0, nu - 1);
  int iv = std::clamp(int(p.y() * float(nv)), 0, nv - 1);
  return conditional_[size_t(iv)].value(iu) / marginal_.integral();
}

}  // namespace dome::render
