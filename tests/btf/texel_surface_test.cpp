#include "dome/btf/texel_surface.h"

#include "dome/btf/parameterisation.h"
#include "dome/datasets/random.h"
#include "dome/datasets/shapes.h"
#include "param_test_meshes.h"

#include <gtest/gtest.h>

namespace dome::btf {
namespace {

using testing::makePlanePatch;

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5), as barycentrics.
Eigen::Vector3d closestBarycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                   const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) { const double v = d1 / (d1 - d3); return {1 - v, v, 0}; }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) { const double w = d2 / (d2 - d6); return {1 - w, 0, w}; }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) { const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6)); return {0, 1 - w, w}; }
  const double denom = 1 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

ParameterisationOptions smallOptions(double texel) {
  ParameterisationOptions o;
  o.segmentation.facesPerChart = 120;
  o.packing.texelSize = texel;
  o.packing.gutter = 2;
  return o;
}

TEST(TexelSurface, PointsLieOnTheMeshWithItsNormals) {
  const TriangleMesh sphere = makeIcosphere(0.05, 2);
  // The parameterisation keeps the input's normals (the icosphere's are exact).
  const std::vector<Eigen::Vector3f> vn = sphere.normals.empty() ? computeVertexNormals(sphere) : sphere.normals;
  const AtlasParameterisation atlas = parameterise(sphere, smallOptions(0.002));
  const TexelSurface& s = atlas.texels;
  ASSERT_GT(s.count(TexelKind::Interior), 500u);
  EXPECT_GT(s.count(TexelKind::Edge), 0u);
  int checked = 0;
  for (size_t k = 0; k < s.size(); k += 3) {
    if (s.kindOf(k) != TexelKind::Interior && s.kindOf(k) != TexelKind::Edge) continue;
    // Brute force over all input triangles: distance to the mesh and the
    // interpolated vertex normal at the closest point.
    const Eigen::Vector3d p = s.position(k).cast<double>();
    double best = 1e300;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3i& t : sphere.triangles) {
      const Eigen::Vector3d a = sphere.positions[t[0]].cast<double>(), b = sphere.positions[t[1]].cast<double>(),
                            c = sphere.positions[t[2]].cast<double>();
      const Eigen::Vector3d w = closestBarycentric(p, a, b, c);
      const double d = (w[0] * a + w[1] * b + w[2] * c - p).norm();
      if (d < best) best = d, normal = (w[0] * vn[t[0]] + w[1] * vn[t[1]] + w[2] * vn[t[2]]).cast<double>().normalized();
    }
    EXPECT_LT(best, 1e-7);
    EXPECT_GT(normal.dot(s.normal(k).cast<double>()), 1 - 1e-5);
    // An orthonormal, right-handed frame.
    const Eigen::Vector3f n = s.normal(k), t = s.tangent(k), b = s.bitangent(k);
    EXPECT_NEAR(n.norm(), 1, 1e-5);
    EXPECT_NEAR(t.norm(), 1, 1e-5);
    EXPECT_NEAR(n.dot(t), 0, 1e-5);
    EXPECT_LT((b - n.cross(t)).norm(), 1e-5);
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(TexelSurface, NormalsOfAPlaneAreTheFaceNormal) {
  const TriangleMesh plane = makePlanePatch(10, 10, 0.01, Eigen::Vector3d(0.1, 0, 0));
  const AtlasParameterisation atlas = parameterise(plane, smallOptions(0.001));
  const Eigen::Vector3f n = (testing::tiltedFrame() * Eigen::Vector3d::UnitZ()).cast<float>();
  const TexelSurface& s = atlas.texels;
  for (size_t k = 0; k < s.size(); ++k)
    if (s.kindOf(k) != TexelKind::Empty) {
      EXPECT_GT(s.normal(k).dot(n), 1 - 1e-6f);
    }
}

TEST(TexelSurface, TangentFollowsTheChartUAxis) {
  // A planar chart: one texel step in +u moves the surface point by one
  // texel size along the tangent (and one in +v along the bitangent).
  const double h = 0.001;
  const TriangleMesh plane = makePlanePatch(8, 5, 0.01, Eigen::Vector3d(0.05, 0.02, -0.03));
  const AtlasParameterisation atlas = parameterise(plane, smallOptions(h));
  ASSERT_EQ(atlas.report.charts, 1);
  const TexelSurface& s = atlas.texels;
  int pairs = 0;
  for (int j = 0; j + 1 < s.height; ++j)
    for (int i = 0; i + 1 < s.width; ++i) {
      const size_t k = s.index(i, j), ku = s.index(i + 1, j), kv = s.index(i, j + 1);
      if (s.kindOf(k) != TexelKind::Interior) continue;
      if (s.kindOf(ku) == TexelKind::Interior) {
        EXPECT_LT((s.position(ku) - s.position(k) - float(h) * s.tangent(k)).norm(), 1e-4 * h);
        ++pairs;
      }
      if (s.kindOf(kv) == TexelKind::Interior) {
        EXPECT_LT((s.position(kv) - s.position(k) - float(h) * s.bitangent(k)).norm(), 1e-4 * h);
      }
    }
  EXPECT_GT(pairs, 1000);
}

// Bilinear lookups at points of every triangle (random ones, its corners and
// edge midpoints, where a lookup reaches farthest out) read filled texels of
// that triangle's chart, for the smallest gutter that promises it and a wider one.
TEST(TexelSurface, BilinearLookupsInsideChartsReadFilledTexelsOfTheirChart) {
  const TriangleMesh sphere = makeIcosphere(0.05, 2);
  for (int gutter : {1, 2}) {
    ParameterisationOptions options = smallOptions(0.002);
    options.packing.gutter = gutter;
    const AtlasParameterisation atlas = parameterise(sphere, options);
    const TexelSurface& s = atlas.texels;
    const TriangleMesh& m = atlas.uvMesh;
    Rng rng(5);
    for (size_t t = 0; t < m.triangleCount(); ++t)
      for (int sample = 0; sample < 26; ++sample) {
        double a = rng.uniformDouble(), b = rng.uniformDouble();
        if (a + b > 1) a = 1 - a, b = 1 - b;
        if (sample >= 20) {
          const double fixed[6][2] = {{0, 0}, {1, 0}, {0, 1}, {0.5, 0}, {0, 0.5}, {0.5, 0.5}};
          a = fixed[sample - 20][0], b = fixed[sample - 20][1];
        }
        const Eigen::Vector3i& tri = m.triangles[t];
        const Eigen::Vector2d uv = ((1 - a - b) * m.uvs[tri[0]] + a * m.uvs[tri[1]] + b * m.uvs[tri[2]]).cast<double>();
        // The four texels a bilinear lookup at uv blends.
        const double x = uv.x() * s.width - 0.5, y = uv.y() * s.height - 0.5;
        const int i0 = int(std::floor(x)), j0 = int(std::floor(y));
        for (int dj = 0; dj < 2; ++dj)
          for (int di = 0; di < 2; ++di) {
            const int i = std::clamp(i0 + di, 0, s.width - 1), j = std::clamp(j0 + dj, 0, s.height - 1);
            const size_t k = s.index(i, j);
            ASSERT_NE(s.kindOf(k), TexelKind::Empty) << "gutter " << gutter << " triangle " << t << " texel " << i << "," << j;
            ASSERT_EQ(s.chart[k], atlas.chartOfFace[t]) << "gutter " << gutter;
          }
      }
  }
}

TEST(TexelSurface, RejectsAMeshWithoutUvs) {
  const TriangleMesh sphere = makeIcosphere(1, 1);
  EXPECT_ANY_THROW(computeTexelSurface(sphere, std::vector<int>(sphere.triangleCount(), 0), 16, 16, 1));
}

}  // namespace
}  // namespace dome::btf
