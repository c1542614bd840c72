#include "marching_cubes_table.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <stdexcept>

namespace dome::recon::mc {

namespace {

// Faces: corners in cyclic order, outward normal.
constexpr int kFaceCorners[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
constexpr int kFaceNormal[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

Eigen::Vector3d cornerPosition(int c) { return {double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)}; }
Eigen::Vector3d edgeMidpoint(int e) {
  return 0.5 * (cornerPosition(kEdgeCorners[e][0]) + cornerPosition(kEdgeCorners[e][1]));
}

int edgeOf(int a, int b) {
  for (int e = 0; e < 12; ++e)
    if ((kEdgeCorners[e][0] == a && kEdgeCorners[e][1] == b) || (kEdgeCorners[e][0] == b && kEdgeCorners[e][1] == a))
      return e;
  throw std::logic_error("marching cubes: corners are not an edge");
}

Case buildCase(int config) {
  auto inside = [&](int c) { return (config >> c) & 1; };
  int next[12];
  std::fill(next, next + 12, -1);
  int faceMaskOfEdge[12] = {};
  for (int f = 0; f < 6; ++f) {
    const int* q = kFaceCorners[f];
    Eigen::Vector3d n(kFaceNormal[f][0], kFaceNormal[f][1], kFaceNormal[f][2]);
    int edges[4];
    for (int i = 0; i < 4; ++i) {
      edges[i] = edgeOf(q[i], q[(i + 1) % 4]);
      faceMaskOfEdge[edges[i]] |= 1 << f;
    }
    // Segments of this face: pairs of crossing edges, each with the in-face
    // direction g from its inside side to its outside side.
    std::vector<std::array<int, 2>> segments;
    std::vector<Eigen::Vector3d> gs;
    std::vector<int> crossing;
    for (int i = 0; i < 4; ++i)
      if (inside(q[i]) != inside(q[(i + 1) % 4])) crossing.push_back(i);
    if (crossing.size() == 2) {
      Eigen::Vector3d in = Eigen::Vector3d::Zero(), out = Eigen::Vector3d::Zero();
      int nIn = 0, nOut = 0;
      for (int i = 0; i < 4; ++i) {
        if (inside(q[i])) in += cornerPosition(q[i]), ++nIn;
        else out += cornerPosition(q[i]), ++nOut;
      }
      segments.push_back({edges[crossing[0]], edges[crossing[1]]});
      gs.push_back(out / nOut - in / nIn);
    } else if (crossing.size() == 4) {
      // The ambiguous face: cut off each inside corner on its own.
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (int i = 0; i < 4; ++i) centre += 0.25 * cornerPosition(q[i]);
      for (int i = 0; i < 4; ++i)
        if (inside(q[i])) {
          segments.push_back({edges[(i + 3) % 4], edges[i]});
          gs.push_back(centre - cornerPosition(q[i]));
        }
    }
    for (size_t s = 0; s < segments.size(); ++s) {
      int a = segments[s][0], b = segments[s][1];
      // The loop runs counter-clockwise seen from outside the object: along
      // g x n on a face whose outward normal is n.
      Eigen::Vector3d d = gs[s].cross(n);
      if ((edgeMidpoint(b) - edgeMidpoint(a)).dot(d) < 0) std::swap(a, b);
      if (next[a] != -1) throw std::logic_error("marching cubes: an edge leaves twice");
      next[a] = b;
    }
  }
  Case result;
  bool visited[12] = {};
  for (int start = 0; start < 12; ++start) {
    if (next[start] == -1 || visited[start]) continue;
    std::vector<uint8_t> loop;
    for (int e = start; !visited[e]; e = next[e]) {
      if (e == -1 || next[e] == -1) throw std::logic_error("marching cubes: open loop");
      visited[e] = true;
      loop.push_back(uint8_t(e));
    }
    if (loop.front() != start || loop.size() < 3) throw std::logic_error("marching cubes: bad loop");
    const int n = int(loop.size());
    // Fan from a vertex whose diagonals all cross the cube's interior: a
    // diagonal along a face could be made by the neighbour too (an edge with
    // four triangles). When no vertex qualifies, fan around a centroid.
    int fan = -1;
    for (int s = 0; s < n && fan < 0; ++s) {
      bool ok = true;
      for (int i = 2; i <= n - 2; ++i)
        if (faceMaskOfEdge[loop[s]] & faceMaskOfEdge[loop[(s + i) % n]]) ok = false;
      if (ok) fan = s;
    }
    if (fan >= 0) {
      for (int i = 1; i + 1 < n; ++i)
        result.triangles.push_back({loop[fan], loop[(fan + i) % n], loop[(fan + i + 1) % n]});
    } else {
      uint8_t centroid = uint8_t(12 + result.centroidLoops.size());
      result.centroidLoops.push_back(loop);
      for (int i = 0; i < n; ++i) result.triangles.push_back({centroid, loop[i], loop[(i + 1) % n]});
    }
  }
  for (int e = 0; e < 12; ++e) {
    bool crossingEdge = inside(kEdgeCorners[e][0]) != inside(kEdgeCorners[e][1]);
    if (crossingEdge != visited[e]) throw std::logic_error("marching cubes: crossing edge not on a loop");
    if (crossingEdge) result.crossing[result.crossingCount++] = uint8_t(e);
  }
  if (result.triangles.size() > 12) throw std::logic_error("marching cubes: more than 12 triangles in a cube");
  for (const auto& t : result.triangles) {
    for (int n = 0; n < 3; ++n) result.flat[result.triangleCount][n] = t[n];
    ++result.triangleCount;
  }
  result.centroidCount = uint8_t(result.centroidLoops.size());
  return result;
}

}  // namespace

const std::vector<Case>& caseTable() {
  static const std::vector<Case> table = [] {
    std::vector<Case> t;
    for (int c = 0; c < 256; ++c) t.push_back(buildCase(c));
    return t;
  }();
  return table;
}


}  // namespace dome::recon::mc
