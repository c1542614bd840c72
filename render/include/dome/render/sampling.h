// Sampling building blocks: warps of the unit square and tabulated
// piecewise-constant 1D and 2D distributions (pbrt-v3 section 13.6).
#pragma once
#include "dome/render/frame.h"

#include <vector>

namespace dome::render {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 1 / kPi;

Vec2 sampleUniformDiskConcentric(const Vec2& u);
Vec3 sampleCosineHemisphere(const Vec2& u);  // density cos(theta) / pi
inline float cosineHemispherePdf(float cosTheta) { return cosTheta > 0 ? cosTheta * kInvPi : 0.f; }
Vec3 sampleUniformSphere(const Vec2& u);  // density 1 / (4 pi)
inline float uniformSpherePdf() { return 1 / (4 * kPi); }
inline float powerHeuristic(float f, float g) { return f * f == 0 && g * g == 0 ? 0.f : f * f / (f * f + g * g); }

// Piecewise-constant density over [0, 1) from n non-negative values.
// Sampling inverts the CDF exactly (the same cell a binary search finds, so
// stratified numbers stay stratified); a guide table of n entries (Chen and
// Asau's cutpoint method) starts the search next to the answer, so a draw
// costs O(1) expected instead of log2(n) cache-missing steps.
class Distribution1D {
 public:
  Distribution1D() = default;
  explicit Distribution1D(std::vector<float> values);
  // Continuous sample in [0, 1); density and the cell it fell in.
  float sampleContinuous(float u, float* pdf, int* cell = nullptr) const;
  int count() const { return int(func_.size()); }
  float integral() const { return integral_; }  // mean of the values
  float value(int i) const { return func_[size_t(i)]; }
  float pdf(float x) const;  // density at x in [0, 1)

 private:
  std::vector<float> func_, cdf_;
  std::vector<int> guide_;  // guide_[j]: the cell holding u = j / n
  float integral_ = 0;
};

// Piecewise-constant density over [0, 1)^2 from nu x nv values (row v, column u).
class Distribution2D {
 public:
  Distribution2D() = default;
  Distribution2D(const std::vector<float>& values, int nu, int nv);
  Vec2 sampleContinuous(const Vec2& u, float* pdf) const;  // returns (u, v)
  float pdf(const Vec2& p) const;
  float integral() const { return marginal_.integral(); }
  int width() const { return conditional_.empty() ? 0 : conditional_[0].count(); }
  int height() const { return marginal_.count(); }

 private:
  std::vector<Distribution1D> conditional_;  // one per row v
  Distribution1D marginal_;
};

}  // namespace dome::render
