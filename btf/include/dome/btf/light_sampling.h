// Importance sampling of light directions from BTF data: for each prototype
// ABRDF (an LPCA cluster mean, or the mean of a raw BTF) and each view
// direction of the layout, a piecewise-constant density over the hemisphere
// proportional to the prototype's interpolated luminance f_r cos(theta_l).
//
// Cells: a G x G grid on the unit square mapped onto the hemisphere by an
// equal-area map (Shirley-Chiu concentric square-to-disk, then Lambert's
// azimuthal equal-area disk-to-hemisphere lift), so every cell has the same
// solid angle 2 pi / G^2, cells are compact (no pole slivers), and a cell's
// density is exactly its probability x G^2 / (2 pi). A cell's value is the
// mean luminance over s x s points inside it (a tabulated estimate of the
// lobe; the density stays exact whatever the estimate is).
#pragma once
#include "dome/btf/btf.h"
#include "dome/render/sampling.h"

#include <Eigen/Core>

#include <vector>

namespace dome::btf {

// Equal-area map of [0, 1]^2 onto the upper hemisphere (Jacobian 2 pi) and
// its inverse (directions below the horizon are clamped onto it).
Eigen::Vector3f hemisphereFromSquare(const Eigen::Vector2f& u);
Eigen::Vector2f squareFromHemisphere(const Eigen::Vector3f& w);
constexpr float kHemisphereArea = 2 * render::kPi;

class LightSamplingTables {
 public:
  // prototypes: rows of ABRDF vectors over (view, light, RGB), D = 3 V L.
  LightSamplingTables(const Eigen::MatrixXf& prototypes, const DirectionLayout& lights, const DirectionLayout& views,
                      int grid = 16, int subsamples = 2);
  int prototypeCount() const { return prototypes_; }
  int viewCount() const { return views_; }
  int grid() const { return grid_; }
  // A light direction drawn for (prototype, view) from u; *pdf = its solid-angle density.
  Eigen::Vector3f sample(int prototype, int view, const Eigen::Vector2f& u, float* pdf) const;
  float pdf(int prototype, int view, const Eigen::Vector3f& light) const;
  size_t memoryBytes() const;

 private:
  const render::Distribution2D& table(int prototype, int view) const {
    return tables_[size_t(prototype) * size_t(views_) + size_t(view)];
  }
  int prototypes_ = 0, views_ = 0, grid_ = 16;
  std::vector<render::Distribution2D> tables_;  // [prototype][view]
};

}  // namespace dome::btf
