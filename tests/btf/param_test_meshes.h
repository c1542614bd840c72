// Small open and closed meshes with known flattenings for the
// parameterisation tests.
#pragma once
#include "dome/datasets/mesh.h"
#include "dome/datasets/random.h"

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <set>

namespace dome::btf::testing {

// The frame that carries the plane z = 0 into a tilted plane through origin.
inline Eigen::Matrix3d tiltedFrame() {
  return (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) *
          Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A planar patch of nx x ny quads of size `cell`, its interior vertices
// jittered within the plane, laid on the plane tiltedFrame() * (x, y, 0) +
// origin. planar2d receives the in-plane coordinates of every vertex.
inline TriangleMesh makePlanePatch(int nx, int ny, double cell, const Eigen::Vector3d& origin,
                                   std::vector<Eigen::Vector2d>* planar2d = nullptr, double jitter = 0.25) {
  TriangleMesh m;
  const Eigen::Matrix3d frame = tiltedFrame();
  Rng rng(7);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      Eigen::Vector2d q(i * cell, j * cell);
      if (i > 0 && j > 0 && i < nx && j < ny)
        q += cell * jitter * Eigen::Vector2d(2 * rng.uniformDouble() - 1, 2 * rng.uniformDouble() - 1);
      if (planar2d) planar2d->push_back(q);
      m.positions.push_back((frame * Eigen::Vector3d(q.x(), q.y(), 0) + origin).cast<float>());
    }
  auto id = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

// An open cylinder segment of radius r over `angle` radians and height h,
// outward oriented; its vertices lie on rulings so the triangulation is
// exactly developable. closed: a full tube (angle 2 pi, seam shared).
inline TriangleMesh makeCylinder(double r, double angle, double h, int na, int nh, bool closed = false) {
  TriangleMesh m;
  const int columns = closed ? na : na + 1;
  for (int j = 0; j <= nh; ++j)
    for (int i = 0; i < columns; ++i) {
      const double a = angle * i / na;
      m.positions.emplace_back(float(r * std::cos(a)), float(r * std::sin(a)), float(h * j / nh));
    }
  auto id = [&](int i, int j) { return j * columns + (i % columns); };
  for (int j = 0; j < nh; ++j)
    for (int i = 0; i < na; ++i) {
      m.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

inline std::vector<Eigen::Vector3d> positionsOf(const TriangleMesh& m) {
  std::vector<Eigen::Vector3d> p;
  for (const Eigen::Vector3f& v : m.positions) p.push_back(v.cast<double>());
  return p;
}

// Topology of a set of faces by walking boundary half-edges (independent of
// the library's union-find check): euler = V - E + F, loops = number of
// boundary cycles, simple = every boundary vertex starts one boundary half-edge.
struct DiscCheck {
  int euler = 0, loops = 0;
  bool simple = true;
};
inline DiscCheck checkDisc(const std::vector<Eigen::Vector3i>& triangles, const std::vector<int>& faces) {
  std::set<std::pair<int, int>> half;
  std::set<int> vertices;
  for (int f : faces)
    for (int i = 0; i < 3; ++i) half.emplace(triangles[f][i], triangles[f][(i + 1) % 3]), vertices.insert(triangles[f][i]);
  std::set<std::pair<int, int>> edges;
  std::map<int, std::vector<int>> next;  // boundary half-edges a -> b
  for (auto [a, b] : half) {
    edges.emplace(std::min(a, b), std::max(a, b));
    if (!half.count({b, a})) next[a].push_back(b);
  }
  DiscCheck c;
  c.euler = int(vertices.size()) - int(edges.size()) + int(faces.size());
  std::set<int> visited;
  for (auto& [v, outs] : next) {
    if (outs.size() != 1) c.simple = false;
    if (visited.count(v)) continue;
    ++c.loops;
    for (int w = v; !visited.count(w) && next.count(w); w = next[w].front()) visited.insert(w);
  }
  return c;
}

}  // namespace dome::btf::testing
