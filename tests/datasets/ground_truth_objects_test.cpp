#include "dome/datasets/ground_truth_objects.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <cmath>

#include "dome/datasets/mesh_check.h"
#include "dome/datasets/shapes.h"

using namespace dome;

namespace {
Eigen::Vector3d direction(double thetaDeg, double phiDeg) {
  double t = thetaDeg * M_PI / 180, p = phiDeg * M_PI / 180;
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}
}  // namespace

TEST(GroundTruthObjects, EchiniteIsWatertightAndRestsOnTheHolder) {
  EchiniteParams params;
  params.latitudeSegments = 48;
  params.longitudeSegments = 96;
  TriangleMesh mesh = makeEchinite(params);
  MeshReport report = checkMesh(mesh);
  EXPECT_TRUE(report.watertight()) << report.summary();
  EXPECT_EQ(report.genus, 0);
  Eigen::AlignedBox3f box = boundingBox(mesh);
  EXPECT_FLOAT_EQ(box.min().z(), 0.f);
  EXPECT_NEAR(box.max().z(), params.height, 0.15 * params.height);
  EXPECT_NEAR(box.sizes().x(), 2 * params.radius, 0.2 * params.radius);
}

TEST(GroundTruthObjects, EchiniteOutlineIsARoundedPentagon) {
  EchiniteParams p;
  p.tubercleHeight = 0;
  p.defectDepth = 0;
  // At the equator the lobes (phi = 72 k) reach R and the gaps between them R (1 - pentagonality).
  for (int k = 0; k < 5; ++k) {
    double lobe = echiniteRadiusAlong(p, direction(90, 72.0 * k));
    double gap = echiniteRadiusAlong(p, direction(90, 72.0 * k + 36));
    EXPECT_NEAR(lobe, p.radius, 1e-9);
    EXPECT_NEAR(gap, p.radius * (1 - p.pentagonality), 1e-9);
  }
}

TEST(GroundTruthObjects, EchiniteHasTuberclesAlongFiveAmbulacra) {
  EchiniteParams p;
  p.defectDepth = 0;
  EchiniteParams smooth = p;
  smooth.tubercleHeight = 0;
  for (int k = 0; k < 5; ++k) {
    // The best bump near the ambulacrum at a mid latitude stands out by about the tubercle height.
    double best = 0;
    for (double t = 40; t < 60; t += 0.25)
      for (double phi = -4; phi <= 4; phi += 0.25) {
        Eigen::Vector3d d = direction(t, 72.0 * k + phi);
        best = std::max(best, echiniteRadiusAlong(p, d) - echiniteRadiusAlong(smooth, d));
      }
    EXPECT_GT(best, 0.7 * p.tubercleHeight) << "ambulacrum " << k;
    // Between two ambulacra there are none.
    Eigen::Vector3d between = direction(50, 72.0 * k + 36);
    EXPECT_NEAR(echiniteRadiusAlong(p, between), echiniteRadiusAlong(smooth, between), 1e-6);
  }
}

TEST(GroundTruthObjects, EchiniteDefectIsAConcavity) {
  EchiniteParams p;
  EchiniteParams intact = p;
  intact.defectDepth = 0;
  Eigen::Vector3d c = echiniteCentre(p);
  Eigen::Vector3d d = direction(p.defectPolarDeg, p.defectAzimuthDeg);
  Eigen::Vector3d bottom = c + echiniteRadiusAlong(p, d) * d;
  EXPECT_NEAR(echiniteRadiusAlong(intact, d) - echiniteRadiusAlong(p, d), p.defectDepth, 1e-9);
  // The dent's bottom lies below the plane through points of its rim: a
  // concavity, which no silhouette can reveal (the visual hull bridges it).
  double rimAngle = 1.05 * p.defectRadius / p.radius * 180 / M_PI;
  Eigen::Vector3d rimSum = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> rim;
  for (int k = 0; k < 12; ++k) {
    // Rim directions around the defect axis.
    Eigen::Vector3d axis = d;
    Eigen::Vector3d u = axis.cross(Eigen::Vector3d::UnitZ()).normalized(), v = axis.cross(u);
    double a = rimAngle * M_PI / 180, phi = 2 * M_PI * k / 12;
    Eigen::Vector3d rd = (std::cos(a) * axis + std::sin(a) * (std::cos(phi) * u + std::sin(phi) * v)).normalized();
    rim.push_back(c + echiniteRadiusAlong(p, rd) * rd);
    rimSum += rim.back();
  }
  Eigen::Vector3d rimCentre = rimSum / 12;
  double depthBelowRim = (rimCentre - bottom).dot(d);
  EXPECT_GT(depthBelowRim, 0.5 * p.defectDepth);
}

