#include "dome/recon/mesh_ops.h"

#include <Eigen/Dense>

#include <algorithm>
#include <queue>
#include <tuple>
#include <vector>

namespace dome::recon {

namespace {

std::vector<std::vector<int>> vertexNeighbours(const TriangleMesh& mesh) {
  std::vector<std::vector<int>> nb(mesh.positions.size());
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) nb[t[e]].push_back(t[(e + 1) % 3]), nb[t[e]].push_back(t[(e + 2) % 3]);
  for (auto& n : nb) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  return nb;
}

}  // namespace

void taubinSmooth(TriangleMesh& mesh, int iterations, double lambda, double mu) {
  if (iterations <= 0) return;
  const auto nb = vertexNeighbours(mesh);
  std::vector<Eigen::Vector3d> p(mesh.positions.size()), next(p.size());
  for (size_t i = 0; i < p.size(); ++i) p[i] = mesh.positions[i].cast<double>();
  auto step = [&](double factor) {
#pragma omp parallel for schedule(static)
    for (int i = 0; i < int(p.size()); ++i) {
      if (nb[i].empty()) {
        next[i] = p[i];
        continue;
      }
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int j : nb[i]) mean += p[j];
      mean /= double(nb[i].size());
      next[i] = p[i] + factor * (mean - p[i]);
    }
    std::swap(p, next);
  };
  for (int it = 0; it < iterations; ++it) {
    step(lambda);
    step(mu);
  }
  for (size_t i = 0; i < p.size(); ++i) mesh.positions[i] = p[i].cast<float>();
  mesh.normals = computeVertexNormals(mesh);
}

namespace {

using Quadric = Eigen::Matrix4d;

struct Decimator {
  std::vector<Eigen::Vector3d> pos;
  std::vector<Eigen::Vector3i> faces;
  std::vector<bool> faceAlive, vertexAlive;
  std::vector<std::vector<int>> vertexFaces;
  std::vector<Quadric> quadric;
  std::vector<uint32_t> version;
  struct Candidate {
    double cost;
    int a, b;
    uint32_t va, vb;
    Eigen::Vector3d target;
    bool operator<(const Candidate& o) const {  // min-heap on (cost, a, b)
      return std::tie(cost, a, b) > std::tie(o.cost, o.a, o.b);
    }
  };
  std::priority_queue<Candidate> heap;
  size_t aliveFaces = 0;

  Eigen::Vector3d faceNormal(const Eigen::Vector3i& f) const {
    return (pos[f[1]] - pos[f[0]]).cross(pos[f[2]] - pos[f[0]]);
  }

