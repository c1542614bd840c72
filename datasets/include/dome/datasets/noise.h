// Deterministic solid noise for procedural ground-truth materials: gradient
// noise (Perlin 2002 style, with a hashed lattice rather than a permutation
// table), fractal sums of it, and Worley cellular distances.
#pragma once
#include <Eigen/Core>
#include <cstdint>

namespace dome {

// Gradient noise in about [-1, 1], zero at lattice points, C2 (quintic fade).
double gradientNoise(const Eigen::Vector3d& p, uint32_t seed = 0);
// Sum of `octaves` gradient noises at doubling frequency and halving amplitude, normalised to about [-1, 1].
double fractalNoise(const Eigen::Vector3d& p, int octaves, uint32_t seed = 0);

struct WorleyDistances {
  double f1, f2;       // distances to the nearest and second-nearest feature point
  uint32_t cellId;     // hash of the nearest feature point's cell (per-cell random values)
};
// One jittered feature point per unit cell.
WorleyDistances worleyNoise(const Eigen::Vector3d& p, uint32_t seed = 0);

// Uniform [0, 1) from an integer hash, for per-cell values.
double hashToUnit(uint32_t h);

}  // namespace dome
