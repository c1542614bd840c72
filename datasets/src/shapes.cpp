#include "dome/datasets/shapes.h"

#include <cmath>
#include <map>

namespace dome {

TriangleMesh makeIcosphere(double radius, int subdivisions, const Eigen::Vector3d& center) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                                    {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoints;
    auto midpoint = [&](int a, int b) {
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = midpoints.find(key);
      if (it != midpoints.end()) return it->second;
      v.push_back((v[size_t(a)] + v[size_t(b)]).normalized());
      return midpoints[key] = int(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& t : f) {
      int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.insert(next.end(), {{t[0], ab, ca}, {t[1], bc, ab}, {t[2], ca, bc}, {ab, bc, ca}});
    }
    f = std::move(next);
  }
  TriangleMesh mesh;
  for (const auto& p : v) {
    mesh.positions.push_back((center + radius * p).cast<float>());
    mesh.normals.push_back(p.cast<float>());
  }
  mesh.triangles = f;
  return mesh;
}

TriangleMesh makeTorus(double R, double r, int nu, int nv, const Eigen::Vector3d& center) {
  TriangleMesh mesh;
  for (int i = 0; i < nu; ++i) {
    double u = 2 * M_PI * i / nu;
    for (int j = 0; j < nv; ++j) {
      double w = 2 * M_PI * j / nv;
      Eigen::Vector3d n(std::cos(w) * std::cos(u), std::cos(w) * std::sin(u), std::sin(w));
      Eigen::Vector3d p = center + Eigen::Vector3d(R * std::cos(u), R * std::sin(u), 0) + r * n;
      mesh.positions.push_back(p.cast<float>());
      mesh.normals.push_back(n.cast<float>());
    }
  }
  auto id = [&](int i, int j) { return (i % nu) * nv + (j % nv); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({a, c, d});
    }
  return mesh;
}

TriangleMesh makeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i)
    mesh.positions.emplace_back(float(i & 1 ? hi.x() : lo.x()), float(i & 2 ? hi.y() : lo.y()),
                                float(i & 4 ? hi.z() : lo.z()));
  mesh.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                    {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return mesh;
}

TriangleMesh mergeMeshes(const std::vector<TriangleMesh>& meshes) {
  TriangleMesh out;
  bool normals = true, uvs = true, colors = true;
  for (const auto& m : meshes) {
    normals &= !m.normals.empty();
    uvs &= !m.uvs.empty();
    colors &= !m.colors.empty();
  }
  for (const auto& m : meshes) {
    int base = int(out.positions.size());
    out.positions.insert(out.positions.end(), m.positions.begin(), m.positions.end());
    if (normals) out.normals.insert(out.normals.end(), m.normals.begin(), m.normals.end());
    if (uvs) out.uvs.insert(out.uvs.end(), m.uvs.begin(), m.uvs.end());
    if (colors) out.colors.insert(out.colors.end(), m.colors.begin(), m.colors.end());
    for (const auto& t : m.triangles) out.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  }
  return out;
}

}  // namespace dome
