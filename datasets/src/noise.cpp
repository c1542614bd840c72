#include "dome/datasets/noise.h"

#include <cmath>
#include <limits>

namespace dome {
namespace {

uint32_t hash3(int x, int y, int z, uint32_t seed) {
  // A small integer hash (after Jenkins' lookup3 final mixing), per lattice point.
  uint32_t h = seed * 0x9E3779B9u;
  h ^= uint32_t(x) * 0x85EBCA6Bu;
  h = (h << 13) | (h >> 19);
  h ^= uint32_t(y) * 0xC2B2AE35u;
  h = (h << 17) | (h >> 15);
  h ^= uint32_t(z) * 0x27D4EB2Fu;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return h;
}

double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

// One of 12 edge-midpoint gradients of a cube, as in improved Perlin noise.
double gradientDot(uint32_t h, double x, double y, double z) {
  switch (h % 12) {
    case 0: return x + y;
    case 1: return -x + y;
    case 2: return x - y;
    case 3: return -x - y;
    case 4: return x + z;
    case 5: return -x + z;
    case 6: return x - z;
    case 7: return -x - z;
    case 8: return y + z;
    case 9: return -y + z;
    case 10: return y - z;
    default: return -y - z;
  }
}

}  // namespace

double hashToUnit(uint32_t h) { return double(h >> 8) * (1.0 / 16777216.0); }

double gradientNoise(const Eigen::Vector3d& p, uint32_t seed) {
  int ix = int(std::floor(p.x())), iy = int(std::floor(p.y())), iz = int(std::floor(p.z()));
  double fx = p.x() - ix, fy = p.y() - iy, fz = p.z() - iz;
  double u = fade(fx), v = fade(fy), w = fade(fz);
  double corner[8];
  for (int c = 0; c < 8; ++c) {
    int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    corner[c] = gradientDot(hash3(ix + dx, iy + dy, iz + dz, seed), fx - dx, fy - dy, fz - dz);
  }
  auto lerp = [](double a, double b, double t) { return a + t * (b - a); };
  double x00 = lerp(corner[0], corner[1], u), x10 = lerp(corner[2], corner[3], u);
  double x01 = lerp(corner[4], corner[5], u), x11 = lerp(corner[6], corner[7], u);
  return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w);
}

double fractalNoise(const Eigen::Vector3d& p, int octaves, uint32_t seed) {
  double sum = 0, amplitude = 1, norm = 0, frequency = 1;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * gradientNoise(p * frequency, seed + uint32_t(o) * 7919u);
    norm += amplitude;
    amplitude *= 0.5;
    frequency *= 2.0;
  }
  return sum / norm;
}

WorleyDistances worleyNoise(const Eigen::Vector3d& p, uint32_t seed) {
  int ix = int(std::floor(p.x())), iy = int(std::floor(p.y())), iz = int(std::floor(p.z()));
  WorleyDistances result{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), 0};
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        int cx = ix + dx, cy = iy + dy, cz = iz + dz;
        uint32_t h = hash3(cx, cy, cz, seed ^ 0xA5A5A5A5u);
        Eigen::Vector3d feature(cx + hashToUnit(h), cy + hashToUnit(hash3(cx, cy, cz, h)),
                                cz + hashToUnit(hash3(cz, cx, cy, h + 1)));
        double d = (feature - p).norm();
        if (d < result.f1) {
          result.f2 = result.f1;
          result.f1 = d;
          result.cellId = h;
        } else if (d < result.f2) {
          result.f2 = d;
        }
      }
  return result;
}

}  // namespace dome
