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
  startFace_.assign(kGrid * kGrid, 0);
  cellBegin_.assign(kGrid * kGrid + 1, 0);
  cellFaces_.clear();
  int previous = 0;
  for (int gy = 0; gy < kGrid; ++gy)
    for (int gx = 0; gx < kGrid; ++gx) {
      const int c = gy * kGrid + gx;
      std::vector<int> found;
      const int lattice = 6;
      for (int sy = 0; sy <= lattice; ++sy)
        for (int sx = 0; sx <= lattice; ++sx) {
          Eigen::Vector2f pc(-1 + (gx + float(sx) / lattice) * 2.0f / kGrid, -1 + (gy + float(sy) / lattice) * 2.0f / kGrid);
          if (pc.norm() > 1) pc = pc.normalized();
          Eigen::Vector3d w = directionFromParabolic(pc).cast<double>();
          if (w.z() < 0) w.z() = 0;
          w.normalize();
          Eigen::Vector3d coords;
          previous = walk(previous, w, coords);
          if (std::find(found.begin(), found.end(), previous) == found.end()) found.push_back(previous);
        }
      startFace_[size_t(c)] = found.front();
      cellFaces_.insert(cellFaces_.end(), found.begin(), found.end());
      cellBegin_[size_t(c) + 1] = int(cellFaces_.size());
    }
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
  Eigen::Vector2f pc = parabolicFromDirection(w.cast<float>());
  int gx = std::clamp(int((pc.x() + 1) * 0.5f * kGrid), 0, kGrid - 1);
  int gy = std::clamp(int((pc.y() + 1) * 0.5f * kGrid), 0, kGrid - 1);
  const int c = gy * kGrid + gx;
  // Candidates first (the same exact test as the walk), then the walk.
  for (int i = cellBegin_[size_t(c)]; i < cellBegin_[size_t(c) + 1]; ++i) {
    int f = cellFaces_[size_t(i)];
    coords = inverse_[size_t(f)] * w;
    if (coords.minCoeff() >= -1e-12) return f;
  }
  return walk(startFace_[size_t(c)], w, coords);
}

DirectionWeights HemisphereTriangulation::weights(const Eigen::Vector3f& direction) const {
  Eigen::Vector3d w = direction.cast<double>();
  if (w.z() < 0) w.z() = 0;
  if (w.squaredNorm() == 0) w = Eigen::Vector3d::UnitZ();
  w.normalize();
  Eigen::Vector3d coords;
  int face = locate(w, coords);
  const int closure = int(points_.size()) - 1;
  DirectionWeights out;
  double sum = 0;
  for (int k = 0; k < 3; ++k) {
    double c = std::max(0.0, coords[k]);
    if (faces_[size_t(face)][size_t(k)] == closure) c = 0;
    coords[k] = c;
    sum += c;
  }
  for (int k = 0; k < 3; ++k) {
    int v = faces_[size_t(face)][size_t(k)];
    out.index[size_t(k)] = v == closure ? 0 : v;
    out.weight[size_t(k)] = sum > 0 ? float(coords[k] / sum) : (k == 0 ? 1.0f : 0.0f);
  }
  if (sum <= 0) {  // only the closure vertex: cannot happen above the horizon, keep a valid answer
    for (int k = 0; k < 3; ++k)
      if (faces_[size_t(face)][size_t(k)] != closure) {
        out.weight = {0, 0, 0};
        out.weight[size_t(k)] = 1;
        out.index[size_t(k)] = faces_[size_t(face)][size_t(k)];
        break;
      }
  }
  return out;
}

}  // namespace dome::btf
