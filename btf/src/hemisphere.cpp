#include "dome/btf/hemisphere.h"

#include <Eigen/Dense>

#include <algorithm>
#include <vector>
#include <cmath>
#include <map>
#include <stdexcept>

namespace dome::btf {

Eigen::Vector3f directionFromParabolic(const Eigen::Vector2f& p) {
  float r2 = p.squaredNorm();
  return Eigen::Vector3f(2 * p.x(), 2 * p.y(), 1 - r2) / (1 + r2);
}

namespace {

// Incremental 3D convex hull (points in general position up to coplanar
// faces, which are split arbitrarily: any split is a Delaunay one).
std::vector<std::array<int, 3>> convexHull(const std::vector<Eigen::Vector3d>& p) {
  const double eps = 1e-10;
  int n = int(p.size());
  // Initial tetrahedron from extreme points.
  int a = 0, b = -1, c = -1, d = -1;
  double best = 0;
  for (int i = 1; i < n; ++i)
    if ((p[i] - p[a]).norm() > best) best = (p[i] - p[a]).norm(), b = i;
  best = 0;
  for (int i = 0; i < n; ++i) {
    double dist = (p[i] - p[a]).cross(p[b] - p[a]).norm();
    if (dist > best) best = dist, c = i;
  }
  best = 0;
  Eigen::Vector3d normal = (p[b] - p[a]).cross(p[c] - p[a]).normalized();
  for (int i = 0; i < n; ++i) {
    double dist = std::abs(normal.dot(p[i] - p[a]));
    if (dist > best) best = dist, d = i;
  }
  if (b < 0 || c < 0 || d < 0 || best < 1e-8) throw std::invalid_argument("direction layout is degenerate (coplanar)");
  Eigen::Vector3d centre = (p[a] + p[b] + p[c] + p[d]) / 4;
  struct Face {
    std::array<int, 3> v;
    Eigen::Vector3d n;
    double offset;
    bool alive = true;
  };
  std::vector<Face> faces;
  auto addFace = [&](int i, int j, int k) {
    Face f;
    f.v = {i, j, k};
    f.n = (p[j] - p[i]).cross(p[k] - p[i]);
    if (f.n.dot(p[i] - centre) < 0) {
      std::swap(f.v[1], f.v[2]);
      f.n = -f.n;
    }
    f.n.normalize();
    f.offset = f.n.dot(p[f.v[0]]);
    faces.push_back(f);
  };
  addFace(a, b, c);
  addFace(a, b, d);
  addFace(a, c, d);
  addFace(b, c, d);
  for (int i = 0; i < n; ++i) {
    if (i == a || i == b || i == c || i == d) continue;
    std::vector<int> visible;
    for (int f = 0; f < int(faces.size()); ++f)
      if (faces[f].alive && faces[f].n.dot(p[i]) - faces[f].offset > eps) visible.push_back(f);
    if (visible.empty()) continue;
    std::map<std::pair<int, int>, int> edgeCount;  // directed edges of visible faces
    for (int f : visible)
      for (int e = 0; e < 3; ++e) edgeCount[{faces[f].v[e], faces[f].v[(e + 1) % 3]}]++;
    for (int f : visible) faces[f].alive = false;
    for (const auto& [edge, count] : edgeCount) {
      if (edgeCount.count({edge.second, edge.first})) continue;  // interior to the visible region
      Face f;
      f.v = {edge.first, edge.second, i};
      f.n = (p[edge.second] - p[edge.first]).cross(p[i] - p[edge.first]).normalized();
      f.offset = f.n.dot(p[edge.first]);
      faces.push_back(f);
    }
  }
  std::vector<std::array<int, 3>> out;
  for (const Face& f : faces)
    if (f.alive) out.push_back(f.v);
  return out;
}

}  // namespace

HemisphereTriangulation::HemisphereTriangulation(const std::vector<Eigen::Vector3f>& directions) {
  if (directions.size() < 3) throw std::invalid_argument("direction layout needs at least 3 directions");
  for (const Eigen::Vector3f& d : directions) {
    if (d.z() < -1e-6f) throw std::invalid_argument("direction layout has a direction below the horizon");
    points_.push_back(d.cast<double>().normalized());
  }
  for (size_t i = 0; i < points_.size(); ++i)
    for (size_t j = i + 1; j < points_.size(); ++j)
      if ((points_[i] - points_[j]).norm() < 1e-6) throw std::invalid_argument("direction layout repeats a direction");
  points_.push_back(Eigen::Vector3d(0, 0, -1));  // closure vertex
  faces_ = convexHull(points_);
  std::vector<int> used(points_.size(), 0);
  for (const auto& f : faces_)
    for (int v : f) used[size_t(v)] = 1;
  for (size_t i = 0; i < points_.size(); ++i)
    if (!used[i]) throw std::invalid_argument("direction layout does not surround the normal (direction " + std::to_string(i) + " is not on the hull)");
  // The origin must be strictly inside, so every ray hits exactly one face.
  for (const auto& f : faces_) {
    Eigen::Vector3d n = (points_[size_t(f[1])] - points_[size_t(f[0])]).cross(points_[size_t(f[2])] - points_[size_t(f[0])]);
    if (n.normalized().dot(points_[size_t(f[0])]) < 1e-6)
      throw std::invalid_argument("direction layout does not surround the normal");
  }
  inverse_.resize(faces_.size());
  for (size_t f = 0; f < faces_.size(); ++f) {
    Eigen::Matrix3d m;
    for (int k = 0; k < 3; ++k) m.col(k) = points_[size_t(faces_[f][size_t(k)])];
    inverse_[f] = m.inverse();
  }
  std::map<std::pair<int, int>, int> edgeFace;
  for (size_t f = 0; f < faces_.size(); ++f)
    for (int e = 0; e < 3; ++e) edgeFace[{faces_[f][size_t(e)], faces_[f][size_t((e + 1) % 3)]}] = int(f);
  neighbours_.resize(faces_.size());
  for (size_t f = 0; f < faces_.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      // Edge opposite vertex k runs (k+1 -> k+2); its twin is (k+2 -> k+1).
      auto it = edgeFace.find({faces_[f][size_t((k + 2) % 3)], faces_[f][size_t((k + 1) % 3)]});
      neighbours_[f][size_t(k)] = it == edgeFace.end() ? -1 : it->second;
    }
  buildCells();
}

namespace {
// Range over [a, b] of h(t) = -nz t^2 + 2 nx t (one coordinate's part of the
// edge function below): a quadratic's extremes lie at the ends or its vertex.
void quadraticRange(double nx, double nz, double a, double b, double& lo, double& hi) {
  auto h = [&](double t) { return -nz * t * t + 2 * nx * t; };
  lo = std::min(h(a), h(b));
  hi = std::max(h(a), h(b));
  if (nz != 0) {
    double t = nx / nz;
    if (t > a && t < b) lo = std::min(lo, h(t)), hi = std::max(hi, h(t));
  }
}
}  // namespace

void HemisphereTriangulation::buildCells() {
  const int closure = int(points_.size()) - 1;
  faceData_.resize(faces_.size());
  for (size_t f = 0; f < faces_.size(); ++f) {
    FaceData& d = faceData_[f];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) d.m[3 * r + c] = inverse_[f](r, c);
    d.closureSlot = -1;
    for (int k = 0; k < 3; ++k) {
      d.index[k] = faces_[f][size_t(k)] == closure ? 0 : faces_[f][size_t(k)];
      if (faces_[f][size_t(k)] == closure) d.closureSlot = k;
    }
  }
  // A direction w(p) at parabolic p has w = (2 px, 2 py, 1 - |p|^2) / (1 + |p|^2),
  // so its cone coordinate k on face f, row_k(inverse_f) . w, has the sign of
  // g(p) = 2 nx px + 2 ny py + nz (1 - px^2 - py^2) with n = row_k: separable,
  // so its exact range over a box is the sum of two 1D ranges. A face can
  // meet the box only if every g_k reaches >= 0 there; it covers the box if
  // every g_k stays > 0. Boxes are widened a little so a query rounded into
  // a neighbouring cell still finds its face. Two levels: faces that can meet
  // a block of 8 x 8 cells, then per cell only those.
  auto test = [&](int f, double x0, double x1, double y0, double y1, bool& covers) {
    double low = 1e300, high = 1e300;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d n = inverse_[size_t(f)].row(k).transpose();
      double lx, hx, ly, hy;
      quadraticRange(n.x(), n.z(), x0, x1, lx, hx);
      quadraticRange(n.y(), n.z(), y0, y1, ly, hy);
      double scale = n.norm();
      low = std::min(low, (lx + ly + n.z()) / scale);
      high = std::min(high, (hx + hy + n.z()) / scale);
    }
    covers = low > 1e-9;
    return high >= -1e-9;  // may meet the box
  };
  const int block = 8, blocks = kGrid / block;
  const double cell = 2.0 / kGrid, pad = 1e-4;
  cell_.assign(size_t(kGrid) * kGrid, 0);
  cellFaces_.clear();
  std::vector<int> near;
  std::vector<std::pair<double, int>> found;
  for (int by = 0; by < blocks; ++by)
    for (int bx = 0; bx < blocks; ++bx) {
      near.clear();
      bool covers = false;
      for (int f = 0; f < int(faces_.size()); ++f)
        if (test(f, -1 + bx * block * cell - pad, -1 + (bx + 1) * block * cell + pad, -1 + by * block * cell - pad,
                 -1 + (by + 1) * block * cell + pad, covers))
          near.push_back(f);
      for (int gy = by * block; gy < (by + 1) * block; ++gy)
        for (int gx = bx * block; gx < (bx + 1) * block; ++gx) {
          const double x0 = -1 + gx * cell - pad, x1 = x0 + cell + 2 * pad, y0 = -1 + gy * cell - pad, y1 = y0 + cell + 2 * pad;
          found.clear();
          int covering = -1;
          for (int f : near) {
            if (!test(f, x0, x1, y0, y1, covers)) continue;
            if (covers) covering = f;
            found.push_back({0, f});
          }
          int32_t& entry = cell_[size_t(gy) * kGrid + size_t(gx)];
          if (covering >= 0 || found.size() == 1) {
            entry = covering >= 0 ? covering : found[0].second;
            continue;
          }
          entry = -(1 + int32_t(cellFaces_.size()));
          for (const auto& [key, f] : found) cellFaces_.push_back(f);
          cellFaces_.push_back(-1);
        }
    }
}

