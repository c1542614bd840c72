#include "dome/btf/chart_segmentation.h"

#include "dome/datasets/shapes.h"
#include "param_test_meshes.h"

#include <gtest/gtest.h>

#include <numeric>

namespace dome::btf {
namespace {

using testing::checkDisc;
using testing::makeCylinder;

void expectAllDiscs(const TriangleMesh& mesh, const std::vector<int>& chartOfFace) {
  ASSERT_EQ(chartOfFace.size(), mesh.triangleCount());
  for (int c : chartOfFace) ASSERT_GE(c, 0);
  const std::vector<std::vector<int>> charts = facesOfCharts(chartOfFace);
  for (size_t c = 0; c < charts.size(); ++c) {
    ASSERT_FALSE(charts[c].empty()) << "chart " << c;
    const testing::DiscCheck d = checkDisc(mesh.triangles, charts[c]);
    EXPECT_EQ(d.euler, 1) << "chart " << c;
    EXPECT_EQ(d.loops, 1) << "chart " << c;
    EXPECT_TRUE(d.simple) << "chart " << c;
  }
}

TEST(ChartSegmentation, IcosphereIsCutIntoDiscs) {
  const TriangleMesh sphere = makeIcosphere(1.0, 3);
  ChartSegmentationOptions options;
  options.facesPerChart = 150;
  const FaceAdjacency adj = buildFaceAdjacency(sphere);
  const std::vector<int> charts = segmentCharts(sphere, adj, options);
  expectAllDiscs(sphere, charts);
  const int count = *std::max_element(charts.begin(), charts.end()) + 1;
  EXPECT_GE(count, 4);  // a sphere needs at least two; 1280 / 150 seeds
  EXPECT_LE(count, 40);
}

TEST(ChartSegmentation, TorusIsCutIntoDiscs) {
  const TriangleMesh torus = makeTorus(1.0, 0.3, 48, 16);
  const FaceAdjacency adj = buildFaceAdjacency(torus);
  ChartSegmentationOptions options;
  options.facesPerChart = 400;
  expectAllDiscs(torus, segmentCharts(torus, adj, options));
}

TEST(ChartSegmentation, BoxFacesBecomeCharts) {
  const TriangleMesh box = makeBox(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 2, 3));
  ChartSegmentationOptions options;
  options.facesPerChart = 1000;
  options.maxNormalAngleDeg = 45;
  options.minChartFaces = 1;
  options.normalSmoothingIterations = 0;  // the raw face normals
  const std::vector<int> charts = segmentCharts(box, buildFaceAdjacency(box), options);
  const auto faces = facesOfCharts(charts);
  ASSERT_EQ(faces.size(), 6u);
  for (const auto& f : faces) {
    ASSERT_EQ(f.size(), 2u);
    const auto normal = [&](int t) {
      const Eigen::Vector3i& v = box.triangles[t];
      return Eigen::Vector3f((box.positions[v[1]] - box.positions[v[0]]).cross(box.positions[v[2]] - box.positions[v[0]]).normalized());
    };
    EXPECT_GT(normal(f[0]).dot(normal(f[1])), 0.9999f);
  }
}

TEST(ChartSegmentation, TopologyOfTubeAndSplitToDiscs) {
  const TriangleMesh tube = makeCylinder(1.0, 2 * M_PI, 1.0, 24, 4, true);
  const FaceAdjacency adj = buildFaceAdjacency(tube);
  std::vector<int> all(tube.triangleCount());
  std::iota(all.begin(), all.end(), 0);
  const ChartTopology t = chartTopology(tube, adj, all);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.boundaryLoops, 2);
  EXPECT_EQ(t.euler(), 0);
  EXPECT_FALSE(t.isDisc());
  std::vector<int> label(tube.triangleCount(), 0);
  const int count = makeChartsDiscs(tube, adj, label);
  EXPECT_GE(count, 2);
  expectAllDiscs(tube, label);
}

TEST(ChartSegmentation, DisconnectedChartSplitsIntoComponents) {
  const TriangleMesh two = mergeMeshes({makeIcosphere(1.0, 1), makeIcosphere(1.0, 1, Eigen::Vector3d(3, 0, 0))});
  const FaceAdjacency adj = buildFaceAdjacency(two);
  std::vector<int> all(two.triangleCount());
  std::iota(all.begin(), all.end(), 0);
  const ChartTopology t = chartTopology(two, adj, all);
  EXPECT_EQ(t.components, 2);
  EXPECT_EQ(t.boundaryLoops, 0);
  const auto parts = splitChart(adj, all);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].size(), 80u);
  EXPECT_EQ(parts[1].size(), 80u);
}

}  // namespace
}  // namespace dome::btf
