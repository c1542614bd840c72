#include "dome/eval/surface_sampling.h"

#include "dome/datasets/error.h"
#include "dome/datasets/random.h"

#include <algorithm>
#include <cmath>

namespace dome::eval {

Eigen::Vector3d triangleNormal(const TriangleMesh& mesh, int triangle) {
  const Eigen::Vector3i& t = mesh.triangles[size_t(triangle)];
  Eigen::Vector3d a = mesh.positions[size_t(t[0])].cast<double>();
  Eigen::Vector3d n = (mesh.positions[size_t(t[1])].cast<double>() - a)
                          .cross(mesh.positions[size_t(t[2])].cast<double>() - a);
  double length = n.norm();
  return length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}

size_t sampleCountForDensity(const TriangleMesh& mesh, double density) {
  return std::max<size_t>(1, size_t(std::ceil(surfaceArea(mesh) * density)));
}

SurfaceSamples sampleSurface(const TriangleMesh& mesh, size_t count, uint64_t seed) {
  // Cumulative areas in double: a float sum would lose small triangles of a large mesh.
  std::vector<double> cumulative(mesh.triangles.size());
  double total = 0;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    Eigen::Vector3d a = mesh.positions[size_t(t[0])].cast<double>();
    total += 0.5 * (mesh.positions[size_t(t[1])].cast<double>() - a)
                       .cross(mesh.positions[size_t(t[2])].cast<double>() - a)
                       .norm();
    cumulative[i] = total;
  }
  if (!(total > 0)) throw InputError("mesh has no surface area to sample");

  SurfaceSamples samples;
  samples.positions.resize(count);
  samples.normals.resize(count);
  samples.triangles.resize(count);
#pragma omp parallel for schedule(static)
  for (long long i = 0; i < (long long)count; ++i) {
    Rng rng(hashSeed(seed, uint64_t(i)), 0x5eed);
    double pick = rng.uniformDouble() * total;
    // upper_bound skips zero-area triangles (their cumulative value equals the previous one).
    size_t tri = size_t(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    tri = std::min(tri, cumulative.size() - 1);
    while (tri > 0 && cumulative[tri] == cumulative[tri - 1]) --tri;  // only at pick == total
    const Eigen::Vector3i& t = mesh.triangles[tri];
    Eigen::Vector3d a = mesh.positions[size_t(t[0])].cast<double>();
    Eigen::Vector3d b = mesh.positions[size_t(t[1])].cast<double>();
    Eigen::Vector3d c = mesh.positions[size_t(t[2])].cast<double>();
    // Uniform on the triangle: the square-root warp of two uniforms.
    double r1 = std::sqrt(rng.uniformDouble()), r2 = rng.uniformDouble();
    samples.positions[size_t(i)] = (1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c;
    samples.normals[size_t(i)] = triangleNormal(mesh, int(tri));
    samples.triangles[size_t(i)] = int(tri);
  }
  return samples;
}

}  // namespace dome::eval
