#include "dome/btf/parameterisation.h"

#include "dome/datasets/mesh_check.h"
#include "dome/datasets/shapes.h"
#include "param_test_meshes.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace dome::btf {
namespace {

using testing::checkDisc;
using testing::makeCylinder;
using testing::makePlanePatch;

double signedUvArea(const TriangleMesh& m, const Eigen::Vector3i& t) {
  const Eigen::Vector2f a = m.uvs[t[1]] - m.uvs[t[0]], b = m.uvs[t[2]] - m.uvs[t[0]];
  return 0.5 * (double(a.x()) * b.y() - double(a.y()) * b.x());
}

TEST(Parameterisation, SphereIsCutIntoFlatDiscsWithoutFlips) {
  const TriangleMesh sphere = makeIcosphere(0.05, 3);
  ParameterisationOptions options;
  options.segmentation.facesPerChart = 200;
  options.packing.texelSize = 0.001;
  const AtlasParameterisation atlas = parameterise(sphere, options);
  const TriangleMesh& m = atlas.uvMesh;
  ASSERT_EQ(m.triangleCount(), sphere.triangleCount());
  ASSERT_EQ(m.uvs.size(), m.vertexCount());
  ASSERT_EQ(atlas.inputVertex.size(), m.vertexCount());
  EXPECT_GT(m.vertexCount(), sphere.vertexCount());  // seams split
  EXPECT_GE(atlas.report.charts, 2);
  EXPECT_EQ(atlas.report.invalidCharts, 0);
  EXPECT_EQ(atlas.report.overall.flipped, 0);
  // Same triangles, same places: each uv vertex is its input vertex.
  for (size_t f = 0; f < m.triangleCount(); ++f)
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(atlas.inputVertex[m.triangles[f][i]], sphere.triangles[f][i]);
      EXPECT_EQ(m.positions[m.triangles[f][i]], sphere.positions[sphere.triangles[f][i]]);
    }
  // Every chart of the uv mesh is a disc, and no triangle is flipped.
  std::vector<std::vector<int>> charts(atlas.report.charts);
  for (size_t f = 0; f < m.triangleCount(); ++f) charts[atlas.chartOfFace[f]].push_back(int(f));
  for (const auto& faces : charts) {
    const testing::DiscCheck d = checkDisc(m.triangles, faces);
    EXPECT_EQ(d.euler, 1);
    EXPECT_EQ(d.loops, 1);
    EXPECT_TRUE(d.simple);
  }
  for (const Eigen::Vector3i& t : m.triangles) EXPECT_GT(signedUvArea(m, t), 0);
  // A vertex belongs to one chart only (one uv per vertex).
  std::vector<int> chartOfVertex(m.vertexCount(), -1);
  for (size_t f = 0; f < m.triangleCount(); ++f)
    for (int i = 0; i < 3; ++i) {
      int& c = chartOfVertex[m.triangles[f][i]];
      EXPECT_TRUE(c < 0 || c == atlas.chartOfFace[f]);
      c = atlas.chartOfFace[f];
    }
  // All uvs inside the atlas; the sphere is nearly developable per chart.
  for (const Eigen::Vector2f& uv : m.uvs) EXPECT_TRUE(uv.minCoeff() > 0 && uv.maxCoeff() < 1);
  EXPECT_LT(atlas.report.overall.angleMean, options.maxChartAngleDistortion);
  EXPECT_GT(atlas.report.utilisation, 0.3);
}

TEST(Parameterisation, PlaneAndCylinderReportNoDistortion) {
  ParameterisationOptions options;
  options.packing.texelSize = 0.002;
  // The plane is one chart; the cylinder (115 degrees) is cut by the normal
  // cone, and each part is flattened isometrically.
  for (const TriangleMesh& mesh : {makePlanePatch(10, 7, 0.02, Eigen::Vector3d::Zero()), makeCylinder(0.1, 2.0, 0.2, 20, 10)}) {
    const AtlasParameterisation atlas = parameterise(mesh, options);
    const DistortionStats& d = atlas.report.overall;
    if (mesh.vertexCount() == 11 * 8) {
      EXPECT_EQ(atlas.report.charts, 1);
    }
    EXPECT_NEAR(d.scale, 1 / (0.002 * 0.002), 1e-3 * d.scale);
    EXPECT_NEAR(d.areaMin, 1, 1e-5);
    EXPECT_NEAR(d.areaMax, 1, 1e-5);
    EXPECT_NEAR(d.angleMax, 1, 1e-5);
  }
}

