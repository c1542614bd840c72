#include "dome/btf/light_sampling.h"

#include "dome/btf/hemisphere.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dome::btf {

Eigen::Vector3f hemisphereFromSquare(const Eigen::Vector2f& u) {
  // Concentric map to the disk (Shirley & Chiu 1997): area-preserving.
  float a = 2 * u.x() - 1, b = 2 * u.y() - 1;
  if (a == 0 && b == 0) return Eigen::Vector3f::UnitZ();
  const float quarter = render::kPi / 4;
  float r, phi;
  if (std::abs(a) > std::abs(b)) {
    r = a;
    phi = quarter * (b / a);
  } else {
    r = b;
    phi = 2 * quarter - quarter * (a / b);
  }
  float dx = r * std::cos(phi), dy = r * std::sin(phi), r2 = r * r;
  // Lambert's equal-area lift: z = 1 - r^2, so dOmega = dz dphi = 2 dA(disk).
  float s = std::sqrt(std::max(0.f, 2 - r2));
  return {dx * s, dy * s, std::max(0.f, 1 - r2)};
}

Eigen::Vector2f squareFromHemisphere(const Eigen::Vector3f& w) {
  float z = std::clamp(w.z(), 0.f, 1.f);
  float r = std::sqrt(1 - z);
  if (r == 0 || (w.x() == 0 && w.y() == 0)) return {0.5f, 0.5f};
  const float pi = render::kPi, toUnit = 4 / pi;
  float phi = std::atan2(w.y(), w.x());
  if (phi < -pi / 4) phi += 2 * pi;  // [-pi/4, 7pi/4): one branch per square side
  float a, b;
  if (phi < pi / 4) {
    a = r, b = phi * toUnit * r;
  } else if (phi < 3 * pi / 4) {
    b = r, a = -(phi - pi / 2) * toUnit * r;
  } else if (phi < 5 * pi / 4) {
    a = -r, b = -(phi - pi) * toUnit * r;
  } else {
    b = -r, a = (phi - 3 * pi / 2) * toUnit * r;
  }
  return {std::clamp(0.5f * (a + 1), 0.f, 1.f), std::clamp(0.5f * (b + 1), 0.f, 1.f)};
}

LightSamplingTables::LightSamplingTables(const Eigen::MatrixXf& prototypes, const DirectionLayout& lights,
                                         const DirectionLayout& views, int grid, int subsamples)
    : prototypes_(int(prototypes.rows())), views_(int(views.size())), grid_(grid) {
  if (grid < 1 || subsamples < 1) throw std::invalid_argument("LightSamplingTables: grid and subsamples must be positive");
  const size_t nl = lights.size();
  if (size_t(prototypes.cols()) != 3 * nl * views.size())
    throw std::invalid_argument("LightSamplingTables: prototype dimension does not match the layouts");
  // Light interpolation weights of every sub-point, shared by all tables.
  HemisphereTriangulation tri(lights.directions);
  const int g = grid, s = subsamples, points = s * s;
  std::vector<DirectionWeights> weights(size_t(g) * size_t(g) * size_t(points));
  for (int iy = 0; iy < g; ++iy)
    for (int ix = 0; ix < g; ++ix)
      for (int p = 0; p < points; ++p) {
        Eigen::Vector2f u((float(ix) + (float(p % s) + 0.5f) / float(s)) / float(g),
                          (float(iy) + (float(p / s) + 0.5f) / float(s)) / float(g));
        weights[(size_t(iy) * size_t(g) + size_t(ix)) * size_t(points) + size_t(p)] = tri.lightWeights(hemisphereFromSquare(u));
      }
  tables_.resize(size_t(prototypes_) * size_t(views_));
  const Eigen::Vector3f lum(0.2126f, 0.7152f, 0.0722f);
#pragma omp parallel for schedule(dynamic)
  for (long t = 0; t < long(tables_.size()); ++t) {
    int k = int(t / views_), v = int(t % views_);
    std::vector<float> values(size_t(g) * size_t(g), 0.f);
    double total = 0;
    for (size_t cell = 0; cell < values.size(); ++cell) {
      float sum = 0;
      for (int p = 0; p < points; ++p) {
        const DirectionWeights& w = weights[cell * size_t(points) + size_t(p)];
        Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
        for (int j = 0; j < 3; ++j) {
          if (w.weight[size_t(j)] == 0) continue;
          Eigen::Index d = Eigen::Index(3 * (size_t(v) * nl + size_t(w.index[size_t(j)])));
          rgb += w.weight[size_t(j)] * Eigen::Vector3f(prototypes(k, d), prototypes(k, d + 1), prototypes(k, d + 2));
        }
        sum += std::max(0.f, lum.dot(rgb));
      }
      values[cell] = std::isfinite(sum) ? sum / float(points) : 0.f;
      total += values[cell];
    }
    if (!(total > 0)) std::fill(values.begin(), values.end(), 1.f);  // a black view: uniform
    tables_[size_t(t)] = render::Distribution2D(values, g, g);
  }
}

Eigen::Vector3f LightSamplingTables::sample(int prototype, int view, const Eigen::Vector2f& u, float* pdf) const {
  float squarePdf = 0;
  Eigen::Vector2f p = table(prototype, view).sampleContinuous(u, &squarePdf);
  if (pdf) *pdf = squarePdf / kHemisphereArea;
  return hemisphereFromSquare(p);
}

float LightSamplingTables::pdf(int prototype, int view, const Eigen::Vector3f& light) const {
  if (!(light.z() > 0)) return 0.f;
  return table(prototype, view).pdf(squareFromHemisphere(light)) / kHemisphereArea;
}

size_t LightSamplingTables::memoryBytes() const {
  // Per table: G conditional rows (G values + G + 1 cdf) and the marginal.
  size_t g = size_t(grid_);
  return tables_.size() * ((g + 1) * (2 * g + 1) * sizeof(float) + (g + 1) * 3 * sizeof(void*));
}

}  // namespace dome::btf
