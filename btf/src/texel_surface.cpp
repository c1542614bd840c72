#include "dome/btf/texel_surface.h"

#include "dome/datasets/error.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dome::btf {
namespace {

// Barycentric coordinates of q in the triangle (a, b, c).
Eigen::Vector3d barycentric(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                            const Eigen::Vector2d& q) {
  const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
  if (det == 0) return {-1, -1, -1};
  const double l1 = ((q.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (q.y() - a.y())) / det;
  const double l2 = ((b.x() - a.x()) * (q.y() - a.y()) - (q.x() - a.x()) * (b.y() - a.y())) / det;
  return {1 - l1 - l2, l1, l2};
}

// Closest point of the segment ab to q, as the parameter along ab.
double segmentParameter(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& q) {
  const Eigen::Vector2d d = b - a;
  const double len2 = d.squaredNorm();
  return len2 > 0 ? std::clamp((q - a).dot(d) / len2, 0.0, 1.0) : 0.0;
}

// Barycentric coordinates of the closest point of the triangle's boundary to
// q (q outside it).
Eigen::Vector3d closestOnTriangle(const Eigen::Vector2d* v, const Eigen::Vector2d& q) {
  Eigen::Vector3d best(1, 0, 0);
  double bestD = std::numeric_limits<double>::infinity();
  for (int e = 0; e < 3; ++e) {
    const int i = e, j = (e + 1) % 3;
    const double s = segmentParameter(v[i], v[j], q);
    const double d = (v[i] + s * (v[j] - v[i]) - q).squaredNorm();
    if (d < bestD) {
      bestD = d;
      best.setZero();
      best[i] = 1 - s, best[j] = s;
    }
  }
  return best;
}

// Separating-axis test of a triangle against the square [x0, x1] x [y0, y1]
// (the square's own axes are tested by the caller's bounding box).
bool overlapsSquare(const Eigen::Vector2d* v, double x0, double y0, double x1, double y1) {
  const Eigen::Vector2d corner[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector2d d = v[(e + 1) % 3] - v[e];
    const Eigen::Vector2d axis(-d.y(), d.x());
    double tmin = 1e300, tmax = -1e300;
    for (int k = 0; k < 3; ++k) tmin = std::min(tmin, axis.dot(v[k])), tmax = std::max(tmax, axis.dot(v[k]));
    double bmin = 1e300, bmax = -1e300;
    for (const Eigen::Vector2d& c : corner) bmin = std::min(bmin, axis.dot(c)), bmax = std::max(bmax, axis.dot(c));
    if (bmax < tmin || bmin > tmax) return false;
  }
  return true;
}

bool overlapsTexel(const Eigen::Vector2d* v, int i, int j) { return overlapsSquare(v, i, j, i + 1.0, j + 1.0); }

}  // namespace

size_t TexelSurface::count(TexelKind k) const {
  return size_t(std::count(kind.begin(), kind.end(), uint8_t(k)));
}

TexelSurface computeTexelSurface(const TriangleMesh& uvMesh, const std::vector<int>& chartOfFace, int width,
                                 int height, int gutter) {
  if (width <= 0 || height <= 0) throw InputError("texel surface: empty atlas");
  if (uvMesh.uvs.size() != uvMesh.vertexCount()) throw InputError("texel surface: the mesh has no per-vertex uvs");
  if (chartOfFace.size() != uvMesh.triangleCount()) throw InputError("texel surface: one chart id per face needed");
  const std::vector<Eigen::Vector3f> normals =
      uvMesh.normals.size() == uvMesh.vertexCount() ? uvMesh.normals : computeVertexNormals(uvMesh);
  const size_t texels = size_t(width) * height;
  TexelSurface s;
  s.width = width, s.height = height;
  for (auto* a : {&s.px, &s.py, &s.pz, &s.nx, &s.ny, &s.nz, &s.tx, &s.ty, &s.tz, &s.bx, &s.by, &s.bz}) a->assign(texels, 0.f);
  s.chart.assign(texels, -1);
  s.triangle.assign(texels, -1);
  s.kind.assign(texels, uint8_t(TexelKind::Empty));

  // Per texel the best triangle: interior ones by their smallest barycentric
  // coordinate (most inside wins), edge ones by distance; ties go to the
  // lower triangle index, so the result does not depend on visiting order.
  std::vector<double> score(texels, -std::numeric_limits<double>::infinity());
  std::vector<Eigen::Vector3d> weights(texels);
  const Eigen::Vector2d scale(width, height);
  auto atlasOf = [&](int v) { return Eigen::Vector2d(uvMesh.uvs[v].cast<double>().cwiseProduct(scale)); };
  for (size_t t = 0; t < uvMesh.triangleCount(); ++t) {
    const Eigen::Vector3i& tri = uvMesh.triangles[t];
    const Eigen::Vector2d v[3] = {atlasOf(tri[0]), atlasOf(tri[1]), atlasOf(tri[2])};
    const Eigen::Vector2d lo = v[0].cwiseMin(v[1]).cwiseMin(v[2]), hi = v[0].cwiseMax(v[1]).cwiseMax(v[2]);
    const int i0 = std::max(0, int(std::floor(lo.x()))), i1 = std::min(width - 1, int(std::floor(hi.x())));
    const int j0 = std::max(0, int(std::floor(lo.y()))), j1 = std::min(height - 1, int(std::floor(hi.y())));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const size_t k = s.index(i, j);
        const Eigen::Vector2d q(i + 0.5, j + 0.5);
        const Eigen::Vector3d b = barycentric(v[0], v[1], v[2], q);
        double sc;
        Eigen::Vector3d w;
        if (b.minCoeff() >= 0) {
          sc = b.minCoeff();  // >= 0: interior
          w = b;
        } else {
          if (!overlapsTexel(v, i, j)) continue;
          w = closestOnTriangle(v, q);
          sc = -1 - (w[0] * v[0] + w[1] * v[1] + w[2] * v[2] - q).norm();  // < -1: edge
        }
        if (sc > score[k]) score[k] = sc, weights[k] = w, s.triangle[k] = int(t);
      }
  }