TEST(Parameterisation, OpenTubeIsCut) {
  ParameterisationOptions options;
  options.packing.texelSize = 0.005;
  const TriangleMesh tube = makeCylinder(0.1, 2 * M_PI, 0.3, 32, 8, true);
  const AtlasParameterisation atlas = parameterise(tube, options);
  EXPECT_GE(atlas.report.charts, 2);
  EXPECT_NEAR(atlas.report.overall.angleMax, 1, 1e-4);
  EXPECT_EQ(atlas.report.overall.flipped, 0);
}

TEST(Parameterisation, AtlasResolutionAndJsonReport) {
  ParameterisationOptions options;
  options.segmentation.facesPerChart = 100;
  options.packing.atlasResolution = 128;
  const AtlasParameterisation atlas = parameterise(makeTorus(0.05, 0.02, 40, 16), options);
  EXPECT_EQ(atlas.texels.width, 128);
  EXPECT_EQ(atlas.texels.height, 128);
  const nlohmann::json j = reportToJson(atlas.report);
  EXPECT_EQ(j["width"], 128);
  EXPECT_EQ(j["charts"], atlas.report.charts);
  EXPECT_EQ(j["per_chart"].size(), size_t(atlas.report.charts));
  EXPECT_EQ(j["distortion"]["flipped"], 0);
  EXPECT_DOUBLE_EQ(j["distortion"]["angle_mean"].get<double>(), atlas.report.overall.angleMean);
  int faces = 0;
  for (const auto& c : j["per_chart"]) faces += c["faces"].get<int>();
  EXPECT_EQ(faces, int(atlas.uvMesh.triangleCount()));
}

TEST(Parameterisation, UvMeshPlyRoundTripAndDeterminism) {
  ParameterisationOptions options;
  options.segmentation.facesPerChart = 150;
  options.packing.texelSize = 0.002;
  const TriangleMesh sphere = makeIcosphere(0.05, 2);
  const AtlasParameterisation a = parameterise(sphere, options), b = parameterise(sphere, options);
  EXPECT_EQ(a.uvMesh.uvs, b.uvMesh.uvs);
  EXPECT_EQ(a.texels.px, b.texels.px);
  EXPECT_EQ(a.texels.tx, b.texels.tx);
  dome::test::TempDir dir;
  const auto path = dir.path() / "atlas.ply";
  writeUvMesh(path, a);
  const TriangleMesh back = readMesh(path);
  ASSERT_EQ(back.vertexCount(), a.uvMesh.vertexCount());
  ASSERT_EQ(back.triangleCount(), a.uvMesh.triangleCount());
  // Seam vertices differ in uv, so none were merged back: the same arrays.
  EXPECT_EQ(back.triangles, a.uvMesh.triangles);
  EXPECT_EQ(back.uvs, a.uvMesh.uvs);
}

TEST(Parameterisation, SameResultForAnyThreadCount) {
  ParameterisationOptions options;
  options.segmentation.facesPerChart = 60;
  options.packing.texelSize = 0.003;
  const TriangleMesh torus = makeTorus(0.05, 0.02, 40, 16);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const AtlasParameterisation one = parameterise(torus, options);
  omp_set_num_threads(std::max(2, threads));
  const AtlasParameterisation many = parameterise(torus, options);
  omp_set_num_threads(threads);
  EXPECT_EQ(one.chartOfFace, many.chartOfFace);
  EXPECT_EQ(one.uvMesh.uvs, many.uvMesh.uvs);
  EXPECT_EQ(one.texels.px, many.texels.px);
  EXPECT_EQ(one.texels.nz, many.texels.nz);
  EXPECT_EQ(one.texels.ty, many.texels.ty);
  EXPECT_EQ(one.texels.kind, many.texels.kind);
}

