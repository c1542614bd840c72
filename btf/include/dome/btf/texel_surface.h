// The surface behind every atlas texel: position, shading normal and tangent
// frame, from a mesh with one uv per vertex (seams split) and a chart id per
// face. Texel (i, j) has its centre at atlas (i + 0.5, j + 0.5), i.e. uv
// ((i + 0.5) / width, (j + 0.5) / height), and is stored at j * width + i.
//
// Interior texels have their centre inside a chart triangle (barycentric
// interpolation there). Edge texels overlap a chart triangle but have their
// centre outside every one: they take the closest point of the nearest such
// triangle of their chart. Gutter texels have their centre within `gutter`
// texels (in each axis) of a chart triangle and copy the nearest Interior or
// Edge texel of that chart; a bilinear lookup at a point reads texels whose
// centres are less than one texel away in each axis, so with gutter >= 1 a
// lookup anywhere in a chart reads filled texels of that chart only (when no
// other chart comes that close: the packer's guarantee).
//
// The tangent is dp/du of the chart map (constant per triangle) made
// orthogonal to the normal, so it follows the atlas u axis; bitangent = n x t.
#pragma once
#include "dome/datasets/mesh.h"

#include <cstdint>
#include <vector>

namespace dome::btf {

enum class TexelKind : uint8_t { Empty = 0, Interior = 1, Edge = 2, Gutter = 3 };

// Struct of arrays, one entry per texel.
struct TexelSurface {
  int width = 0, height = 0;
  std::vector<float> px, py, pz;   // surface point
  std::vector<float> nx, ny, nz;   // interpolated vertex normal, unit
  std::vector<float> tx, ty, tz;   // tangent along +u, unit, orthogonal to n
  std::vector<float> bx, by, bz;   // bitangent n x t
  std::vector<int32_t> chart;      // -1 where empty
  std::vector<int32_t> triangle;   // triangle the sample came from, -1 where empty
  std::vector<uint8_t> kind;       // TexelKind

  size_t size() const { return size_t(width) * height; }
  size_t index(int i, int j) const { return size_t(j) * width + i; }
  Eigen::Vector3f position(size_t k) const { return {px[k], py[k], pz[k]}; }
  Eigen::Vector3f normal(size_t k) const { return {nx[k], ny[k], nz[k]}; }
  Eigen::Vector3f tangent(size_t k) const { return {tx[k], ty[k], tz[k]}; }
  Eigen::Vector3f bitangent(size_t k) const { return {bx[k], by[k], bz[k]}; }
  TexelKind kindOf(size_t k) const { return TexelKind(kind[k]); }
  size_t count(TexelKind k) const;
};

// uvMesh: positions, per-vertex uvs in [0, 1]^2 and normals (computed from
// the faces when absent); chartOfFace: one id per triangle.
TexelSurface computeTexelSurface(const TriangleMesh& uvMesh, const std::vector<int>& chartOfFace, int width,
                                 int height, int gutter);

}  // namespace dome::btf