  auto fill = [&](size_t k) {
    const int t = s.triangle[k];
    const Eigen::Vector3i& tri = uvMesh.triangles[t];
    const Eigen::Vector3d& w = weights[k];
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      p += w[i] * uvMesh.positions[tri[i]].cast<double>();
      n += w[i] * normals[tri[i]].cast<double>();
    }
    const Eigen::Vector3d p0 = uvMesh.positions[tri[0]].cast<double>();
    const Eigen::Vector3d e1 = uvMesh.positions[tri[1]].cast<double>() - p0, e2 = uvMesh.positions[tri[2]].cast<double>() - p0;
    if (!(n.norm() > 0)) n = e1.cross(e2);
    n.normalize();
    // dp/du: solve [e1 e2] = D [a1 a2] for the 3x2 Jacobian D of the chart map.
    Eigen::Matrix2d a;
    a.col(0) = atlasOf(tri[1]) - atlasOf(tri[0]);
    a.col(1) = atlasOf(tri[2]) - atlasOf(tri[0]);
    Eigen::Vector3d tangent = Eigen::Vector3d::Zero();
    if (a.determinant() != 0) {
      Eigen::Matrix<double, 3, 2> e;
      e << e1, e2;
      tangent = (e * a.inverse()).col(0);
    }
    tangent -= n * n.dot(tangent);
    if (!(tangent.norm() > 1e-12 * (e1.norm() + e2.norm()))) {  // degenerate: any frame around n
      tangent = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
      tangent -= n * n.dot(tangent);
    }
    tangent.normalize();
    const Eigen::Vector3d bitangent = n.cross(tangent);
    s.px[k] = float(p.x()), s.py[k] = float(p.y()), s.pz[k] = float(p.z());
    s.nx[k] = float(n.x()), s.ny[k] = float(n.y()), s.nz[k] = float(n.z());
    s.tx[k] = float(tangent.x()), s.ty[k] = float(tangent.y()), s.tz[k] = float(tangent.z());
    s.bx[k] = float(bitangent.x()), s.by[k] = float(bitangent.y()), s.bz[k] = float(bitangent.z());
    s.chart[k] = chartOfFace[t];
    s.kind[k] = uint8_t(score[k] >= 0 ? TexelKind::Interior : TexelKind::Edge);
  };
