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
// The octahedral lookup square: (u, v) = (x + y, x - y) / (|x| + |y| + z)
// fills [-1, 1]^2 with the upper hemisphere, and w(u, v) = (px, py, 1 - |px|
// - |py|) with px = (u + v) / 2, py = (u - v) / 2 is a direction along it (not
// unit: cone coordinates keep their signs).
Eigen::Vector3d directionFromSquare(double u, double v) {
  const double px = (u + v) / 2, py = (u - v) / 2;
  return {px, py, 1 - std::abs(px) - std::abs(py)};
}

// Range of n . w(u, v) over a box: w is linear in (u, v) on each piece the
// diagonals v = u and v = -u (px = 0, py = 0) cut the box into, so the range
// is that over the box's corners, the diagonals' crossings of its edges and
// the origin if inside (every piece's vertices are among them): exact.
void boxRange(const Eigen::Vector3d& n, double u0, double u1, double v0, double v1, double& lo, double& hi) {
  lo = 1e300, hi = -1e300;
  auto at = [&](double u, double v) {
    const double g = n.dot(directionFromSquare(u, v));
    lo = std::min(lo, g), hi = std::max(hi, g);
  };
  at(u0, v0), at(u0, v1), at(u1, v0), at(u1, v1);
  for (double sign : {1.0, -1.0}) {  // v = sign u
    for (double u : {u0, u1})
      if (sign * u >= v0 && sign * u <= v1) at(u, sign * u);
    for (double v : {v0, v1})
      if (sign * v >= u0 && sign * v <= u1) at(sign * v, v);
  }
  if (u0 <= 0 && u1 >= 0 && v0 <= 0 && v1 >= 0) at(0, 0);
}
}  // namespace

void HemisphereTriangulation::buildCells() {
  const int closure = int(points_.size()) - 1;
  if (faces_.size() > 0x7fff) throw std::invalid_argument("direction layout has too many directions for the lookup table");
  auto tables = std::make_shared<Tables>();
  tables->faces.resize(faces_.size());
  for (size_t f = 0; f < faces_.size(); ++f) {
    FaceRecord& d = tables->faces[f];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) d.m[r + 3 * c] = float(inverse_[f](r, c));
    d.unused = 0;
    for (int k = 0; k < 3; ++k) {
      const int v = faces_[f][size_t(k)];
      d.index[k] = v == closure ? -1 : v;
      // Samples within 3 degrees of the horizon carry no usable 1 / cos: blended as stored.
      const double z = points_[size_t(v)].z();
      d.scale[k] = v == closure ? 1.0f : z > 0.05 ? float(1 / z) : -1.0f;
    }
  }
  // A face can meet a box of the lookup square only if each of its three
  // cone coordinates reaches >= 0 there, and it covers the box if all three
  // stay > 0 (boxRange: exact). Boxes are widened a little so a query
  // rounded into a neighbouring cell still finds its face. Two levels: faces
  // that can meet a block of 8 x 8 cells, then per cell only those.
  auto test = [&](int f, double x0, double x1, double y0, double y1, bool& covers) {
    double low = 1e300, high = 1e300;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d n = inverse_[size_t(f)].row(k).transpose();
      double lo, hi;
      boxRange(n, x0, x1, y0, y1, lo, hi);
      const double scale = n.norm();
      low = std::min(low, lo / scale);
      high = std::min(high, hi / scale);
    }
    covers = low > 1e-9;
    return high >= -1e-9;  // may meet the box
  };
  const int block = 8, blocks = kGrid / block, sub = 6;
  const double cell = 2.0 / kGrid, pad = 1e-4;
  tables->cell.assign(size_t(kGrid) * kGrid, 0);
  tables->listStart.assign(size_t(kGrid) * kGrid, -1);
  std::vector<int> near, found, hits;
  double firstSum = 0, secondSum = 0;
  size_t covered = 0;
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
            found.push_back(f);
          }
          const size_t index = size_t(gy) * kGrid + size_t(gx);
          if (covering >= 0 || found.size() == 1) {  // one face holds every direction of the cell
            const uint32_t face = uint32_t(covering >= 0 ? covering : found[0]);
            tables->cell[index] = face | 0x8000u | face << 16;
            ++covered;
            firstSum += 1;
            secondSum += 1;
            continue;
          }
          // First face: the one most of a sub x sub grid of the cell's
          // directions fall in (the others are tested only when it fails).
          hits.assign(found.size(), 0);
          int points = 0;
          for (int sy = 0; sy < sub; ++sy)
            for (int sx = 0; sx < sub; ++sx) {
              const Eigen::Vector3d w = directionFromSquare(-1 + (gx + (sx + 0.5) / sub) * cell,
                                                            -1 + (gy + (sy + 0.5) / sub) * cell);
              ++points;
              for (size_t i = 0; i < found.size(); ++i)
                if ((inverse_[size_t(found[i])] * w).minCoeff() >= -1e-12) {
                  ++hits[i];
                  break;
                }
            }
          size_t first = 0, second = 0;
          for (size_t i = 1; i < found.size(); ++i)
            if (hits[i] > hits[first]) first = i;
          second = first;
          for (size_t i = 0; i < found.size(); ++i)
            if (i != first && (second == first || hits[i] > hits[second])) second = i;
          const uint32_t firstFace = found.empty() ? 0 : uint32_t(found[first]);
          const uint32_t secondFace = found.empty() ? 0 : uint32_t(found[second]);
          tables->cell[index] = firstFace | secondFace << 16;
          if (points > 0 && !found.empty()) {
            firstSum += double(hits[first]) / points;
            secondSum += double(hits[first] + (second != first ? hits[second] : 0)) / points;
          }
          tables->listStart[index] = int32_t(tables->list.size());
          for (int f : found) tables->list.push_back(f);
          tables->list.push_back(-1);
        }
    }
  const double cells = double(kGrid) * kGrid;  // the square is all hemisphere
  coveredFraction_ = double(covered) / cells;
  firstFaceFraction_ = firstSum / cells;
  secondFaceFraction_ = secondSum / cells;
  tables_ = std::move(tables);
}

