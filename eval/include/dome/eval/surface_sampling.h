// Area-weighted random points on a triangle mesh, the samples every
// geometric metric is computed on. Sample i depends only on (seed, i), so the
// set is identical for any thread count.
#pragma once
#include "dome/datasets/mesh.h"

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace dome::eval {

struct SurfaceSamples {
  std::vector<Eigen::Vector3d> positions;
  std::vector<Eigen::Vector3d> normals;  // unit face normal of the triangle the point lies on
  std::vector<int> triangles;            // that triangle
  size_t size() const { return positions.size(); }
};

// `count` points, each on a triangle chosen with probability proportional to
// its area and uniform within it. Degenerate (zero-area) triangles get none.
// InputError when the mesh has no area.
SurfaceSamples sampleSurface(const TriangleMesh& mesh, size_t count, uint64_t seed);

// The count that gives `density` samples per unit area (at least one).
size_t sampleCountForDensity(const TriangleMesh& mesh, double density);

// Unit normal of a triangle ((v1 - v0) x (v2 - v0)), zero for degenerate ones.
Eigen::Vector3d triangleNormal(const TriangleMesh& mesh, int triangle);

}  // namespace dome::eval