double HemisphereTriangulation::coveredCellFraction() const {
  const double cell = 2.0 / kGrid;
  size_t inDisk = 0, covered = 0;
  for (int gy = 0; gy < kGrid; ++gy)
    for (int gx = 0; gx < kGrid; ++gx) {
      double cx = -1 + (gx + 0.5) * cell, cy = -1 + (gy + 0.5) * cell;
      if (cx * cx + cy * cy > 1) continue;
      ++inDisk;
      covered += cell_[size_t(gy) * kGrid + size_t(gx)] >= 0;
    }
  return inDisk ? double(covered) / double(inDisk) : 0.0;
}

int HemisphereTriangulation::walk(int face, const Eigen::Vector3d& w, Eigen::Vector3d& coords) const {
  // Visibility walk: cross the edge opposite the most negative coordinate.
  for (size_t step = 0; step < faces_.size(); ++step) {
    coords = inverse_[size_t(face)] * w;
    int k;
    if (coords.minCoeff(&k) >= -1e-12) return face;
    int next = neighbours_[size_t(face)][size_t(k)];
    if (next < 0) break;
    face = next;
  }
  for (size_t f = 0; f < faces_.size(); ++f)  // fallback, should not happen
    if (inside(int(f), w, coords)) return int(f);
  // Numerically on an edge of every candidate: take the least negative.
  int bestFace = 0;
  double best = -1e300;
  for (size_t f = 0; f < faces_.size(); ++f) {
    Eigen::Vector3d c = inverse_[f] * w;
    if (c.minCoeff() > best) best = c.minCoeff(), bestFace = int(f), coords = c;
  }
  return bestFace;
}

