#include "dome/datasets/mesh_check.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <numeric>
#include <sstream>

namespace dome {
namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[size_t(x)] != x) x = parent[size_t(x)] = parent[size_t(parent[size_t(x)])];
    return x;
  }
  void unite(int a, int b) { parent[size_t(find(a))] = find(b); }
};

}  // namespace

std::string MeshReport::summary() const {
  std::ostringstream s;
  s << vertices << " vertices, " << triangles << " triangles, " << components << " component(s), genus " << genus
    << ", volume " << signedVolume << "; boundary edges " << boundaryEdges << ", non-manifold edges "
    << nonManifoldEdges << ", non-manifold vertices " << nonManifoldVertices << ", misoriented edges "
    << misorientedEdges << ", degenerate triangles " << degenerateTriangles;
  return s.str();
}

MeshReport checkMesh(const TriangleMesh& mesh, double degenerateAreaTolerance) {
  MeshReport r;
  r.vertices = mesh.positions.size();
  r.triangles = mesh.triangles.size();
  const int nv = int(r.vertices);

  // Undirected edge -> (count of a->b with a<b, count of b->a).
  std::map<std::pair<int, int>, std::pair<int, int>> edges;
  std::vector<char> referenced(r.vertices, 0);
  UnionFind faceComponents(r.vertices);
  for (const auto& t : mesh.triangles) {
    bool valid = t.minCoeff() >= 0 && t.maxCoeff() < nv;
    if (!valid || t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++r.degenerateTriangles;
      if (!valid) continue;
    } else {
      Eigen::Vector3d a = mesh.positions[size_t(t[0])].cast<double>(), b = mesh.positions[size_t(t[1])].cast<double>(),
                      c = mesh.positions[size_t(t[2])].cast<double>();
      double area = 0.5 * (b - a).cross(c - a).norm();
      if (area <= degenerateAreaTolerance) ++r.degenerateTriangles;
      r.area += area;
      r.signedVolume += a.dot(b.cross(c)) / 6.0;
    }
    for (int k = 0; k < 3; ++k) {
      int a = t[k], b = t[(k + 1) % 3];
      referenced[size_t(a)] = 1;
      faceComponents.unite(a, b);
      if (a == b) continue;
      auto& count = edges[{std::min(a, b), std::max(a, b)}];
      (a < b ? count.first : count.second)++;
    }
  }
  r.edges = edges.size();
  for (const auto& [edge, count] : edges) {
    int faces = count.first + count.second;
    if (faces == 1) ++r.boundaryEdges;
    if (faces > 2) ++r.nonManifoldEdges;
    if (faces == 2 && count.first != 1) ++r.misorientedEdges;
  }

  // A vertex is manifold when its incident faces form one fan (one cycle, or
  // one open chain on the boundary): count the connected pieces of its link.
  std::vector<std::vector<std::pair<int, int>>> link(r.vertices);
  for (const auto& t : mesh.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= nv) continue;
    for (int k = 0; k < 3; ++k) link[size_t(t[k])].push_back({t[(k + 1) % 3], t[(k + 2) % 3]});
  }
  for (size_t v = 0; v < r.vertices; ++v) {
    if (!referenced[v]) {
      ++r.unreferencedVertices;
      continue;
    }
    std::map<int, int> local;
    for (auto [a, b] : link[v]) {
      local.emplace(a, int(local.size()));
      local.emplace(b, int(local.size()));
    }
    UnionFind pieces(local.size());
    for (auto [a, b] : link[v]) pieces.unite(local[a], local[b]);
    int count = 0;
    for (size_t i = 0; i < local.size(); ++i) count += pieces.find(int(i)) == int(i);
    if (count > 1) ++r.nonManifoldVertices;
  }

  std::vector<int> vertsPer(r.vertices, 0), edgesPer(r.vertices, 0), facesPer(r.vertices, 0);
  for (size_t v = 0; v < r.vertices; ++v)
    if (referenced[v]) {
      int root = faceComponents.find(int(v));
      if (vertsPer[size_t(root)]++ == 0) ++r.components;
    }
  for (const auto& [edge, count] : edges) ++edgesPer[size_t(faceComponents.find(edge.first))];
  for (const auto& t : mesh.triangles)
    if (t.minCoeff() >= 0 && t.maxCoeff() < nv) ++facesPer[size_t(faceComponents.find(t[0]))];
  if (r.closed() && r.manifold()) {
    // Euler characteristic V - E + F = 2 - 2g for each closed orientable component.
    int genus = 0;
    for (size_t v = 0; v < r.vertices; ++v)
      if (vertsPer[v] > 0) genus += (2 - (vertsPer[v] - edgesPer[v] + facesPer[v])) / 2;
    r.genus = genus;
  }
  return r;
}

}  // namespace dome
