#include "dome/btf/parameterisation.h"

#include "dome/datasets/error.h"

#include <algorithm>
#include <chrono>

namespace dome::btf {
namespace {

bool withinBounds(const FlatChart& chart, const ParameterisationOptions& options) {
  if (!chart.valid()) return false;
  const DistortionStats d = measureDistortion(chart.positions, chart.triangles, chart.uv);
  return d.angleMean <= options.maxChartAngleDistortion && d.areaSymmetricMean <= options.maxChartAreaDistortion;
}

}  // namespace

AtlasParameterisation parameterise(const TriangleMesh& mesh, const ParameterisationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (mesh.triangleCount() == 0) throw InputError("parameterisation: the mesh has no triangles");
  for (const Eigen::Vector3i& t : mesh.triangles)
    if (t.minCoeff() < 0 || size_t(t.maxCoeff()) >= mesh.vertexCount())
      throw InputError("parameterisation: a triangle indexes a vertex that does not exist");
  const FaceAdjacency adjacency = buildFaceAdjacency(mesh);
  std::vector<int> chartOfFace = segmentCharts(mesh, adjacency, options.segmentation);

  // Flatten; split the charts that flip, overlap or distort too much, and
  // flatten their parts again, until all pass or the rounds run out.
  std::vector<std::vector<int>> pending = facesOfCharts(chartOfFace);
  std::vector<FlatChart> done;
  int rounds = 0;
  for (;; ++rounds) {
    std::vector<FlatChart> flat(pending.size());
#pragma omp parallel for schedule(dynamic)
    for (long long c = 0; c < (long long)pending.size(); ++c) flat[c] = flattenChart(mesh, pending[c], options.flattening);
    std::vector<std::vector<int>> again;
    for (FlatChart& chart : flat) {
      if (rounds >= options.maxSplitRounds || chart.faces.size() < 2 || withinBounds(chart, options)) {
        done.push_back(std::move(chart));
        continue;
      }
      // Split in two; a part that is not a disc is split until its pieces are.
      std::vector<std::vector<int>> todo = splitChart(adjacency, chart.faces);
      while (!todo.empty()) {
        std::vector<int> faces = std::move(todo.back());
        todo.pop_back();
        if (faces.size() <= 1 || chartTopology(mesh, adjacency, faces).isDisc()) {
          again.push_back(std::move(faces));
          continue;
        }
        for (auto& q : splitChart(adjacency, faces)) todo.push_back(std::move(q));
      }
    }
    if (again.empty()) break;
    pending = std::move(again);
  }
  std::sort(done.begin(), done.end(), [](const FlatChart& a, const FlatChart& b) { return a.faces.front() < b.faces.front(); });

  AtlasParameterisation atlas;
  std::vector<std::vector<Eigen::Vector2d>> chartUvs;
  std::vector<std::vector<Eigen::Vector3i>> chartTriangles;
  for (const FlatChart& chart : done) chartUvs.push_back(chart.uv), chartTriangles.push_back(chart.triangles);
  atlas.layout = packCharts(chartUvs, chartTriangles, options.packing);
  const AtlasLayout& layout = atlas.layout;

  // The uv mesh: one vertex per (chart, input vertex).
  const std::vector<Eigen::Vector3f> normals =
      mesh.normals.size() == mesh.vertexCount() ? mesh.normals : computeVertexNormals(mesh);
  TriangleMesh& out = atlas.uvMesh;
  out.triangles.resize(mesh.triangleCount());
  atlas.chartOfFace.assign(mesh.triangleCount(), -1);
  std::vector<std::vector<Eigen::Vector2d>> atlasUv(done.size());
  const Eigen::Vector2d size(layout.width, layout.height);
  for (size_t c = 0; c < done.size(); ++c) {
    const FlatChart& chart = done[c];
    const int first = int(out.positions.size());
    for (size_t v = 0; v < chart.meshVertex.size(); ++v) {
      const int input = chart.meshVertex[v];
      const Eigen::Vector2d a = atlasFromChart(layout, int(c), chart.uv[v]);
      atlasUv[c].push_back(a);
      out.positions.push_back(mesh.positions[input]);
      out.normals.push_back(normals[input]);
      out.uvs.push_back(a.cwiseQuotient(size).cast<float>());
      atlas.inputVertex.push_back(input);
    }
    for (size_t t = 0; t < chart.faces.size(); ++t) {
      out.triangles[chart.faces[t]] = chart.triangles[t] + Eigen::Vector3i::Constant(first);
      atlas.chartOfFace[chart.faces[t]] = int(c);
    }
  }
  if (mesh.colors.size() == mesh.vertexCount())
    for (int input : atlas.inputVertex) out.colors.push_back(mesh.colors[input]);

  atlas.texels = computeTexelSurface(out, atlas.chartOfFace, layout.width, layout.height, layout.gutter);

  // Report: distortion of the atlas map (texels per mesh unit), normalised by
  // its global scale, overall and per chart.
  ParameterisationReport& r = atlas.report;
  r.charts = int(done.size());
  r.faces = int(mesh.triangleCount());
  r.width = layout.width, r.height = layout.height;
  r.texelSize = layout.texelSize;
  r.gutter = layout.gutter;
  r.splitRounds = rounds;
  r.packedFraction = layout.packedFraction;
  const double texels = double(atlas.texels.size());
  const double interior = double(atlas.texels.count(TexelKind::Interior)), edge = double(atlas.texels.count(TexelKind::Edge));
  r.utilisation = interior / texels;
  r.usedFraction = (interior + edge) / texels;
  r.gutterFraction = double(atlas.texels.count(TexelKind::Gutter)) / texels;
  r.filledFraction = 1.0 - double(atlas.texels.count(TexelKind::Empty)) / texels;
  DistortionAccumulator all;
  std::vector<DistortionAccumulator> perChart(done.size());
  for (size_t c = 0; c < done.size(); ++c) {
    const FlatChart& chart = done[c];
    for (const Eigen::Vector3i& t : chart.triangles) {
      const Eigen::Vector3d &p0 = chart.positions[t[0]], &p1 = chart.positions[t[1]], &p2 = chart.positions[t[2]];
      all.add(p0, p1, p2, atlasUv[c][t[0]], atlasUv[c][t[1]], atlasUv[c][t[2]]);
      perChart[c].add(p0, p1, p2, atlasUv[c][t[0]], atlasUv[c][t[1]], atlasUv[c][t[2]]);
    }
  }
  r.overall = all.finish();
  for (size_t c = 0; c < done.size(); ++c) {
    ChartReport cr;
    cr.faces = int(done[c].faces.size());
    cr.arap = done[c].arap;
    cr.distortion = perChart[c].finish(r.overall.scale);
    r.invalidCharts += !done[c].valid();
    r.perChart.push_back(cr);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return atlas;
}

nlohmann::json distortionToJson(const DistortionStats& d) {
  return {{"triangles", d.triangles},      {"flipped", d.flipped},
          {"surface_area", d.surfaceArea}, {"uv_area", d.uvArea},
          {"scale", d.scale},              {"area_mean", d.areaMean},
          {"area_min", d.areaMin},         {"area_max", d.areaMax},
          {"area_symmetric_mean", d.areaSymmetricMean},
          {"angle_mean", d.angleMean},     {"angle_max", d.angleMax}};
}

nlohmann::json reportToJson(const ParameterisationReport& r) {
  nlohmann::json charts = nlohmann::json::array();
  for (const ChartReport& c : r.perChart) {
    nlohmann::json j = distortionToJson(c.distortion);
    j["faces"] = c.faces;
    j["arap"] = c.arap;
    charts.push_back(j);
  }
  return {{"charts", r.charts},
          {"faces", r.faces},
          {"width", r.width},
          {"height", r.height},
          {"texel_size", r.texelSize},
          {"gutter", r.gutter},
          {"utilisation", r.utilisation},
          {"filled_fraction", r.filledFraction},
          {"used_fraction", r.usedFraction},
          {"gutter_fraction", r.gutterFraction},
          {"packed_fraction", r.packedFraction},
          {"seconds", r.seconds},
          {"split_rounds", r.splitRounds},
          {"invalid_charts", r.invalidCharts},
          {"distortion", distortionToJson(r.overall)},
          {"per_chart", charts}};
}

void writeUvMesh(const std::filesystem::path& path, const AtlasParameterisation& atlas) {
  writePly(path, atlas.uvMesh);
}

}  // namespace dome::btf