bool HemisphereTriangulation::inside(int face, const Eigen::Vector3d& w, Eigen::Vector3d& coords) const {
  coords = inverse_[size_t(face)] * w;
  return coords.minCoeff() >= -1e-12;
}

int HemisphereTriangulation::locate(const Eigen::Vector3d& w, Eigen::Vector3d& coords) const {
  // Parabolic coordinates of w / |w| (w.z >= 0, so inside the unit disk).
  const double r = 1 / (w.norm() + w.z()), px = w.x() * r, py = w.y() * r;
  const int gx = std::clamp(int((px + 1) * (0.5 * kGrid)), 0, kGrid - 1);
  const int gy = std::clamp(int((py + 1) * (0.5 * kGrid)), 0, kGrid - 1);
  const int32_t entry = cell_[size_t(gy) * kGrid + size_t(gx)];
  auto apply = [&](int f) {
    const double* m = faceData_[size_t(f)].m;
    coords = Eigen::Vector3d(m[0] * w.x() + m[1] * w.y() + m[2] * w.z(), m[3] * w.x() + m[4] * w.y() + m[5] * w.z(),
                             m[6] * w.x() + m[7] * w.y() + m[8] * w.z());
  };
  if (entry >= 0) {  // one face holds every direction of the cell
    apply(entry);
    return entry;
  }
  // Every face that can meet the cell is listed: the first that holds w is
  // its face; if rounding puts w just outside all of them, the least outside.
  int best = -1;
  double bestMin = -1e300;
  Eigen::Vector3d bestCoords;
  for (const int32_t* f = &cellFaces_[size_t(-entry - 1)]; *f >= 0; ++f) {
    apply(*f);
    double m = coords.minCoeff();
    if (m >= -1e-12 * w.norm()) return *f;
    if (m > bestMin) bestMin = m, best = *f, bestCoords = coords;
  }
  if (best >= 0 && bestMin > -1e-9) {
    coords = bestCoords;
    return best;
  }
  return walk(best >= 0 ? best : 0, w, coords);
}