double HemisphereTriangulation::coveredCellFraction() const { return coveredFraction_; }
double HemisphereTriangulation::firstFaceFraction() const { return firstFaceFraction_; }
double HemisphereTriangulation::secondFaceFraction() const { return secondFaceFraction_; }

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
  for (size_t f = 0; f < faces_.size(); ++f) {  // fallback, should not happen
    coords = inverse_[f] * w;
    if (coords.minCoeff() >= -1e-12) return int(f);
  }
  // Numerically on an edge of every candidate: take the least negative.
  int bestFace = 0;
  double best = -1e300;
  for (size_t f = 0; f < faces_.size(); ++f) {
    Eigen::Vector3d c = inverse_[f] * w;
    if (c.minCoeff() > best) best = c.minCoeff(), bestFace = int(f), coords = c;
  }
  return bestFace;
}

int HemisphereTriangulation::locateSlow(const Eigen::Vector3f& w, float length, int cellIndex, float coords[3]) const {
  const Tables& t = *tables_;
  const int32_t start = t.listStart[size_t(cellIndex)];
  int best = -1;
  float bestMin = -1e30f, bestCoords[3] = {0, 0, 0};
  if (start >= 0) {
    // Every face that can meet the cell is listed: the first that holds w is
    // its face; if rounding puts w just outside all of them, the least outside.
    for (const int32_t* f = &t.list[size_t(start)]; *f >= 0; ++f) {
      const float* m = t.faces[size_t(*f)].m;
      float c[3];
      for (int k = 0; k < 3; ++k) c[k] = m[k] * w.x() + m[k + 3] * w.y() + m[k + 6] * w.z();
      const float lowest = std::min(c[0], std::min(c[1], c[2]));
      if (lowest >= -1e-6f * length) {
        std::copy(c, c + 3, coords);
        return *f;
      }
      if (lowest > bestMin) bestMin = lowest, best = *f, std::copy(c, c + 3, bestCoords);
    }
    if (best >= 0 && bestMin > -1e-5f * length) {
      std::copy(bestCoords, bestCoords + 3, coords);
      return best;
    }
  }
  // A guard for rounding (not reached in the tests): walk in double.
  Eigen::Vector3d c;
  const int face = walk(best >= 0 ? best : 0, w.cast<double>(), c);
  for (int k = 0; k < 3; ++k) coords[k] = float(c[k]);
  return face;
}

}  // namespace dome::btf
