#include "dome/eval/geometric_error.h"

#include "dome/datasets/error.h"
#include "dome/datasets/random.h"
#include "dome/datasets/shapes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <omp.h>

#include <algorithm>
#include <cmath>

namespace dome::eval {
namespace {

// Distance from the centre to the nearest face plane of a mesh around the origin.
double inradius(const TriangleMesh& mesh) {
  double r = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < mesh.triangles.size(); ++i)
    r = std::min(r, std::abs(mesh.positions[mesh.triangles[i][0]].cast<double>().dot(triangleNormal(mesh, int(i)))));
  return r;
}

TEST(Percentile, NearestRank) {
  std::vector<double> v = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  EXPECT_EQ(percentile(v, 0.95), 10);
  EXPECT_EQ(percentile(v, 0.9), 9);
  EXPECT_EQ(percentile(v, 0.5), 5);
  EXPECT_EQ(percentile(v, 0.0), 1);
  std::vector<double> hundred(100);
  for (int i = 0; i < 100; ++i) hundred[size_t(i)] = i + 1;
  EXPECT_EQ(percentile(hundred, 0.07), 7);  // 0.07 * 100 rounds to 7.000000000000001
  EXPECT_EQ(percentile(hundred, 0.071), 8);
  DistanceStats s = distanceStats({3, 4});
  EXPECT_DOUBLE_EQ(s.mean, 3.5);
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(12.5));
  EXPECT_EQ(s.max, 4);
}

TEST(GeometricError, MeshAgainstItselfIsZero) {
  TriangleMesh torus = makeTorus(1.0, 0.3, 32, 16);
  GeometricErrorOptions options;
  options.reconstructionSamples = options.groundTruthSamples = 5000;
  options.tau = 1e-3;
  options.iouResolution = 48;
  GeometricError e = computeGeometricError(torus, torus, options);
  EXPECT_LT(e.accuracy.max, 1e-12);
  EXPECT_LT(e.completeness.max, 1e-12);
  EXPECT_LT(e.chamferL1, 1e-12);
  EXPECT_LT(e.hausdorff, 1e-12);
  EXPECT_EQ(e.precision, 1.0);
  EXPECT_EQ(e.recall, 1.0);
  EXPECT_EQ(e.fScore, 1.0);
  EXPECT_NEAR(e.normalConsistency, 1.0, 1e-12);
  EXPECT_NEAR(e.normalConsistencySigned, 1.0, 1e-12);
  ASSERT_TRUE(e.volume);
  EXPECT_EQ(e.volume->iou, 1.0);
}

TEST(GeometricError, ConcentricSpheresAreTheRadiusDifferenceApart) {
  // Icospheres of radii 1 and 1.1 with the same subdivision. Each polytope
  // lies between its inscribed ball (radius c R) and its circumscribed ball
  // (R), so every distance in either direction lies in [1.1 c - 1, 1.1 - c];
  // c is measured from the mesh. The interval is 0.1 wide up to ~1e-3.
  TriangleMesh inner = makeIcosphere(1.0, 4), outer = makeIcosphere(1.1, 4);
  const double c = inradius(inner);
  const double lo = 1.1 * c - 1, hi = 1.1 - c;
  ASSERT_LT(hi - lo, 3e-3);
  GeometricErrorOptions options;
  options.reconstructionSamples = options.groundTruthSamples = 20000;
  options.iouResolution = 64;
  for (int direction = 0; direction < 2; ++direction) {
    const TriangleMesh& rec = direction ? inner : outer;
    const TriangleMesh& gt = direction ? outer : inner;
    options.tau = 0.1 - 2e-3;  // just below every distance
    GeometricError e = computeGeometricError(rec, gt, options);
    for (const DistanceStats* s : {&e.accuracy, &e.completeness}) {
      EXPECT_GE(s->mean, lo);
      EXPECT_LE(s->max, hi);
      EXPECT_GE(s->median, lo);
      EXPECT_LE(s->rms, hi);
    }
    EXPECT_NEAR(e.chamferL1, 0.1, hi - lo);
    EXPECT_NEAR(e.chamferL2, 2 * 0.01, 2 * (hi * hi - lo * lo));
    EXPECT_LE(e.hausdorff, hi);
    EXPECT_GE(e.hausdorff95, lo);
    EXPECT_EQ(e.precision, 0.0);
    EXPECT_EQ(e.recall, 0.0);
    EXPECT_EQ(e.fScore, 0.0);
    // The same subdivision: corresponding faces are parallel.
    EXPECT_GT(e.normalConsistency, 0.999);
    EXPECT_GT(e.normalConsistencySigned, 0.999);
    // The inner sphere lies inside the outer one: IoU = V_inner / V_outer exactly.
    const double exact = std::min(e.exactVolumeGroundTruth, e.exactVolumeReconstruction) /
                         std::max(e.exactVolumeGroundTruth, e.exactVolumeReconstruction);
    ASSERT_TRUE(e.volume);
    EXPECT_NEAR(e.volume->iou, exact, 0.02);

    options.tau = 0.1 + 2e-3;  // just above every distance
    e = computeGeometricError(rec, gt, options);
    EXPECT_EQ(e.precision, 1.0);
    EXPECT_EQ(e.recall, 1.0);
    EXPECT_EQ(e.fScore, 1.0);
  }
}

