#include "dome/btf/chart_flattening.h"
#include "mesh_edges.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace dome::btf {
namespace {

// Per triangle: area and the gradients of the three barycentric functions in
// the triangle's own orthonormal frame (x along p0->p1, y = n x x).
struct TriangleGradients {
  double area = 0;
  bool degenerate = true;
  Eigen::Vector2d g[3];
};

std::vector<TriangleGradients> triangleGradients(const std::vector<Eigen::Vector3d>& p,
                                                 const std::vector<Eigen::Vector3i>& tris) {
  std::vector<TriangleGradients> out(tris.size());
  double meanArea = 0;
  for (size_t t = 0; t < tris.size(); ++t) {
    const Eigen::Vector3d e1 = p[tris[t][1]] - p[tris[t][0]], e2 = p[tris[t][2]] - p[tris[t][0]];
    const double l1 = e1.norm();
    TriangleGradients& tg = out[t];
    tg.area = 0.5 * e1.cross(e2).norm();
    meanArea += tg.area;
    if (!(l1 > 0) || !(tg.area > 0)) continue;
    const Eigen::Vector3d x = e1 / l1, y = e1.cross(e2).normalized().cross(x);
    const Eigen::Vector2d q[3] = {{0, 0}, {l1, 0}, {e2.dot(x), e2.dot(y)}};
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector2d e = q[(i + 2) % 3] - q[(i + 1) % 3];  // edge opposite i, counter-clockwise
      tg.g[i] = Eigen::Vector2d(-e.y(), e.x()) / (2 * tg.area);
    }
    tg.degenerate = false;
  }
  meanArea /= std::max<size_t>(1, tris.size());
  // Slivers far below the chart's scale give ill-conditioned gradients; they
  // are held by weak springs instead (see below).
  for (TriangleGradients& tg : out)
    if (tg.area < 1e-10 * meanArea) tg.degenerate = true;
  return out;
}

// Edges of degenerate triangles become weak springs so that a vertex only
// such triangles touch stays determined; charts without them are unaffected.
double springWeight(const std::vector<TriangleGradients>& tg) {
  double mean = 0;
  int count = 0;
  for (const TriangleGradients& t : tg)
    if (!t.degenerate) mean += t.area * t.g[0].squaredNorm(), ++count;
  return 1e-6 * (count ? mean / count : 1.0);
}

