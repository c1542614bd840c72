#include "dome/eval/surface_sampling.h"

#include "dome/datasets/error.h"
#include "dome/datasets/shapes.h"
#include "dome/eval/point_mesh_distance.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

namespace dome::eval {
namespace {

TEST(SampleSurface, PointsLieOnTheirTriangleWithItsNormal) {
  TriangleMesh torus = makeTorus(1.0, 0.25, 16, 8);
  SurfaceSamples s = sampleSurface(torus, 2000, 5);
  ASSERT_EQ(s.size(), 2000u);
  for (size_t i = 0; i < s.size(); ++i) {
    const Eigen::Vector3i& t = torus.triangles[size_t(s.triangles[i])];
    Eigen::Vector3d a = torus.positions[t[0]].cast<double>(), b = torus.positions[t[1]].cast<double>(),
                    c = torus.positions[t[2]].cast<double>();
    EXPECT_NEAR((closestPointOnTriangle(s.positions[i], a, b, c) - s.positions[i]).norm(), 0, 1e-12);
    EXPECT_NEAR(s.normals[i].norm(), 1, 1e-12);
    EXPECT_NEAR(s.normals[i].dot((b - a).cross(c - a).normalized()), 1, 1e-12);
  }
}

TEST(SampleSurface, IsDeterministicAndIndependentOfThreads) {
  TriangleMesh sphere = makeIcosphere(1.0, 3);
  omp_set_num_threads(1);
  SurfaceSamples one = sampleSurface(sphere, 5000, 42);
  omp_set_num_threads(2);
  SurfaceSamples two = sampleSurface(sphere, 5000, 42);
  SurfaceSamples other = sampleSurface(sphere, 5000, 43);
  EXPECT_EQ(one.positions, two.positions);
  EXPECT_EQ(one.triangles, two.triangles);
  EXPECT_NE(one.positions, other.positions);
  // A prefix of a larger set is the smaller set: sample i depends on (seed, i) only.
  SurfaceSamples more = sampleSurface(sphere, 6000, 42);
  EXPECT_TRUE(std::equal(one.positions.begin(), one.positions.end(), more.positions.begin()));
}

TEST(SampleSurface, IsAreaWeightedAndUniformWithinTriangles) {
  // A 1 x 2 x 4 box: faces of area 2, 4 and 8 (two of each).
  TriangleMesh box = makeBox({0, 0, 0}, {1, 2, 4});
  const size_t n = 200000;
  SurfaceSamples s = sampleSurface(box, n, 9);
  const double area = 2 * (2 + 4 + 8);
  std::vector<double> triangleArea(box.triangles.size());
  for (size_t i = 0; i < box.triangles.size(); ++i) {
    const auto& t = box.triangles[i];
    triangleArea[i] = 0.5 * (box.positions[t[1]] - box.positions[t[0]]).cast<double>()
                                .cross((box.positions[t[2]] - box.positions[t[0]]).cast<double>()).norm();
  }
  std::vector<size_t> counts(box.triangles.size(), 0);
  std::vector<Eigen::Vector3d> sums(box.triangles.size(), Eigen::Vector3d::Zero());
  for (size_t i = 0; i < n; ++i) {
    ++counts[size_t(s.triangles[i])];
    sums[size_t(s.triangles[i])] += s.positions[i];
  }
  for (size_t i = 0; i < counts.size(); ++i) {
    const double p = triangleArea[i] / area;
    const double sigma = std::sqrt(n * p * (1 - p));
    EXPECT_NEAR(double(counts[i]), n * p, 5 * sigma) << "triangle " << i;
    // Uniform within the triangle: the mean sample is the centroid.
    const auto& t = box.triangles[i];
    Eigen::Vector3d centroid = (box.positions[t[0]] + box.positions[t[1]] + box.positions[t[2]]).cast<double>() / 3;
    EXPECT_LT((sums[i] / double(counts[i]) - centroid).norm(), 0.02) << "triangle " << i;
  }
}

TEST(SampleSurface, SkipsDegenerateTrianglesAndRejectsArealess) {
  TriangleMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}};
  mesh.triangles = {{0, 1, 3}, {0, 1, 2}, {1, 3, 0}};  // the first and last have no area
  SurfaceSamples s = sampleSurface(mesh, 1000, 1);
  for (int t : s.triangles) EXPECT_EQ(t, 1);
  TriangleMesh flat;
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_THROW(sampleSurface(flat, 10, 1), InputError);
}

TEST(SampleCountForDensity, IsAreaTimesDensity) {
  TriangleMesh box = makeBox({0, 0, 0}, {1, 1, 1});
  EXPECT_EQ(sampleCountForDensity(box, 100), 600u);
  EXPECT_EQ(sampleCountForDensity(box, 1e-9), 1u);
}

}  // namespace
}  // namespace dome::eval