  void neighbours(int v, std::vector<int>& out) const {
    out.clear();
    for (int f : vertexFaces[v])
      for (int e = 0; e < 3; ++e)
        if (faces[f][e] != v) out.push_back(faces[f][e]);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

  void push(int a, int b) {
    if (a > b) std::swap(a, b);
    Quadric Q = quadric[a] + quadric[b];
    Eigen::Matrix3d A = Q.topLeftCorner<3, 3>();
    Eigen::Vector3d rhs = -Q.topRightCorner<3, 1>();
    Eigen::Vector3d target = 0.5 * (pos[a] + pos[b]);
    auto cost = [&](const Eigen::Vector3d& p) {
      Eigen::Vector4d h(p.x(), p.y(), p.z(), 1.0);
      return std::max(0.0, double(h.transpose() * Q * h));
    };
    // The quadric's minimiser when well conditioned and near the edge, else
    // the best of the endpoints and the midpoint.
    Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
    bool solved = false;
    if (lu.isInvertible() && std::abs(lu.determinant()) > 1e-18) {
      Eigen::Vector3d x = lu.solve(rhs);
      double len = (pos[a] - pos[b]).norm();
      if ((x - target).norm() < 2 * len) target = x, solved = true;
    }
    if (!solved)
      for (const Eigen::Vector3d& p : {pos[a], pos[b]})
        if (cost(p) < cost(target)) target = p;
    heap.push({cost(target), a, b, version[a], version[b], target});
  }

  // Would collapsing b into a (moved to p) keep the surface a manifold without flips?
  bool allowed(int a, int b, const Eigen::Vector3d& p, std::vector<int>& na, std::vector<int>& nbv) const {
    neighbours(a, na);
    neighbours(b, nbv);
    std::vector<int> common;
    std::set_intersection(na.begin(), na.end(), nbv.begin(), nbv.end(), std::back_inserter(common));
    int opposite = 0;
    for (int f : vertexFaces[a]) {
      const auto& t = faces[f];
      if (t[0] == b || t[1] == b || t[2] == b) ++opposite;
    }
    if (opposite != 2 || common.size() != 2) return false;  // link condition
    if (na.size() + nbv.size() <= 6) return false;         // would leave a tetrahedron or less
    // No duplicated face: a face (a, x, y) with a twin (b, x, y).
    for (int fa : vertexFaces[a])
      for (int fb : vertexFaces[b]) {
        auto others = [&](const Eigen::Vector3i& t, int v) {
          std::array<int, 2> o{};
          int n = 0;
          for (int e = 0; e < 3; ++e)
            if (t[e] != v && n < 2) o[n++] = t[e];
          if (o[0] > o[1]) std::swap(o[0], o[1]);
          return o;
        };
        const auto &ta = faces[fa], &tb = faces[fb];
        bool shared = false;
        for (int e = 0; e < 3; ++e) shared |= ta[e] == b;
        if (shared) continue;
        if (others(ta, a) == others(tb, b)) return false;
      }
    // No flipped or degenerate face among those that remain.
    for (int v : {a, b})
      for (int f : vertexFaces[v]) {
        Eigen::Vector3i t = faces[f];
        bool hasA = false, hasB = false;
        for (int e = 0; e < 3; ++e) hasA |= t[e] == a, hasB |= t[e] == b;
        if (hasA && hasB) continue;
        Eigen::Vector3d before = faceNormal(t);
        Eigen::Vector3d q[3];
        for (int e = 0; e < 3; ++e) q[e] = (t[e] == a || t[e] == b) ? p : pos[t[e]];
        Eigen::Vector3d after = (q[1] - q[0]).cross(q[2] - q[0]);
        double scale = std::max((q[1] - q[0]).squaredNorm(), (q[2] - q[0]).squaredNorm());
        if (after.norm() <= 1e-10 * scale) return false;
        if (before.dot(after) <= 0.2 * before.norm() * after.norm()) return false;
      }
    return true;
  }

  void collapse(int a, int b, const Eigen::Vector3d& p) {
    pos[a] = p;
    for (int f : vertexFaces[b]) {
      if (!faceAlive[f]) continue;
      Eigen::Vector3i& t = faces[f];
      bool hasA = t[0] == a || t[1] == a || t[2] == a;
      if (hasA) {
        faceAlive[f] = false;
        --aliveFaces;
        continue;
      }
      for (int e = 0; e < 3; ++e)
        if (t[e] == b) t[e] = a;
      vertexFaces[a].push_back(f);
    }
    vertexAlive[b] = false;
    vertexFaces[b].clear();
    // Drop dead faces from every touched list.
    std::vector<int> touched;
    neighbours(a, touched);
    touched.push_back(a);
    for (int v : touched) {
      auto& list = vertexFaces[v];
      list.erase(std::remove_if(list.begin(), list.end(), [&](int f) { return !faceAlive[f]; }), list.end());
      std::sort(list.begin(), list.end());
      list.erase(std::unique(list.begin(), list.end()), list.end());
    }
    quadric[a] += quadric[b];
    ++version[a];
    ++version[b];
    std::vector<int> na;
    neighbours(a, na);
    for (int v : na) push(a, v);
  }
};

}  // namespace

TriangleMesh decimate(const TriangleMesh& mesh, size_t targetTriangles, DecimateStats* stats) {
  Decimator d;
  const size_t nv = mesh.positions.size();
  d.pos.resize(nv);
  for (size_t i = 0; i < nv; ++i) d.pos[i] = mesh.positions[i].cast<double>();
  d.faces = mesh.triangles;
  d.faceAlive.assign(d.faces.size(), true);
  d.vertexAlive.assign(nv, true);
  d.vertexFaces.resize(nv);
  d.quadric.assign(nv, Quadric::Zero());
  d.version.assign(nv, 0);
  d.aliveFaces = d.faces.size();
  for (size_t f = 0; f < d.faces.size(); ++f) {
    const auto& t = d.faces[f];
    Eigen::Vector3d n = d.faceNormal(t);
    double area2 = n.norm();
    for (int e = 0; e < 3; ++e) d.vertexFaces[t[e]].push_back(int(f));
    if (area2 <= 0) continue;
    n /= area2;
    Eigen::Vector4d plane(n.x(), n.y(), n.z(), -n.dot(d.pos[t[0]]));
    Quadric Q = (0.5 * area2) * plane * plane.transpose();  // area-weighted plane quadric
    for (int e = 0; e < 3; ++e) d.quadric[t[e]] += Q;
  }
  for (const auto& t : d.faces)
    for (int e = 0; e < 3; ++e)
      if (t[e] < t[(e + 1) % 3]) d.push(t[e], t[(e + 1) % 3]);
  DecimateStats s;
  std::vector<int> na, nb;
  while (d.aliveFaces > targetTriangles && !d.heap.empty()) {
    Decimator::Candidate c = d.heap.top();
    d.heap.pop();
    if (!d.vertexAlive[c.a] || !d.vertexAlive[c.b] || d.version[c.a] != c.va || d.version[c.b] != c.vb) continue;
    if (!d.allowed(c.a, c.b, c.target, na, nb)) {
      ++s.rejected;
      continue;
    }
    d.collapse(c.a, c.b, c.target);
    ++s.collapses;
  }
  TriangleMesh out;
  std::vector<int> remap(nv, -1);
  for (size_t f = 0; f < d.faces.size(); ++f) {
    if (!d.faceAlive[f]) continue;
    Eigen::Vector3i t = d.faces[f];
    for (int e = 0; e < 3; ++e) {
      if (remap[t[e]] < 0) remap[t[e]] = int(out.positions.size()), out.positions.push_back(d.pos[t[e]].cast<float>());
      t[e] = remap[t[e]];
    }
    out.triangles.push_back(t);
  }
  out.normals = computeVertexNormals(out);
  if (stats) *stats = s;
  return out;
}

}  // namespace dome::recon
