#include "dome/eval/observability.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/camera.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"
#include "dome/datasets/shapes.h"
#include "dome/eval/geometric_error.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace dome::eval {
namespace {

// One camera at (0, 0, distance) looking at the origin.
Camera cameraAbove(double distance, double focalPx, int size = 400) {
  Camera c;
  c.width = c.height = size;
  c.K << focalPx, 0, (size - 1) / 2.0, 0, focalPx, (size - 1) / 2.0, 0, 0, 1;
  Eigen::Vector3d eye(0, 0, distance);
  c.R = lookAtRotation(eye, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  c.t = -c.R * eye;
  return c;
}

TEST(Observability, OneCameraSeesTheCapOfASphereFacingIt) {
  // A point r n of a sphere faces a camera at distance D on the axis when
  // n_z > r / D: the cap's share of the area is (1 - r / D) / 2.
  const double r = 0.5, D = 3.0;
  TriangleMesh sphere = makeIcosphere(r, 4);
  RayCaster caster(sphere);
  Rig rig;
  rig.cameras = {cameraAbove(D, 500)};
  SurfaceSamples s = sampleSurface(sphere, 20000, 3);
  std::vector<uint8_t> seen = observedByRig(rig, caster, s.positions, s.normals);
  double fraction = 0;
  for (uint8_t v : seen) fraction += v;
  fraction /= double(seen.size());
  EXPECT_NEAR(fraction, (1 - r / D) / 2, 0.015);
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.normals[i].z() > r / D + 0.02) {
      EXPECT_TRUE(seen[i]) << i;
    } else if (s.normals[i].z() < r / D - 0.02) {
      EXPECT_FALSE(seen[i]) << i;
    }
  }
}

TEST(Observability, PointsOutsideTheImageOrBehindAnOccluderAreNotSeen) {
  TriangleMesh sphere = makeIcosphere(0.5, 3);
  const Eigen::Vector3d top(0, 0, 0.5), side = Eigen::Vector3d(0.3, 0, 0.4);
  // Narrow field of view: half-width at the sphere's top is 2.5 * 200 / 5000 = 0.1.
  Camera narrow = cameraAbove(3.0, 5000);
  RayCaster open(sphere);
  EXPECT_TRUE(seenByCamera(narrow, open, top, top.normalized()));
  EXPECT_FALSE(seenByCamera(narrow, open, side, side.normalized()));
  Camera wide = cameraAbove(3.0, 500);
  EXPECT_TRUE(seenByCamera(wide, open, side, side.normalized()));
  EXPECT_FALSE(seenByCamera(wide, open, -top, -top.normalized()));  // faces away
  // A lid between the camera and the sphere hides all of it.
  TriangleMesh scene = mergeMeshes({sphere, makeBox({-1, -1, 1.5}, {1, 1, 1.6})});
  RayCaster covered(scene);
  EXPECT_FALSE(seenByCamera(wide, covered, top, top.normalized()));
  EXPECT_FALSE(seenByCamera(wide, covered, side, side.normalized()));
}

TEST(Observability, AHemisphereDomeNeverSeesTheUnderside) {
  DomeRigSpec spec;
  spec.radius = 1.0;
  spec.width = 160;
  spec.height = 120;
  spec.focalPx = 300;
  Rig rig = buildDomeRig(spec);
  TriangleMesh sphere = makeIcosphere(0.05, 3);
  RayCaster caster(sphere);
  const Eigen::Vector3d bottom(0, 0, -0.05), top(0, 0, 0.05);
  std::vector<uint8_t> seen = observedByRig(rig, caster, {bottom, top}, {-Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()});
  EXPECT_EQ(seen[0], 0);
  EXPECT_EQ(seen[1], 1);
}

TEST(Observability, MaskMakesCompletenessCountOnlyWhatCamerasSee) {
  // The reconstruction is the upper half of the ground-truth sphere. One
  // camera above sees only n_z > r / D, all of it on that half: with the mask
  // recall is 1, without it about a half.
  const double r = 0.5, D = 3.0;
  TriangleMesh gt = makeIcosphere(r, 4), cap;
  cap.positions = gt.positions;
  for (const auto& t : gt.triangles)
    if ((gt.positions[t[0]] + gt.positions[t[1]] + gt.positions[t[2]]).z() > 0) cap.triangles.push_back(t);
  GeometricErrorOptions options;
  options.reconstructionSamples = options.groundTruthSamples = 10000;
  options.tau = 0.01;
  options.iouResolution = 0;
  GeometricError plain = computeGeometricError(cap, gt, options);
  Rig rig;
  rig.cameras = {cameraAbove(D, 500)};
  options.observabilityRig = rig;
  GeometricError masked = computeGeometricError(cap, gt, options);
  EXPECT_NEAR(plain.recall, 0.5, 0.03);
  EXPECT_EQ(masked.recall, 1.0);
  EXPECT_LT(masked.completeness.max, 1e-9);
  EXPECT_EQ(masked.precision, plain.precision);  // reconstruction samples are never masked
  EXPECT_TRUE(masked.observabilityMask);
  EXPECT_NEAR(double(masked.groundTruthSamplesObserved) / double(masked.groundTruthSamples), (1 - r / D) / 2, 0.02);

  // A rig that sees nothing is bad input.
  Rig blind;
  blind.cameras = {cameraAbove(D, 500)};  // turned to look away from the sphere
  blind.cameras[0].R = lookAtRotation({0, 0, D}, {0, 0, 10}, Eigen::Vector3d::UnitY());
  blind.cameras[0].t = -blind.cameras[0].R * Eigen::Vector3d(0, 0, D);
  options.observabilityRig = blind;
  EXPECT_THROW(computeGeometricError(cap, gt, options), InputError);
}

TEST(ReadRigFile, ReadsAFileOrACaptureFolder) {
  test::TempDir dir;
  DomeRigSpec spec;
  spec.directions = bonnDomeDirections(2);
  Rig rig = buildDomeRig(spec);
  writeRig(dir.path(), rig);
  EXPECT_EQ(readRigFile(dir.path()).cameras.size(), rig.cameras.size());
  EXPECT_EQ(readRigFile(dir / "rig.json").cameras.size(), rig.cameras.size());
  writeFileAtomically(dir / "bad.json", "{ not json");
  EXPECT_THROW(readRigFile(dir / "bad.json"), InputError);
}

}  // namespace
}  // namespace dome::eval