DirectionWeights HemisphereTriangulation::weights(const Eigen::Vector3f& direction) const {
  // Cone coordinates scale with |w| and the weights are normalised, so w
  // need not be unit.
  Eigen::Vector3d w(direction.x(), direction.y(), std::max(0.0f, direction.z()));
  if (!(w.squaredNorm() > 0)) w = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d coords;
  const FaceData& face = faceData_[size_t(locate(w, coords))];
  coords = coords.cwiseMax(0.0);
  if (face.closureSlot >= 0) coords[face.closureSlot] = 0;  // dropped: blend the boundary samples
  const double sum = coords.sum();
  DirectionWeights out;
  if (!(sum > 0)) {  // only the closure vertex: cannot happen above the horizon, keep a valid answer
    for (int k = 0; k < 3; ++k)
      if (k != face.closureSlot) {
        out.index = {face.index[k], face.index[k], face.index[k]};
        out.weight = {1, 0, 0};
        return out;
      }
  }
  const double inv = 1 / sum;
  for (int k = 0; k < 3; ++k) {
    out.index[size_t(k)] = face.index[k];
    out.weight[size_t(k)] = float(coords[k] * inv);
  }
  return out;
}

DirectionWeights HemisphereTriangulation::lightWeights(const Eigen::Vector3f& direction) const {
  DirectionWeights out = weights(direction);
  const float norm = direction.norm();
  const float cosTheta = norm > 0 ? std::max(0.0f, direction.z()) / norm : 1.0f;
  for (int k = 0; k < 3; ++k) {
    // Samples within 3 degrees of the horizon carry no usable 1 / cos: blended as stored.
    const double z = points_[size_t(out.index[size_t(k)])].z();
    if (z > 0.05) out.weight[size_t(k)] *= float(cosTheta / z);
  }
  return out;
}

}  // namespace dome::btf