TEST(GeometricError, MatchesABruteForceReference) {
  // A coarse sphere against a shifted, coarser torus piece: every aggregate
  // recomputed from brute-force distances on the same samples.
  TriangleMesh rec = makeIcosphere(0.8, 2, {0.1, 0, 0.05});
  TriangleMesh gt = makeTorus(0.7, 0.35, 12, 8);
  GeometricErrorOptions options;
  options.reconstructionSamples = 1500;
  options.groundTruthSamples = 1200;
  options.seed = 77;
  options.tau = 0.05;
  options.iouResolution = 0;
  GeometricError e = computeGeometricError(rec, gt, options);
  EXPECT_FALSE(e.volume);

  SurfaceSamples recSamples = sampleSurface(rec, 1500, hashSeed(77, 1));
  SurfaceSamples gtSamples = sampleSurface(gt, 1200, hashSeed(77, 2));
  auto brute = [](const SurfaceSamples& s, const TriangleMesh& target, std::vector<double>& d, std::vector<double>& dots) {
    for (size_t i = 0; i < s.size(); ++i) {
      ClosestPoint c = closestPointBruteForce(target, s.positions[i]);
      d.push_back(c.distance);
      dots.push_back(s.normals[i].dot(triangleNormal(target, c.triangle)));
    }
  };
  std::vector<double> acc, comp, accDots, compDots;
  brute(recSamples, gt, acc, accDots);
  brute(gtSamples, rec, comp, compDots);
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / double(v.size());
  };
  auto meanAbs = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += std::abs(x);
    return s / double(v.size());
  };
  auto meanSq = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x * x;
    return s / double(v.size());
  };
  auto fraction = [](const std::vector<double>& v, double tau) {
    return double(std::count_if(v.begin(), v.end(), [&](double x) { return x < tau; })) / double(v.size());
  };
  EXPECT_NEAR(e.accuracy.mean, mean(acc), 1e-12);
  EXPECT_NEAR(e.completeness.mean, mean(comp), 1e-12);
  EXPECT_NEAR(e.accuracy.rms, std::sqrt(meanSq(acc)), 1e-12);
  EXPECT_NEAR(e.accuracy.max, *std::max_element(acc.begin(), acc.end()), 1e-12);
  EXPECT_NEAR(e.completeness.max, *std::max_element(comp.begin(), comp.end()), 1e-12);
  EXPECT_NEAR(e.chamferL1, 0.5 * (mean(acc) + mean(comp)), 1e-12);
  EXPECT_NEAR(e.chamferL2, meanSq(acc) + meanSq(comp), 1e-12);
  EXPECT_NEAR(e.hausdorff, std::max(*std::max_element(acc.begin(), acc.end()), *std::max_element(comp.begin(), comp.end())), 1e-12);
  std::vector<double> sortedAcc = acc, sortedComp = comp;
  std::sort(sortedAcc.begin(), sortedAcc.end());
  std::sort(sortedComp.begin(), sortedComp.end());
  // Nearest rank: the 95th percentile of 1500 values is the 1425th smallest, of 1200 the 1140th.
  EXPECT_NEAR(e.hausdorff95, std::max(sortedAcc[1424], sortedComp[1139]), 1e-12);
  EXPECT_NEAR(e.hausdorff99, std::max(sortedAcc[1484], sortedComp[1187]), 1e-12);
  const double p = fraction(acc, 0.05), r = fraction(comp, 0.05);
  EXPECT_DOUBLE_EQ(e.precision, p);
  EXPECT_DOUBLE_EQ(e.recall, r);
  EXPECT_NEAR(e.fScore, 2 * p * r / (p + r), 1e-12);
  EXPECT_GT(p, 0.01);  // the meshes intersect: neither fraction is trivial
  EXPECT_LT(p, 0.99);
  EXPECT_NEAR(e.normalConsistency, 0.5 * (meanAbs(accDots) + meanAbs(compDots)), 1e-12);
  EXPECT_NEAR(e.normalConsistencySigned, 0.5 * (mean(accDots) + mean(compDots)), 1e-12);
}

TEST(GeometricError, FlippedOrientationShowsInTheSignedNormalConsistency) {
  TriangleMesh sphere = makeIcosphere(1.0, 3), flipped = sphere;
  for (auto& t : flipped.triangles) std::swap(t[1], t[2]);
  GeometricErrorOptions options;
  options.reconstructionSamples = options.groundTruthSamples = 2000;
  options.iouResolution = 0;
  GeometricError e = computeGeometricError(flipped, sphere, options);
  EXPECT_NEAR(e.normalConsistency, 1.0, 1e-9);
  EXPECT_NEAR(e.normalConsistencySigned, -1.0, 1e-9);
}

TEST(GeometricError, IsIdenticalForAnyThreadCount) {
  TriangleMesh rec = makeTorus(1.0, 0.3, 20, 10), gt = makeTorus(1.02, 0.28, 40, 20);
  GeometricErrorOptions options;
  options.reconstructionSamples = options.groundTruthSamples = 20000;
  options.iouResolution = 32;
  omp_set_num_threads(1);
  nlohmann::json one = jsonFromGeometricError(computeGeometricError(rec, gt, options));
  omp_set_num_threads(2);
  nlohmann::json two = jsonFromGeometricError(computeGeometricError(rec, gt, options));
  EXPECT_EQ(one.dump(), two.dump());
  EXPECT_DOUBLE_EQ(one["tau"].get<double>(), defaultTau(gt));
}

TEST(GeometricError, EmptyMeshIsBadInput) {
  TriangleMesh empty, sphere = makeIcosphere(1.0, 1);
  EXPECT_THROW(computeGeometricError(empty, sphere, {}), InputError);
  EXPECT_THROW(computeGeometricError(sphere, empty, {}), InputError);
}

}  // namespace
}  // namespace dome::eval
