// Small open and closed meshes with known flattenings for the
// parameterisation tests.
#pragma once
#include "dome/datasets/mesh.h"
#include "dome/datasets/random.h"

#include <Eigen/Geometry>

#include <array>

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

// A hull-like mesh: marching tetrahedra (each grid cube cut into the six
// tetrahedra around its main diagonal, so neighbouring cubes agree on every
// face) over `cells`^3 cubes of the box [-1, 1]^3 * half, of the field f
// (inside where f < 0), vertices where f crosses zero along the grid edges.
// Like a carved hull, it has the grid's staircase of triangle shapes and
// slivers, and is closed and outward oriented.
template <typename Field>
TriangleMesh marchingTetrahedra(const Field& f, double half, int cells) {
  const int n = cells + 1;
  const double step = 2 * half / cells;
  auto point = [&](int i, int j, int k) { return Eigen::Vector3d(-half + i * step, -half + j * step, -half + k * step); };
  std::vector<double> value(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        double v = f(point(i, j, k));
        if (std::abs(v) < 1e-9) v = 1e-9;  // no vertex exactly on the surface
        value[(size_t(k) * n + j) * n + i] = v;
      }
  TriangleMesh m;
  std::map<std::pair<size_t, size_t>, int> edgeVertex;
  auto vertexOn = [&](size_t a, size_t b, const Eigen::Vector3d& pa, const Eigen::Vector3d& pb) {
    const auto key = std::make_pair(std::min(a, b), std::max(a, b));
    auto it = edgeVertex.find(key);
    if (it != edgeVertex.end()) return it->second;
    const double t = value[a] / (value[a] - value[b]);
    m.positions.push_back((pa + t * (pb - pa)).cast<float>());
    return edgeVertex[key] = int(m.positions.size()) - 1;
  };
  static const int tets[6][4] = {{0, 1, 3, 7}, {0, 3, 2, 7}, {0, 2, 6, 7}, {0, 6, 4, 7}, {0, 4, 5, 7}, {0, 5, 1, 7}};
  for (int k = 0; k < cells; ++k)
    for (int j = 0; j < cells; ++j)
      for (int i = 0; i < cells; ++i)
        for (const auto& tet : tets) {
          size_t id[4];
          Eigen::Vector3d p[4];
          std::vector<int> in, out;
          for (int c = 0; c < 4; ++c) {
            const int dx = tet[c] & 1, dy = (tet[c] >> 1) & 1, dz = (tet[c] >> 2) & 1;
            id[c] = (size_t(k + dz) * n + (j + dy)) * n + (i + dx);
            p[c] = point(i + dx, j + dy, k + dz);
            (value[id[c]] < 0 ? in : out).push_back(c);
          }
          if (in.empty() || out.empty()) continue;
          auto emit = [&](int a, int b, int c, const Eigen::Vector3d& outward) {
            const Eigen::Vector3d pa = m.positions[a].cast<double>(), pb = m.positions[b].cast<double>(),
                                  pc = m.positions[c].cast<double>();
            if ((pb - pa).cross(pc - pa).dot(outward) < 0) std::swap(b, c);
            m.triangles.emplace_back(a, b, c);
          };
          Eigen::Vector3d outward = Eigen::Vector3d::Zero();
          for (int o : out) outward += p[o] / double(out.size());
          for (int q : in) outward -= p[q] / double(in.size());
          if (in.size() == 1 || out.size() == 1) {
            const bool single = in.size() == 1;
            const int apex = single ? in[0] : out[0];
            const std::vector<int>& rest = single ? out : in;
            int v[3];
            for (int r = 0; r < 3; ++r) v[r] = vertexOn(id[apex], id[rest[r]], p[apex], p[rest[r]]);
            emit(v[0], v[1], v[2], outward);
          } else {
            // Two in, two out: the quad through the four crossing edges, in cyclic order.
            const int a = vertexOn(id[in[0]], id[out[0]], p[in[0]], p[out[0]]);
            const int b = vertexOn(id[in[0]], id[out[1]], p[in[0]], p[out[1]]);
            const int c = vertexOn(id[in[1]], id[out[1]], p[in[1]], p[out[1]]);
            const int d = vertexOn(id[in[1]], id[out[0]], p[in[1]], p[out[0]]);
            emit(a, b, c, outward);
            emit(a, c, d, outward);
          }
        }
  return m;
}

// Which chart owns each texel of a width x height atlas whose centre is
// within `reach` texels (in each axis) of one of the chart's triangles (in
// atlas coordinates), found by sampling: reach 0.5 gives the texels a chart
// touches, reach = gutter those its bilinear lookups read. A square counts
// as touched when one of its 9 x 9 grid points is in a triangle, or a
// triangle corner or one of 33 points along each edge is in the square.
// `outside` counts owned texels beyond the atlas, `shared` texels two charts claim.
struct TexelOwners {
  std::vector<int> owner;  // -1: none
  int outside = 0, shared = 0;
};
inline bool pointInTriangle(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                            const Eigen::Vector2d& c) {
  auto side = [](const Eigen::Vector2d& o, const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
    return (u.x() - o.x()) * (v.y() - o.y()) - (u.y() - o.y()) * (v.x() - o.x());
  };
  const double d1 = side(a, b, p), d2 = side(b, c, p), d3 = side(c, a, p);
  return (d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0);
}
inline TexelOwners texelOwners(int width, int height, const std::vector<std::vector<std::array<Eigen::Vector2d, 3>>>& charts,
                               double reach) {
  TexelOwners out;
  out.owner.assign(size_t(width) * height, -1);
  for (size_t c = 0; c < charts.size(); ++c)
    for (const std::array<Eigen::Vector2d, 3>& v : charts[c]) {
      const Eigen::Vector2d lo = v[0].cwiseMin(v[1]).cwiseMin(v[2]), hi = v[0].cwiseMax(v[1]).cwiseMax(v[2]);
      for (int j = int(std::floor(lo.y() - reach)) - 1; j <= int(std::floor(hi.y() + reach)) + 1; ++j)
        for (int i = int(std::floor(lo.x() - reach)) - 1; i <= int(std::floor(hi.x() + reach)) + 1; ++i) {
          const double x0 = i + 0.5 - reach, y0 = j + 0.5 - reach, side = 2 * reach;
          auto inSquare = [&](const Eigen::Vector2d& q) {
            return q.x() >= x0 && q.x() <= x0 + side && q.y() >= y0 && q.y() <= y0 + side;
          };
          bool touched = false;
          for (int e = 0; e < 3 && !touched; ++e)
            for (int k = 0; k <= 32 && !touched; ++k) touched = inSquare(v[e] + (v[(e + 1) % 3] - v[e]) * (k / 32.0));
          for (int s = 0; s <= 8 && !touched; ++s)
            for (int r = 0; r <= 8 && !touched; ++r)
              touched = pointInTriangle(Eigen::Vector2d(x0 + side * r / 8, y0 + side * s / 8), v[0], v[1], v[2]);
          if (!touched) continue;
          if (!(i >= 0 && j >= 0 && i < width && j < height)) {
            ++out.outside;
            continue;
          }
          int& o = out.owner[size_t(j) * width + i];
          if (o >= 0 && o != int(c)) ++out.shared;
          o = int(c);
        }
    }
  return out;
}

}  // namespace dome::btf::testing