TEST(GroundTruthObjects, ShapesByNameAreWatertight) {
  for (const char* shape : {"sphere", "torus", "sample", "echinite"}) {
    ObjectSpec spec;
    spec.shape = shape;
    spec.echinite.latitudeSegments = 32;
    spec.echinite.longitudeSegments = 64;
    TriangleMesh mesh = makeGroundTruthObject(spec);
    MeshReport report = checkMesh(mesh);
    EXPECT_TRUE(report.watertight()) << shape << ": " << report.summary();
    EXPECT_EQ(report.genus, std::string(shape) == "torus" ? 1 : 0) << shape;
    EXPECT_NEAR(boundingBox(mesh).min().z(), 0.f, 1e-6f) << shape;
  }
}

TEST(GroundTruthObjects, MeshFilePlacedInWorkingVolume) {
  ObjectSpec spec;
  spec.shape = DOME_TEST_BUNNY;
  spec.size = 0.1;
  spec.floatHeight = 0.02;
  TriangleMesh bunny = makeGroundTruthObject(spec);
  Eigen::AlignedBox3f box = boundingBox(bunny);
  EXPECT_NEAR(box.sizes().maxCoeff(), 0.1f, 1e-6f);
  EXPECT_NEAR(box.min().z(), 0.02f, 1e-6f);
  EXPECT_NEAR(box.center().x(), 0.f, 1e-6f);
  EXPECT_NEAR(box.center().y(), 0.f, 1e-6f);
}

TEST(GroundTruthObjects, SubdivisionKeepsTopologyAndBoundsEdges) {
  TriangleMesh torus = makeTorus(0.04, 0.015, 24, 12);
  TriangleMesh fine = subdivideToEdgeLength(torus, 0.002);
  MeshReport report = checkMesh(fine);
  EXPECT_TRUE(report.watertight()) << report.summary();
  EXPECT_EQ(report.genus, 1);
  for (const auto& t : fine.triangles)
    for (int k = 0; k < 3; ++k)
      EXPECT_LE((fine.positions[size_t(t[k])] - fine.positions[size_t(t[(k + 1) % 3])]).norm(), 0.002f);
  EXPECT_NEAR(surfaceArea(fine), surfaceArea(torus), 1e-6 * surfaceArea(torus) + 1e-9);  // midpoints stay on the faces
  EXPECT_THROW(subdivideToEdgeLength(torus, 1e-6, 100000), std::exception);
}

TEST(GroundTruthObjects, DisplacementFollowsTheHeightField) {
  MesoMaterial leather = makeMesoMaterial("leather");
  TriangleMesh base = makePlanarSample(0.02, 0.004, 160);
  TriangleMesh displaced = displaceMesh(base, leather);
  ASSERT_EQ(displaced.positions.size(), base.positions.size());
  EXPECT_TRUE(checkMesh(displaced).closed());
  double sum = 0;
  int top = 0;
  for (size_t i = 0; i < base.positions.size(); ++i) {
    if (base.positions[i].z() < 0.004f - 1e-6f) continue;
    double h = displaced.positions[i].z() - base.positions[i].z();
    EXPECT_NEAR(h, leather.height(base.positions[i].cast<double>()), 1e-6);
    EXPECT_LE(std::abs(h), leather.maxHeight() + 1e-9);
    sum += h;
    ++top;
  }
  // The height field has about zero mean, so the displaced surface stays where the base was.
  EXPECT_LT(std::abs(sum / top), 0.25 * leather.maxHeight());
}
