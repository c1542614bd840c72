// Accuracy of the whole pipeline (flash images -> silhouettes -> carving ->
// refined marching cubes) on synthetic captures of analytic shapes.
#include "dome/datasets/mesh_check.h"
#include "dome/datasets/random.h"
#include "dome/recon/carve.h"
#include "dome/recon/marching_cubes.h"
#include "recon/synthetic.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

namespace dome::recon {
namespace {

struct HullRun {
  Silhouettes silhouettes;
  SilhouetteViews views;
  Occupancy occupancy;
  TriangleMesh mesh;
};

HullRun runHull(const std::filesystem::path& folder, int resolution, std::optional<double> threshold = {}) {
  HullRun run;
  Capture capture = readCapture(folder);
  SilhouetteSourceOptions options;
  options.silhouette.threshold = threshold;
  run.silhouettes = silhouettesFromCapture(capture, options);
  run.views = SilhouetteViews(run.silhouettes.cameras, run.silhouettes.masks);
  VoxelGrid grid = gridForBox(hullBounds(run.views), resolution);
  run.occupancy = carveHierarchical(run.views, grid);
  run.mesh = marchingCubes(run.occupancy, &run.views);
  return run;
}

// Points uniformly on a mesh's surface.
std::vector<Eigen::Vector3d> sampleSurface(const TriangleMesh& m, int count, uint64_t seed,
                                           std::vector<Eigen::Vector3d>* normals = nullptr) {
  std::vector<double> cdf;
  double total = 0;
  for (const auto& t : m.triangles) {
    total += 0.5 * (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]).norm();
    cdf.push_back(total);
  }
  Rng rng(seed);
  std::vector<Eigen::Vector3d> points;
  for (int n = 0; n < count; ++n) {
    size_t f = std::lower_bound(cdf.begin(), cdf.end(), rng.uniformDouble() * total) - cdf.begin();
    f = std::min(f, cdf.size() - 1);
    double a = rng.uniformDouble(), b = rng.uniformDouble();
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const auto& t = m.triangles[f];
    Eigen::Vector3d p0 = m.positions[t[0]].cast<double>(), p1 = m.positions[t[1]].cast<double>(),
                    p2 = m.positions[t[2]].cast<double>();
    points.push_back(p0 + a * (p1 - p0) + b * (p2 - p0));
    if (normals) normals->push_back((p1 - p0).cross(p2 - p0).normalized());
  }
  return points;
}

// Inside a closed, outward-oriented mesh: the first surface a ray meets faces away.
double fractionInside(const TriangleMesh& hull, const std::vector<Eigen::Vector3d>& points) {
  RayCaster caster(hull);
  const Eigen::Vector3f dir = Eigen::Vector3f(0.31f, -0.52f, 0.79f).normalized();
  size_t inside = 0;
  for (const auto& p : points) {
    RayHit hit = caster.intersect(p.cast<float>(), dir);
    inside += hit.valid() && hit.geometricNormal.dot(dir) > 0;
  }
  return double(inside) / points.size();
}

// Inside the visual hull by its definition: every view's point test.
double fractionInHull(const SilhouetteViews& views, const std::vector<Eigen::Vector3d>& points) {
  size_t inside = 0;
  for (const auto& p : points) {
    bool in = true;
    for (size_t v = 0; v < views.size() && in; ++v) in = views.inside(v, p);
    inside += in;
  }
  return double(inside) / points.size();
}

// Distance (px) from (u, v) to the nearest edge between an inside and an outside pixel.
double distanceToMaskBoundary(const Mask& m, double u, double v) {
  auto value = [&](int x, int y) { return x >= 0 && y >= 0 && x < m.width && y < m.height && m.at(x, y); };
  double best = 1e9;
  int cx = int(std::floor(u + 0.5)), cy = int(std::floor(v + 0.5));
  for (int y = cy - 2; y <= cy + 2; ++y)
    for (int x = cx - 2; x <= cx + 2; ++x) {
      if (value(x, y) != value(x + 1, y)) {  // vertical edge at x + 0.5
        double dy = std::max({0.0, (y - 0.5) - v, v - (y + 0.5)});
        best = std::min(best, std::hypot(u - (x + 0.5), dy));
      }
      if (value(x, y) != value(x, y + 1)) {  // horizontal edge at y + 0.5
        double dx = std::max({0.0, (x - 0.5) - u, u - (x + 0.5)});
        best = std::min(best, std::hypot(dx, v - (y + 0.5)));
      }
    }
  return best;
}

TEST(Accuracy, SphereIsContainedAndTight) {
  test::TempDir dir;
  const Eigen::Vector3d centre(0, 0, 0.12);
  const double radius = 0.1;
  TriangleMesh sphere = makeIcosphere(radius, 5, centre);
  Rig rig = test::smallDomeRig(10, 256, 192, 600, 1.0, 0.12);
  test::writeFlashCapture(dir.path(), rig, sphere, 1);
  HullRun run = runHull(dir.path(), 48);
  MeshReport report = checkMesh(run.mesh);
  ASSERT_TRUE(report.watertight()) << report.summary();
  EXPECT_EQ(report.genus, 0);

  // Points of the true (analytic) sphere inside the hull.
  Rng rng(17);
  std::vector<Eigen::Vector3d> points;
  for (int n = 0; n < 20000; ++n) {
    Eigen::Vector3d d(rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5);
    if (d.norm() < 1e-3 || d.norm() > 0.5) { --n; continue; }
    points.push_back(centre + radius * d.normalized());
  }
  const double h = run.occupancy.grid.voxelSize;
  double inHull = fractionInHull(run.views, points);
  double inMesh = fractionInside(run.mesh, points);
  std::printf("sphere: true-sphere points inside the visual hull %.4f, inside its mesh %.4f\n", inHull, inMesh);
  EXPECT_GE(inHull, 0.995);
  EXPECT_GE(inMesh, 0.995);

  // Hull to sphere, over the part some camera sees (front-facing to it).
  double sum = 0;
  size_t seen = 0;
  for (const auto& pf : run.mesh.positions) {
    Eigen::Vector3d p = pf.cast<double>();
    Eigen::Vector3d n = (p - centre).normalized();
    Eigen::Vector3d onSphere = centre + radius * n;
    bool visible = false;
    for (const Camera& c : rig.cameras) visible |= n.dot(c.center() - onSphere) > 0;
    if (!visible) continue;
    sum += std::abs((p - centre).norm() - radius);
    ++seen;
  }
  double mean = sum / seen;
  std::printf("sphere: mean hull-to-sphere distance %.3g m over %zu seen vertices (voxel %.3g m)\n", mean, seen, h);
  EXPECT_GT(seen, run.mesh.positions.size() / 2);
  EXPECT_LE(mean, 0.5 * h);

  // Refined vertices lie on a silhouette's boundary in at least one view.
  MarchingCubesStats stats;
  TriangleMesh again = marchingCubes(run.occupancy, &run.views, {}, {}, &stats);
  size_t tested = 0, onBoundary = 0;
  for (size_t i = 0; i < stats.edgeVertices; ++i) {
    Eigen::Vector3d p = again.positions[i].cast<double>();
    if (p.z() < run.occupancy.grid.origin.z() + h) continue;  // on the box floor, cut by z = 0, not by a view
    double best = 1e9;
    for (size_t v = 0; v < run.views.size(); ++v) {
      double u, w;
      if (run.views.projection(v).pixel(p, u, w)) best = std::min(best, distanceToMaskBoundary(run.views.mask(v), u, w));
    }
    ++tested;
    onBoundary += best <= 0.5;
  }
  std::printf("sphere: %zu of %zu refined vertices within 0.5 px of a silhouette boundary\n", onBoundary, tested);
  EXPECT_GT(tested, 1000u);
  EXPECT_EQ(onBoundary, tested);
}

TriangleMesh rotated(TriangleMesh m, const Eigen::Matrix3d& R, const Eigen::Vector3d& about) {
  for (auto& p : m.positions) p = (R * (p.cast<double>() - about) + about).cast<float>();
  return m;
}

void expectContains(const TriangleMesh& object, const Rig& rig, int resolution, const char* name, int expectedGenus) {
  test::TempDir dir;
  test::writeFlashCapture(dir.path(), rig, object, 1);
  HullRun run = runHull(dir.path(), resolution);
  MeshReport report = checkMesh(run.mesh);
  ASSERT_TRUE(report.watertight()) << name << ": " << report.summary();
  std::vector<Eigen::Vector3d> normals;
  std::vector<Eigen::Vector3d> points;
  // Points on the floor z = 0 lie on the grid box's face, where the hull is
  // cut by the spec's "nothing below z = 0" rather than by a silhouette: leave them out.
  for (const auto& p : sampleSurface(object, 10000, 5, &normals))
    if (p.z() > 1e-6) points.push_back(p);
  double inHull = fractionInHull(run.views, points), inMesh = fractionInside(run.mesh, points);
  std::printf("%s: object surface inside the visual hull %.4f, inside its mesh %.4f; hull genus %d\n",
              name, inHull, inMesh, report.genus);
  EXPECT_GE(inHull, 0.995) << name;
  EXPECT_GE(inMesh, 0.995) << name;
  if (expectedGenus >= 0) {
    EXPECT_EQ(report.genus, expectedGenus) << name;
  }
  // A visual hull is never smaller than the object.
  EXPECT_GE(report.signedVolume, checkMesh(object).signedVolume) << name;
}

TEST(Accuracy, ConcaveObjectsAreContained) {
  Rig rig = test::smallDomeRig(7, 160, 120, 380, 1.0, 0.1);
  const Eigen::Vector3d c(0, 0, 0.1);
  // A torus standing on edge: its hole faces the low cameras at +-y.
  TriangleMesh torus = makeTorus(0.07, 0.025, 64, 24, c);
  Eigen::Matrix3d toEdge = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  expectContains(rotated(torus, toEdge, c), rig, 56, "torus on edge", -1);
  // A torus lying flat: the top cameras see through the hole, so the hull keeps it.
  expectContains(makeTorus(0.07, 0.025, 64, 24, Eigen::Vector3d(0, 0, 0.03)), rig, 56, "flat torus", 1);
  // An L of two boxes, with a concave inner corner no silhouette reveals fully,
  // and a sphere with a bite taken out of its top (the echinite's defect).
  TriangleMesh ell = mergeMeshes({makeBox({-0.08, -0.05, 0.0}, {0.08, 0.05, 0.05}), makeBox({-0.08, -0.05, 0.05}, {-0.02, 0.05, 0.15})});
  expectContains(ell, rig, 56, "L of boxes", -1);
}

}  // namespace
}  // namespace dome::recon
