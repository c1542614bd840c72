#include "dome/btf/chart_segmentation.h"
#include "mesh_edges.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <tuple>
#include <unordered_map>

namespace dome::btf {
namespace {

struct FaceGeometry {
  std::vector<Eigen::Vector3d> normal, centroid;
  std::vector<double> area;
  double totalArea = 0;
};

FaceGeometry faceGeometry(const TriangleMesh& mesh) {
  FaceGeometry g;
  const size_t n = mesh.triangleCount();
  g.normal.resize(n);
  g.centroid.resize(n);
  g.area.resize(n);
  for (size_t f = 0; f < n; ++f) {
    const Eigen::Vector3i& t = mesh.triangles[f];
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>(), b = mesh.positions[t[1]].cast<double>(),
                          c = mesh.positions[t[2]].cast<double>();
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    const double len = cr.norm();
    g.area[f] = 0.5 * len;
    g.normal[f] = len > 0 ? Eigen::Vector3d(cr / len) : Eigen::Vector3d::UnitZ();
    g.centroid[f] = (a + b + c) / 3.0;
    g.totalArea += g.area[f];
  }
  return g;
}

struct Find {
  std::vector<int> parent;
  explicit Find(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int root(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(int a, int b) {
    a = root(a), b = root(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// Region growing from seeds over the faces whose label is -1 (free); other
// labels are left alone. The cost of a face joining a chart is its normal
// deviation from the chart's current mean normal plus compactness times its
// distance from the seed in units of the expected chart radius; a face
// outside the normal cone is not offered. Ties break on (face, chart), so the
// result is deterministic.
void growCharts(const FaceGeometry& g, const FaceAdjacency& adj, std::vector<int>& label,
                const std::vector<std::pair<int, int>>& seeds /* (face, chart) */, double cosMax, double compactness,
                double radius) {
  using Entry = std::tuple<double, int, int>;  // cost, face, chart
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  std::unordered_map<int, Eigen::Vector3d> normalSum, seedPoint;
  for (auto [face, chart] : seeds) {
    normalSum[chart] = Eigen::Vector3d::Zero();
    seedPoint[chart] = g.centroid[face];
    queue.emplace(0.0, face, chart);
  }
  while (!queue.empty()) {
    auto [cost, face, chart] = queue.top();
    queue.pop();
    if (label[face] != -1) continue;
    label[face] = chart;
    Eigen::Vector3d& sum = normalSum[chart];
    sum += g.area[face] * g.normal[face];
    const Eigen::Vector3d mean = sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : g.normal[face];
    const Eigen::Vector3d& seed = seedPoint[chart];
    for (int nb : adj.neighbours[face]) {
      if (nb < 0 || label[nb] != -1) continue;
      const double c = g.normal[nb].dot(mean);
      if (c < cosMax) continue;
      queue.emplace((1.0 - c) + compactness * (g.centroid[nb] - seed).norm() / radius, nb, chart);
    }
  }
}

// Breadth-first hop distances over the faces with inChart set, from sources.
std::vector<int> hopDistances(const FaceAdjacency& adj, const std::vector<char>& inChart, const std::vector<int>& sources,
                              std::vector<int>* owner = nullptr) {
  std::vector<int> dist(inChart.size(), -1);
  std::queue<int> queue;
  for (size_t i = 0; i < sources.size(); ++i) {
    dist[sources[i]] = 0;
    if (owner) (*owner)[sources[i]] = int(i);
    queue.push(sources[i]);
  }
  while (!queue.empty()) {
    const int f = queue.front();
    queue.pop();
    for (int nb : adj.neighbours[f])
      if (nb >= 0 && inChart[nb] && dist[nb] < 0) {
        dist[nb] = dist[f] + 1;
        if (owner) (*owner)[nb] = (*owner)[f];
        queue.push(nb);
      }
  }
  return dist;
}

int renumber(std::vector<int>& label) {
  std::unordered_map<int, int> id;
  for (int& l : label) {
    auto it = id.find(l);
    if (it == id.end()) it = id.emplace(l, int(id.size())).first;
    l = it->second;
  }
  return int(id.size());
}

}  // namespace

FaceAdjacency buildFaceAdjacency(const TriangleMesh& mesh) {
  const size_t n = mesh.triangleCount();
  std::unordered_map<uint64_t, std::vector<std::pair<int, int>>> edges;  // key -> (face, local edge)
  edges.reserve(n * 2);
  for (size_t f = 0; f < n; ++f)
    for (int i = 0; i < 3; ++i) edges[undirectedEdgeKey(mesh.triangles[f][i], mesh.triangles[f][(i + 1) % 3])].emplace_back(int(f), i);
  FaceAdjacency adj;
  adj.neighbours.assign(n, {-1, -1, -1});
  for (const auto& [key, uses] : edges)
    if (uses.size() == 2) {
      adj.neighbours[uses[0].first][uses[0].second] = uses[1].first;
      adj.neighbours[uses[1].first][uses[1].second] = uses[0].first;
    }
  return adj;
}

ChartTopology chartTopology(const TriangleMesh& mesh, const FaceAdjacency& adjacency, const std::vector<int>& faces) {
  ChartTopology t;
  t.faces = int(faces.size());
  std::unordered_map<int, int> vertexIndex;
  std::unordered_map<uint64_t, int> edgeUses;
  std::unordered_map<int, int> faceIndex;
  for (size_t i = 0; i < faces.size(); ++i) faceIndex[faces[i]] = int(i);
  for (int f : faces)
    for (int i = 0; i < 3; ++i) {
      const int a = mesh.triangles[f][i], b = mesh.triangles[f][(i + 1) % 3];
      vertexIndex.emplace(a, int(vertexIndex.size()));
      ++edgeUses[undirectedEdgeKey(a, b)];
    }
  t.vertices = int(vertexIndex.size());
  t.edges = int(edgeUses.size());
  // Components: faces joined across edges whose neighbour is in the chart.
  Find faceSets(faces.size());
  for (size_t i = 0; i < faces.size(); ++i)
    for (int nb : adjacency.neighbours[faces[i]]) {
      auto it = nb >= 0 ? faceIndex.find(nb) : faceIndex.end();
      if (it != faceIndex.end()) faceSets.join(int(i), it->second);
    }
  for (size_t i = 0; i < faces.size(); ++i) t.components += faceSets.root(int(i)) == int(i);
  // Boundary: edges used once in the chart (a non-manifold edge counts too).
  std::vector<int> degree(vertexIndex.size(), 0);
  Find vertexSets(vertexIndex.size());
  std::vector<char> onBoundary(vertexIndex.size(), 0);
  for (int f : faces)
    for (int i = 0; i < 3; ++i) {
      const int a = mesh.triangles[f][i], b = mesh.triangles[f][(i + 1) % 3];
      if (edgeUses[undirectedEdgeKey(a, b)] != 1) continue;
      const int la = vertexIndex[a], lb = vertexIndex[b];
      ++degree[la], ++degree[lb];
      onBoundary[la] = onBoundary[lb] = 1;
      vertexSets.join(la, lb);
    }
  for (size_t v = 0; v < degree.size(); ++v) {
    if (!onBoundary[v]) continue;
    if (degree[v] != 2) t.pinched = true;
    t.boundaryLoops += vertexSets.root(int(v)) == int(v);
  }
  return t;
}

std::vector<std::vector<int>> facesOfCharts(const std::vector<int>& chartOfFace) {
  const int count = chartOfFace.empty() ? 0 : *std::max_element(chartOfFace.begin(), chartOfFace.end()) + 1;
  std::vector<std::vector<int>> charts(count);
  for (size_t f = 0; f < chartOfFace.size(); ++f) charts[chartOfFace[f]].push_back(int(f));
  return charts;
}

std::vector<std::vector<int>> splitChart(const FaceAdjacency& adjacency, const std::vector<int>& faces) {
  if (faces.size() < 2) return {faces};
  std::vector<char> inChart(adjacency.neighbours.size(), 0);
  for (int f : faces) inChart[f] = 1;
  std::vector<int> dist = hopDistances(adjacency, inChart, {faces[0]});
  // Disconnected: one part per component.
  if (std::any_of(faces.begin(), faces.end(), [&](int f) { return dist[f] < 0; })) {
    std::vector<std::vector<int>> parts;
    std::vector<char> done(inChart.size(), 0);
    for (int f : faces) {
      if (done[f]) continue;
      const std::vector<int> d = hopDistances(adjacency, inChart, {f});
      parts.emplace_back();
      for (int g : faces)
        if (d[g] >= 0) parts.back().push_back(g), done[g] = 1;
    }
    return parts;
  }
  auto farthest = [&](const std::vector<int>& d) {
    int best = faces[0];
    for (int f : faces)
      if (d[f] > d[best]) best = f;
    return best;
  };
  const int a = farthest(dist);
  const int b = farthest(hopDistances(adjacency, inChart, {a}));
  std::vector<int> owner(inChart.size(), -1);
  hopDistances(adjacency, inChart, {a, b}, &owner);
  std::vector<std::vector<int>> parts(2);
  for (int f : faces) parts[owner[f]].push_back(f);
  return parts;
}

int makeChartsDiscs(const TriangleMesh& mesh, const FaceAdjacency& adjacency, std::vector<int>& chartOfFace) {
  int count = renumber(chartOfFace);
  std::vector<std::vector<int>> pending = facesOfCharts(chartOfFace);
  std::vector<std::vector<int>> done;
  while (!pending.empty()) {
    std::vector<int> faces = std::move(pending.back());
    pending.pop_back();
    if (faces.size() <= 1 || chartTopology(mesh, adjacency, faces).isDisc()) {
      done.push_back(std::move(faces));
      continue;
    }
    for (auto& part : splitChart(adjacency, faces)) pending.push_back(std::move(part));
  }
  // Stable ids: charts ordered by their smallest face.
  std::sort(done.begin(), done.end(), [](const auto& x, const auto& y) { return x.front() < y.front(); });
  for (size_t c = 0; c < done.size(); ++c)
    for (int f : done[c]) chartOfFace[f] = int(c);
  count = int(done.size());
  return count;
}

std::vector<int> segmentCharts(const TriangleMesh& mesh, const FaceAdjacency& adjacency,
                               const ChartSegmentationOptions& options) {
  const size_t n = mesh.triangleCount();
  if (n == 0) return {};
  FaceGeometry g = faceGeometry(mesh);
  for (int pass = 0; pass < options.normalSmoothingIterations; ++pass) {
    std::vector<Eigen::Vector3d> smoothed(n);
    for (size_t f = 0; f < n; ++f) {
      Eigen::Vector3d sum = g.area[f] * g.normal[f];
      for (int nb : adjacency.neighbours[f])
        if (nb >= 0) sum += g.area[nb] * g.normal[nb];
      smoothed[f] = sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : g.normal[f];
    }
    g.normal = std::move(smoothed);
  }
  const int k0 = std::max(1, int(std::lround(double(n) / std::max(1, options.facesPerChart))));
  const double radius = std::max(1e-12, std::sqrt(g.totalArea / (k0 * M_PI)));
  const double cosMax = std::cos(options.maxNormalAngleDeg * M_PI / 180.0);

  // Farthest-point seeds over the face centroids, starting from face 0.
  std::vector<int> seeds{0};
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  auto addSeedDistances = [&](int s) {
    for (size_t f = 0; f < n; ++f) nearest[f] = std::min(nearest[f], (g.centroid[f] - g.centroid[s]).squaredNorm());
  };
  addSeedDistances(0);
  while (int(seeds.size()) < k0) {
    const int s = int(std::max_element(nearest.begin(), nearest.end()) - nearest.begin());
    seeds.push_back(s);
    addSeedDistances(s);
  }

  std::vector<int> label;
  for (int iteration = 0;; ++iteration) {
    label.assign(n, -1);
    std::vector<std::pair<int, int>> start;
    for (size_t c = 0; c < seeds.size(); ++c) start.emplace_back(seeds[c], int(c));
    growCharts(g, adjacency, label, start, cosMax, options.compactness, radius);
    // Faces no chart could take (outside every cone) seed new charts, the one
    // farthest from all seeds first; distances are kept for those faces only.
    std::vector<int> left;
    for (size_t f = 0; f < n; ++f)
      if (label[f] == -1) left.push_back(int(f));
    std::vector<double> leftNearest(left.size(), std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < left.size(); ++i)
      for (int s : seeds) leftNearest[i] = std::min(leftNearest[i], (g.centroid[left[i]] - g.centroid[s]).squaredNorm());
    while (!left.empty()) {
      const size_t bi = size_t(std::max_element(leftNearest.begin(), leftNearest.end()) - leftNearest.begin());
      const int best = left[bi];
      seeds.push_back(best);
      growCharts(g, adjacency, label, {{best, int(seeds.size()) - 1}}, cosMax, options.compactness, radius);
      size_t kept = 0;
      for (size_t i = 0; i < left.size(); ++i) {
        if (label[left[i]] != -1) continue;
        left[kept] = left[i];
        leftNearest[kept] = std::min(leftNearest[i], (g.centroid[left[i]] - g.centroid[best]).squaredNorm());
        ++kept;
      }
      left.resize(kept);
      leftNearest.resize(kept);
    }
    if (iteration >= options.lloydIterations) break;
    // Lloyd step: the new seed of a chart is its face closest to the chart's
    // area-weighted centroid and mean normal.
    std::vector<Eigen::Vector3d> nsum(seeds.size(), Eigen::Vector3d::Zero()), csum(seeds.size(), Eigen::Vector3d::Zero());
    std::vector<double> asum(seeds.size(), 0);
    for (size_t f = 0; f < n; ++f) {
      nsum[label[f]] += g.area[f] * g.normal[f];
      csum[label[f]] += g.area[f] * g.centroid[f];
      asum[label[f]] += g.area[f];
    }
    std::vector<double> bestCost(seeds.size(), std::numeric_limits<double>::infinity());
    std::vector<int> newSeeds(seeds.size(), -1);
    for (size_t f = 0; f < n; ++f) {
      const int c = label[f];
      const Eigen::Vector3d nc = nsum[c].norm() > 0 ? Eigen::Vector3d(nsum[c].normalized()) : g.normal[f];
      const Eigen::Vector3d cc = asum[c] > 0 ? Eigen::Vector3d(csum[c] / asum[c]) : g.centroid[f];
      const double cost = (1 - g.normal[f].dot(nc)) + options.compactness * (g.centroid[f] - cc).norm() / radius;
      if (cost < bestCost[c]) bestCost[c] = cost, newSeeds[c] = int(f);
    }
    seeds.clear();
    for (int s : newSeeds)
      if (s >= 0) seeds.push_back(s);
  }

  // Merge tiny charts into the neighbour sharing most edges, when the union
  // is still a disc.
  makeChartsDiscs(mesh, adjacency, label);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::vector<int>> charts = facesOfCharts(label);
    std::vector<int> order(charts.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return charts[a].size() < charts[b].size(); });
    bool merged = false;
    for (int c : order) {
      if (charts[c].empty() || int(charts[c].size()) >= options.minChartFaces) continue;
      std::unordered_map<int, int> shared;
      for (int f : charts[c])
        for (int nb : adjacency.neighbours[f])
          if (nb >= 0 && label[nb] != c) ++shared[label[nb]];
      std::vector<std::pair<int, int>> candidates(shared.begin(), shared.end());
      std::sort(candidates.begin(), candidates.end(),
                [](auto x, auto y) { return x.second != y.second ? x.second > y.second : x.first < y.first; });
      for (auto [other, count] : candidates) {
        std::vector<int> joined = charts[other];
        joined.insert(joined.end(), charts[c].begin(), charts[c].end());
        if (!chartTopology(mesh, adjacency, joined).isDisc()) continue;
        for (int f : charts[c]) label[f] = other;
        charts[other] = std::move(joined);
        charts[c].clear();
        merged = true;
        break;
      }
    }
    if (!merged) break;
  }
  makeChartsDiscs(mesh, adjacency, label);
  return label;
}

}  // namespace dome::btf