std::vector<int> boundaryVertices(const std::vector<Eigen::Vector3i>& tris) {
  std::unordered_map<uint64_t, int> uses;
  for (const Eigen::Vector3i& t : tris)
    for (int i = 0; i < 3; ++i) ++uses[undirectedEdgeKey(t[i], t[(i + 1) % 3])];
  std::vector<int> out;
  for (const Eigen::Vector3i& t : tris)
    for (int i = 0; i < 3; ++i)
      if (uses[undirectedEdgeKey(t[i], t[(i + 1) % 3])] == 1) out.push_back(t[i]);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

double orient(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

}  // namespace

std::vector<Eigen::Vector2d> flattenLscm(const std::vector<Eigen::Vector3d>& positions,
                                         const std::vector<Eigen::Vector3i>& triangles) {
  const int n = int(positions.size());
  std::vector<Eigen::Vector2d> uv(n, Eigen::Vector2d::Zero());
  if (n < 3 || triangles.empty()) return uv;
  // Pins: two boundary vertices far apart (two farthest-point sweeps).
  std::vector<int> candidates = boundaryVertices(triangles);
  if (candidates.size() < 2) {
    candidates.resize(n);
    for (int i = 0; i < n; ++i) candidates[i] = i;
  }
  auto farthestFrom = [&](int from) {
    int best = candidates[0];
    for (int c : candidates)
      if ((positions[c] - positions[from]).squaredNorm() > (positions[best] - positions[from]).squaredNorm()) best = c;
    return best;
  };
  const int pinA = farthestFrom(candidates[0]);
  const int pinB = farthestFrom(pinA);
  const double pinDistance = (positions[pinB] - positions[pinA]).norm();

  // Unknowns: u of every vertex then v; the four pinned ones are constants.
  std::vector<int> freeIndex(2 * n, -1);
  int freeCount = 0;
  for (int k = 0; k < 2 * n; ++k) {
    const int v = k % n;
    if (v != pinA && v != pinB) freeIndex[k] = freeCount++;
  }
  Eigen::VectorXd pinned = Eigen::VectorXd::Zero(2 * n);
  pinned[pinB] = pinDistance;

  const std::vector<TriangleGradients> tg = triangleGradients(positions, triangles);
  const double spring = springWeight(tg);
  // Rows of the Cauchy-Riemann residuals sqrt(A) (u_x - v_y) and
  // sqrt(A) (u_y + v_x), accumulated straight into the normal equations.
  std::vector<Eigen::Triplet<double>> normal;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(freeCount);
  std::vector<std::pair<int, double>> row;
  auto addRow = [&]() {
    double constant = 0;
    for (auto [k, a] : row)
      if (freeIndex[k] < 0) constant += a * pinned[k];
    for (auto [k, a] : row) {
      if (freeIndex[k] < 0) continue;
      rhs[freeIndex[k]] -= a * constant;
      for (auto [l, b] : row)
        if (freeIndex[l] >= 0) normal.emplace_back(freeIndex[k], freeIndex[l], a * b);
    }
  };
  for (size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    if (tg[t].degenerate) {
      for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 2; ++c) {
          row = {{c * n + tri[i], std::sqrt(spring)}, {c * n + tri[(i + 1) % 3], -std::sqrt(spring)}};
          addRow();
        }
      continue;
    }
    const double w = std::sqrt(tg[t].area);
    row.clear();
    for (int i = 0; i < 3; ++i) row.emplace_back(tri[i], w * tg[t].g[i].x()), row.emplace_back(n + tri[i], -w * tg[t].g[i].y());
    addRow();
    row.clear();
    for (int i = 0; i < 3; ++i) row.emplace_back(tri[i], w * tg[t].g[i].y()), row.emplace_back(n + tri[i], w * tg[t].g[i].x());
    addRow();
  }
  Eigen::SparseMatrix<double> a(freeCount, freeCount);
  a.setFromTriplets(normal.begin(), normal.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(a);
  if (solver.info() != Eigen::Success) throw std::runtime_error("LSCM: factorisation failed");
  const Eigen::VectorXd x = solver.solve(rhs);
  for (int k = 0; k < 2 * n; ++k) {
    const double value = freeIndex[k] >= 0 ? x[freeIndex[k]] : pinned[k];
    uv[k % n][k / n] = value;
  }
  return uv;
}

void refineArap(const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Vector3i>& triangles,
                std::vector<Eigen::Vector2d>& uv, int iterations) {
  const int n = int(positions.size());
  if (iterations <= 0 || n < 3) return;
  const std::vector<TriangleGradients> tg = triangleGradients(positions, triangles);
  const double spring = springWeight(tg);
  // Energy sum_t A_t |J_t - R_t|^2: its normal matrix is the cotangent
  // Laplacian sum_t A_t g_i . g_j, the same every iteration, so it is
  // factored once. Vertex 0 is fixed to remove the translation.
  const int fixed = 0;
  auto freeOf = [&](int v) { return v < fixed ? v : v - 1; };
  std::vector<Eigen::Triplet<double>> entries;
  for (size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        if (tri[i] == fixed || tri[j] == fixed) continue;
        const double value = tg[t].degenerate ? (i == j ? 2 * spring : -spring) : tg[t].area * tg[t].g[i].dot(tg[t].g[j]);
        entries.emplace_back(freeOf(tri[i]), freeOf(tri[j]), value);
      }
  }
  Eigen::SparseMatrix<double> l(n - 1, n - 1);
  l.setFromTriplets(entries.begin(), entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(l);
  if (solver.info() != Eigen::Success) return;  // keeps the input map
  for (int it = 0; it < iterations; ++it) {
    Eigen::MatrixX2d rhs = Eigen::MatrixX2d::Zero(n - 1, 2);
    for (size_t t = 0; t < triangles.size(); ++t) {
      const Eigen::Vector3i& tri = triangles[t];
      if (tg[t].degenerate) {
        // Springs pull towards zero edge length; their pull on the fixed vertex moves to the rhs.
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            if (i != j && tri[i] != fixed && tri[j] == fixed) rhs.row(freeOf(tri[i])) += spring * uv[fixed].transpose();
        continue;
      }
      Eigen::Matrix2d jac = Eigen::Matrix2d::Zero();
      for (int i = 0; i < 3; ++i) jac += uv[tri[i]] * tg[t].g[i].transpose();
      const Eigen::JacobiSVD<Eigen::Matrix2d> svd(jac, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix2d u = svd.matrixU();
      if ((u * svd.matrixV().transpose()).determinant() < 0) u.col(1) *= -1;
      const Eigen::Matrix2d r = u * svd.matrixV().transpose();
      for (int i = 0; i < 3; ++i) {
        if (tri[i] == fixed) continue;
        Eigen::Vector2d b = tg[t].area * (r * tg[t].g[i]);
        for (int j = 0; j < 3; ++j)
          if (tri[j] == fixed) b -= tg[t].area * tg[t].g[i].dot(tg[t].g[j]) * uv[fixed];
        rhs.row(freeOf(tri[i])) += b.transpose();
      }
    }
    const Eigen::MatrixX2d x = solver.solve(rhs);
    for (int v = 0; v < n; ++v)
      if (v != fixed) uv[v] = x.row(freeOf(v)).transpose();
  }
}

int countFlippedTriangles(const std::vector<Eigen::Vector3i>& triangles, const std::vector<Eigen::Vector2d>& uv) {
  int flipped = 0;
  for (const Eigen::Vector3i& t : triangles) flipped += !(orient(uv[t[0]], uv[t[1]], uv[t[2]]) > 0);
  return flipped;
}

bool boundaryOverlaps(const std::vector<Eigen::Vector3i>& triangles, const std::vector<Eigen::Vector2d>& uv) {
  std::unordered_map<uint64_t, int> uses;
  for (const Eigen::Vector3i& t : triangles)
    for (int i = 0; i < 3; ++i) ++uses[undirectedEdgeKey(t[i], t[(i + 1) % 3])];
  std::vector<std::pair<int, int>> edges;
  for (const Eigen::Vector3i& t : triangles)
    for (int i = 0; i < 3; ++i)
      if (uses[undirectedEdgeKey(t[i], t[(i + 1) % 3])] == 1) edges.emplace_back(t[i], t[(i + 1) % 3]);
  // Sweep over x: only edges whose x ranges overlap are tested.
  std::sort(edges.begin(), edges.end(), [&](auto a, auto b) {
    return std::min(uv[a.first].x(), uv[a.second].x()) < std::min(uv[b.first].x(), uv[b.second].x());
  });
  for (size_t i = 0; i < edges.size(); ++i) {
    const Eigen::Vector2d &a = uv[edges[i].first], &b = uv[edges[i].second];
    const double maxX = std::max(a.x(), b.x());
    for (size_t j = i + 1; j < edges.size(); ++j) {
      const Eigen::Vector2d &c = uv[edges[j].first], &d = uv[edges[j].second];
      if (std::min(c.x(), d.x()) > maxX) break;
      if (edges[i].first == edges[j].first || edges[i].first == edges[j].second ||
          edges[i].second == edges[j].first || edges[i].second == edges[j].second)
        continue;
      if (orient(a, b, c) * orient(a, b, d) < 0 && orient(c, d, a) * orient(c, d, b) < 0) return true;
    }
  }
  return false;
}

FlatChart flattenChart(const TriangleMesh& mesh, const std::vector<int>& faces, const ChartFlatteningOptions& options) {
  FlatChart chart;
  chart.faces = faces;
  std::unordered_map<int, int> local;
  for (int f : faces) {
    Eigen::Vector3i t;
    for (int i = 0; i < 3; ++i) {
      const int v = mesh.triangles[f][i];
      auto it = local.find(v);
      if (it == local.end()) {
        it = local.emplace(v, int(chart.meshVertex.size())).first;
        chart.meshVertex.push_back(v);
        chart.positions.push_back(mesh.positions[v].cast<double>());
      }
      t[i] = it->second;
    }
    chart.triangles.push_back(t);
  }
  try {
    chart.uv = flattenLscm(chart.positions, chart.triangles);
  } catch (const std::runtime_error&) {
    // Numerically singular system (degenerate input): project onto the plane
    // of the mean normal instead; the flip check below decides if it is usable.
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3i& t : chart.triangles)
      normal += (chart.positions[t[1]] - chart.positions[t[0]]).cross(chart.positions[t[2]] - chart.positions[t[0]]);
    normal = normal.norm() > 0 ? Eigen::Vector3d(normal.normalized()) : Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d x = normal.unitOrthogonal(), y = normal.cross(x);
    chart.uv.clear();
    for (const Eigen::Vector3d& p : chart.positions) chart.uv.emplace_back(p.dot(x), p.dot(y));
  }
  chart.flipped = countFlippedTriangles(chart.triangles, chart.uv);
  chart.overlaps = chart.flipped == 0 && boundaryOverlaps(chart.triangles, chart.uv);
  if (options.arapIterations > 0) {
    std::vector<Eigen::Vector2d> refined = chart.uv;
    refineArap(chart.positions, chart.triangles, refined, options.arapIterations);
    const int flipped = countFlippedTriangles(chart.triangles, refined);
    const bool overlaps = flipped == 0 && boundaryOverlaps(chart.triangles, refined);
    if ((flipped == 0 && !overlaps) || !chart.valid()) {
      chart.uv = std::move(refined);
      chart.flipped = flipped;
      chart.overlaps = overlaps;
      chart.arap = true;
    }
  }
  return chart;
}

}  // namespace dome::btf