#pragma omp parallel for schedule(static)
  for (long long k = 0; k < (long long)texels; ++k)
    if (s.triangle[k] >= 0) fill(size_t(k));

  // Gutter: an empty texel whose centre is within `gutter` texels (in each
  // axis) of a chart triangle belongs to the nearest such triangle's chart
  // (distance from the centre, ties to the lower triangle) and copies that
  // chart's nearest Interior or Edge texel (ties to the lower index).
  if (gutter <= 0) return s;
  std::vector<double> gutterDistance(texels, std::numeric_limits<double>::infinity());
  std::vector<int> gutterTriangle(texels, -1);
  for (size_t t = 0; t < uvMesh.triangleCount(); ++t) {
    const Eigen::Vector3i& tri = uvMesh.triangles[t];
    const Eigen::Vector2d v[3] = {atlasOf(tri[0]), atlasOf(tri[1]), atlasOf(tri[2])};
    const Eigen::Vector2d lo = v[0].cwiseMin(v[1]).cwiseMin(v[2]), hi = v[0].cwiseMax(v[1]).cwiseMax(v[2]);
    // Centres c with lo - gutter <= c <= hi + gutter.
    const int i0 = std::max(0, int(std::ceil(lo.x() - gutter - 0.5))), i1 = std::min(width - 1, int(std::floor(hi.x() + gutter - 0.5)));
    const int j0 = std::max(0, int(std::ceil(lo.y() - gutter - 0.5))), j1 = std::min(height - 1, int(std::floor(hi.y() + gutter - 0.5)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const size_t k = s.index(i, j);
        if (s.triangle[k] >= 0) continue;
        const Eigen::Vector2d q(i + 0.5, j + 0.5);
        if (!overlapsSquare(v, q.x() - gutter, q.y() - gutter, q.x() + gutter, q.y() + gutter)) continue;
        const Eigen::Vector3d w = closestOnTriangle(v, q);
        const double d = (w[0] * v[0] + w[1] * v[1] + w[2] * v[2] - q).norm();
        if (d < gutterDistance[k]) gutterDistance[k] = d, gutterTriangle[k] = int(t);
      }
  }
  std::vector<int64_t> source(texels, -1);
  const int reach = gutter + 1;  // a chart within `gutter` of a centre touches a texel this close
#pragma omp parallel for schedule(static)
  for (long long k = 0; k < (long long)texels; ++k) {
    if (gutterTriangle[size_t(k)] < 0) continue;
    const int chart = chartOfFace[size_t(gutterTriangle[size_t(k)])];
    const int i = int(k % width), j = int(k / width);
    int64_t best = -1;
    long long bestD = std::numeric_limits<long long>::max();
    for (int nj = std::max(0, j - reach); nj <= std::min(height - 1, j + reach); ++nj)
      for (int ni = std::max(0, i - reach); ni <= std::min(width - 1, i + reach); ++ni) {
        const size_t n = s.index(ni, nj);
        if (s.triangle[n] < 0 || s.chart[n] != chart) continue;
        const long long d = (long long)(ni - i) * (ni - i) + (long long)(nj - j) * (nj - j);
        if (d < bestD) bestD = d, best = int64_t(n);  // scanned in index order: ties keep the lower
      }
    source[size_t(k)] = best;
  }
  for (size_t k = 0; k < texels; ++k) {
    const int64_t src = source[k];
    if (src < 0) continue;
    for (auto* a : {&s.px, &s.py, &s.pz, &s.nx, &s.ny, &s.nz, &s.tx, &s.ty, &s.tz, &s.bx, &s.by, &s.bz}) (*a)[k] = (*a)[size_t(src)];
    s.chart[k] = s.chart[size_t(src)];
    s.triangle[k] = s.triangle[size_t(src)];
    s.kind[k] = uint8_t(TexelKind::Gutter);
  }
  return s;
}

}  // namespace dome::btf