// A hull-like mesh: a lumpy blob meshed by marching tetrahedra on a 64^3
// grid (the staircase and slivers of a carved hull), at texels of the grid's
// cell size. The atlas keeps every invariant (checked by sampling, apart from
// the library's rasterisation) and is used densely.
TEST(Parameterisation, HullLikeMeshPacksDenselyWithItsInvariants) {
  const auto blob = [](const Eigen::Vector3d& p) {
    const double r = p.norm(), theta = std::acos(std::clamp(p.z() / std::max(r, 1e-12), -1.0, 1.0)),
                 phi = std::atan2(p.y(), p.x());
    return p.cwiseProduct(Eigen::Vector3d(1, 1.3, 0.8)).norm() - 0.045 * (1 + 0.25 * std::sin(5 * theta) * std::cos(4 * phi));
  };
  const int cells = 64;
  const TriangleMesh hull = testing::marchingTetrahedra(blob, 0.08, cells);
  ASSERT_TRUE(checkMesh(hull).watertight());
  ParameterisationOptions options;
  options.packing.texelSize = 0.16 / cells;
  const AtlasParameterisation atlas = parameterise(hull, options);
  const ParameterisationReport& r = atlas.report;
  const TexelSurface& s = atlas.texels;
  EXPECT_EQ(r.invalidCharts, 0);
  EXPECT_EQ(r.overall.flipped, 0);
  EXPECT_LT(r.overall.angleMean, options.maxChartAngleDistortion);
  // Used: texels carrying surface samples, over the whole atlas.
  const double texels = double(s.size());
  EXPECT_DOUBLE_EQ(r.usedFraction, double(s.count(TexelKind::Interior) + s.count(TexelKind::Edge)) / texels);
  EXPECT_DOUBLE_EQ(r.gutterFraction, double(s.count(TexelKind::Gutter)) / texels);
  EXPECT_GE(r.usedFraction, 0.65);
  EXPECT_GT(r.packedFraction, r.usedFraction);
  // The charts in atlas texels: none touches a texel of another, or comes
  // within the gutter of one; the texels a chart touches carry its samples,
  // those within the gutter belong to it.
  std::vector<std::vector<std::array<Eigen::Vector2d, 3>>> charts(size_t(r.charts));
  const Eigen::Vector2d size(s.width, s.height);
  for (size_t f = 0; f < atlas.uvMesh.triangleCount(); ++f) {
    std::array<Eigen::Vector2d, 3> v;
    for (int i = 0; i < 3; ++i) v[size_t(i)] = atlas.uvMesh.uvs[atlas.uvMesh.triangles[f][i]].cast<double>().cwiseProduct(size);
    charts[size_t(atlas.chartOfFace[f])].push_back(v);
  }
  const testing::TexelOwners touched = testing::texelOwners(s.width, s.height, charts, 0.5);
  const testing::TexelOwners read = testing::texelOwners(s.width, s.height, charts, options.packing.gutter);
  EXPECT_EQ(touched.outside + touched.shared + read.outside + read.shared, 0);
  int wrong = 0;
  for (size_t k = 0; k < s.size(); ++k) {
    if (touched.owner[k] >= 0)
      wrong += !(s.kindOf(k) == TexelKind::Interior || s.kindOf(k) == TexelKind::Edge) || s.chart[k] != touched.owner[k];
    else if (read.owner[k] >= 0)
      wrong += s.kindOf(k) == TexelKind::Empty || s.chart[k] != read.owner[k];
  }
  EXPECT_EQ(wrong, 0);
}

TEST(Parameterisation, RejectsBadInput) {
  EXPECT_ANY_THROW(parameterise(TriangleMesh{}, ParameterisationOptions{}));
  ParameterisationOptions noSize;
  EXPECT_ANY_THROW(parameterise(makeIcosphere(1, 1), noSize));
}

}  // namespace
}  // namespace dome::btf
