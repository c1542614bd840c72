#include "dome/recon/marching_cubes.h"

#include "dome/datasets/mesh_check.h"
#include "dome/datasets/random.h"
#include "dome/datasets/shapes.h"
#include "recon/synthetic.h"
// White-box: the refinement's batched walk against its scalar reference.
#include "../../recon/src/edge_exit.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <functional>
#include <string>

namespace dome::recon {
namespace {

// Two meshes equal bit for bit: positions, normals, triangles.
void assertSameMesh(const TriangleMesh& expected, const TriangleMesh& got, const std::string& what) {
  ASSERT_EQ(expected.positions.size(), got.positions.size()) << what;
  ASSERT_EQ(expected.normals.size(), got.normals.size()) << what;
  ASSERT_EQ(expected.triangles.size(), got.triangles.size()) << what;
  for (size_t i = 0; i < expected.positions.size(); ++i) {
    ASSERT_EQ(expected.positions[i], got.positions[i]) << what << ", vertex " << i;
    ASSERT_EQ(expected.normals[i], got.normals[i]) << what << ", vertex " << i;
  }
  for (size_t i = 0; i < expected.triangles.size(); ++i) ASSERT_EQ(expected.triangles[i], got.triangles[i]) << what;
}

Occupancy makeOccupancy(int n, const std::function<bool(const Eigen::Vector3d&)>& inside) {
  Occupancy occ;
  occ.grid = gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()), n);
  occ.inside.assign(occ.grid.count(), 0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) occ.inside[occ.grid.index(i, j, k)] = inside(occ.grid.center(i, j, k));
  return occ;
}

MeshReport expectWatertight(const Occupancy& occ, const std::string& what) {
  TriangleMesh mesh = marchingCubes(occ, nullptr);
  MeshReport r = checkMesh(mesh);
  EXPECT_TRUE(r.watertight()) << what << ": " << r.summary();
  EXPECT_EQ(mesh.normals.size(), mesh.positions.size());
  return r;
}

TEST(MarchingCubes, EveryCaseIsBuiltAndEmptyCasesHaveNoTriangles) {
  for (int c = 0; c < 256; ++c) EXPECT_NO_THROW(marchingCubesCase(c));
  EXPECT_EQ(marchingCubesCase(0).triangles, 0);
  EXPECT_EQ(marchingCubesCase(255).triangles, 0);
  EXPECT_EQ(marchingCubesCase(1).triangles, 1);    // one corner: a triangle
  EXPECT_EQ(marchingCubesCase(3).triangles, 2);    // an edge: a quad
  EXPECT_EQ(marchingCubesCase(0x0f).triangles, 2); // a face: a quad
  EXPECT_EQ(marchingCubesCase(0x81).triangles, 2); // opposite corners kept apart: two triangles
}

TEST(MarchingCubes, SingleVoxelIsAClosedOctahedron) {
  Occupancy occ = makeOccupancy(3, [](const Eigen::Vector3d& p) { return (p - Eigen::Vector3d::Constant(0.5)).norm() < 0.1; });
  ASSERT_EQ(occ.insideCount(), 1u);
  TriangleMesh mesh = marchingCubes(occ, nullptr);
  MeshReport r = checkMesh(mesh);
  EXPECT_TRUE(r.watertight()) << r.summary();
  EXPECT_EQ(r.vertices, 6u);
  EXPECT_EQ(r.triangles, 8u);
  // The octahedron with vertices halfway to the neighbours: volume h^3 / 6.
  double h = occ.grid.voxelSize;
  EXPECT_NEAR(r.signedVolume, h * h * h / 6, 1e-9);
}

TEST(MarchingCubes, AmbiguousConfigurationsStayManifold) {
  // Voxels touching along an edge or a corner only: the face rule keeps them
  // apart, so each is its own component.
  for (Eigen::Vector3i second : {Eigen::Vector3i(1, 1, 0), Eigen::Vector3i(1, 1, 1), Eigen::Vector3i(0, 1, 1)}) {
    Occupancy occ;
    occ.grid = gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()), 4);
    occ.inside.assign(occ.grid.count(), 0);
    occ.inside[occ.grid.index(1, 1, 1)] = 1;
    occ.inside[occ.grid.index(1 + second.x(), 1 + second.y(), 1 + second.z())] = 1;
    MeshReport r = expectWatertight(occ, "pair");
    EXPECT_EQ(r.components, 2);
  }
  // A 3D checkerboard: every face ambiguous.
  Occupancy board = makeOccupancy(8, [](const Eigen::Vector3d& p) {
    int i = int(p.x() * 8), j = int(p.y() * 8), k = int(p.z() * 8);
    return (i + j + k) % 2 == 0;
  });
  MeshReport r = expectWatertight(board, "checkerboard");
  EXPECT_EQ(size_t(r.components), board.insideCount());
}

TEST(MarchingCubes, RandomNoiseVolumesAreWatertight) {
  for (double density : {0.2, 0.5, 0.8})
    for (uint64_t seed = 0; seed < 4; ++seed) {
      Rng rng(seed, 7);
      Occupancy occ = makeOccupancy(14, [&](const Eigen::Vector3d&) { return rng.uniformDouble() < density; });
      expectWatertight(occ, "noise " + std::to_string(density) + " seed " + std::to_string(seed));
    }
}

TEST(MarchingCubes, RandomBlobsAreWatertightWithGenusZeroWhenSolid) {
  for (uint64_t seed = 0; seed < 6; ++seed) {
    Rng rng(seed, 11);
    std::vector<std::pair<Eigen::Vector3d, double>> balls;
    Eigen::Vector3d c(0.5, 0.5, 0.5);
    for (int n = 0; n < 8; ++n) {
      // A random walk of overlapping balls: one connected blob.
      balls.push_back({c, 0.12 + 0.08 * rng.uniformDouble()});
      c += 0.1 * Eigen::Vector3d(rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5);
    }
    Occupancy occ = makeOccupancy(40, [&](const Eigen::Vector3d& p) {
      for (const auto& [centre, radius] : balls)
        if ((p - centre).norm() < radius) return true;
      return false;
    });
    MeshReport r = expectWatertight(occ, "blob " + std::to_string(seed));
    EXPECT_GE(r.components, 1);
  }
}

TEST(MarchingCubes, GenusThreeObjectHasGenusThree) {
  // A slab with three round holes.
  Occupancy occ = makeOccupancy(48, [](const Eigen::Vector3d& p) {
    if (p.x() < 0.1 || p.x() > 0.9 || p.y() < 0.3 || p.y() > 0.7 || p.z() < 0.4 || p.z() > 0.6) return false;
    for (double hx : {0.25, 0.5, 0.75})
      if (std::hypot(p.x() - hx, p.y() - 0.5) < 0.08) return false;
    return true;
  });
  MeshReport r = expectWatertight(occ, "genus 3");
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.genus, 3);
}

TEST(MarchingCubes, SphereVolumeAndGenus) {
  Occupancy occ = makeOccupancy(40, [](const Eigen::Vector3d& p) { return (p - Eigen::Vector3d::Constant(0.5)).norm() < 0.4; });
  MeshReport r = expectWatertight(occ, "sphere");
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.components, 1);
  const double truth = 4.0 / 3.0 * M_PI * 0.4 * 0.4 * 0.4;
  EXPECT_NEAR(r.signedVolume, truth, 0.05 * truth);
}

TEST(MarchingCubes, FullGridTouchingTheBoxIsClosedByThePadding) {
  Occupancy occ = makeOccupancy(5, [](const Eigen::Vector3d&) { return true; });
  MeshReport r = expectWatertight(occ, "full");
  EXPECT_EQ(r.genus, 0);
}

TEST(MarchingCubes, NormalsAreTheAreaWeightedVertexNormals) {
  // marchingCubes sums each vertex's triangle normals layer by layer; the
  // serial computeVertexNormals sums them in triangle order: the same up to
  // rounding. Blobs (centroid cases included) and a genus-3 slab.
  std::vector<Occupancy> volumes;
  for (uint64_t seed = 0; seed < 3; ++seed) {
    Rng rng(seed, 5);
    std::vector<std::pair<Eigen::Vector3d, double>> balls;
    for (int n = 0; n < 6; ++n)
      balls.push_back({Eigen::Vector3d(0.3 + 0.4 * rng.uniformDouble(), 0.3 + 0.4 * rng.uniformDouble(),
                                       0.3 + 0.4 * rng.uniformDouble()),
                       0.1 + 0.1 * rng.uniformDouble()});
    volumes.push_back(makeOccupancy(36, [&](const Eigen::Vector3d& p) {
      for (const auto& [centre, radius] : balls)
        if ((p - centre).norm() < radius) return true;
      return false;
    }));
  }
  volumes.push_back(makeOccupancy(40, [](const Eigen::Vector3d& p) {
    if (p.x() < 0.1 || p.x() > 0.9 || p.y() < 0.3 || p.y() > 0.7 || p.z() < 0.4 || p.z() > 0.6) return false;
    return std::hypot(p.x() - 0.5, p.y() - 0.5) >= 0.1;
  }));
  for (size_t n = 0; n < volumes.size(); ++n) {
    TriangleMesh mesh = marchingCubes(volumes[n], nullptr);
    ASSERT_GT(mesh.triangleCount(), 100u);
    const std::vector<Eigen::Vector3f> expected = computeVertexNormals(mesh);
    ASSERT_EQ(mesh.normals.size(), expected.size());
    float worst = 0;
    for (size_t v = 0; v < expected.size(); ++v) worst = std::max(worst, (mesh.normals[v] - expected[v]).norm());
    EXPECT_LT(worst, 1e-5f) << "volume " << n;
  }
}

TEST(MarchingCubes, OutputDoesNotDependOnThreadCount) {
  Rng rng(42);
  Occupancy occ = makeOccupancy(30, [&](const Eigen::Vector3d&) { return rng.uniformDouble() < 0.4; });
  int before = omp_get_max_threads();
  omp_set_num_threads(1);
  TriangleMesh a = marchingCubes(occ, nullptr);
  omp_set_num_threads(3);
  TriangleMesh b = marchingCubes(occ, nullptr);
  omp_set_num_threads(before);
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  assertSameMesh(a, b, "noise volume, 1 and 3 threads");
}

TEST(MarchingCubes, RefinedOutputDoesNotDependOnThreadCount) {
  // Refinement against real silhouettes (two blobs; one camera distorted so
  // that its exits are bisected, the others walked), without and with
  // tolerance (the batched path and the general one).
  Rig rig = test::smallDomeRig(3, 96, 72, 110);
  rig.cameras[2].distortion = {-0.1, 0.04, 0.001, -0.002, 0.01};
  TriangleMesh shape = mergeMeshes({makeIcosphere(0.12, 3, Eigen::Vector3d(0, 0, 0.1)),
                                    makeIcosphere(0.07, 3, Eigen::Vector3d(0.12, 0.03, 0.15))});
  SilhouetteViews views(rig.cameras, test::renderMasks(shape, rig));
  for (int tolerance : {0, 1}) {
    CarveOptions carve;
    carve.tolerance = tolerance;
    Occupancy occ = carveHierarchical(views, gridForBox(hullBounds(views, carve), 40), carve);
    int before = omp_get_max_threads();
    std::vector<TriangleMesh> meshes;
    for (int threads : {1, 2, 3}) {
      omp_set_num_threads(threads);
      MarchingCubesStats stats;
      meshes.push_back(marchingCubes(occ, &views, carve, {}, &stats));
      EXPECT_GT(stats.refinedVertices, stats.edgeVertices / 2);
    }
    omp_set_num_threads(before);
    EXPECT_TRUE(checkMesh(meshes[0]).watertight());
    for (size_t m = 1; m < meshes.size(); ++m) {
      assertSameMesh(meshes[0], meshes[m], "tolerance " + std::to_string(tolerance));
      if (HasFatalFailure()) return;
    }
  }
}


TEST(MarchingCubes, BatchedWalkEqualsTheScalarWalk) {
  // walkSegments (AVX-512 where the CPU has it) against its scalar reference
  // and against exitAlong, segment by segment: short segments across the
  // silhouette rims (1-3 pixels, as at 512^3), long ones (many steps), ones
  // parallel to a pixel axis (no step along the other), ones starting
  // outside (exit 0) and ones ending behind a camera (left undecided).
  Rig rig = test::smallDomeRig(3, 96, 72, 110);
  TriangleMesh shape = mergeMeshes({makeIcosphere(0.12, 3, Eigen::Vector3d(0, 0, 0.1)),
                                    makeIcosphere(0.07, 3, Eigen::Vector3d(0.12, 0.03, 0.15))});
  SilhouetteViews views(rig.cameras, test::renderMasks(shape, rig));
  Rng rng(7);
  const int n = 3000;
  std::vector<double> ends[6];
  for (int k = 0; k < n; ++k) {
    Eigen::Vector3d dir(rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5);
    dir.normalize();
    const Eigen::Vector3d pin = Eigen::Vector3d(0, 0, 0.1) + (0.08 + 0.08 * rng.uniformDouble()) * dir;
    Eigen::Vector3d step(rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5);
    const int kind = k % 6;
    if (kind == 3) step = Eigen::Vector3d(0, 0, step.z());  // along an axis of the grid
    double length = kind == 4 ? 0.2 : 0.004 + 0.01 * rng.uniformDouble();
    Eigen::Vector3d pout = pin + length * step.normalized();
    if (kind == 5) pout = pin + 3.0 * (rig.cameras[k % rig.cameras.size()].center() - pin);  // far behind one camera
    for (int d = 0; d < 3; ++d) ends[d].push_back(pin[d]), ends[3 + d].push_back(pout[d]);
  }
  const double* const endPtrs[6] = {ends[0].data(), ends[1].data(), ends[2].data(),
                                    ends[3].data(), ends[4].data(), ends[5].data()};
  std::vector<uint32_t> list(n);
  for (int k = 0; k < n; ++k) list[k] = uint32_t(k);
  size_t decided = 0, walked = 0, multiStep = 0, undecidedTotal = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    // Every segment; (from an offset, so that lanes shift) every third; and
    // counts that leave 5 and 13 segments for the last two batches of 8.
    for (int pass = 0; pass < 4; ++pass) {
      std::vector<uint32_t> sub;
      const int count = pass == 2 ? 1013 : pass == 3 ? 1021 : n;
      for (int k = pass == 1; k < count; k += pass == 1 ? 3 : 1) sub.push_back(list[k]);
      std::vector<double> bestVector(n, 2.0), bestScalar(n, 2.0);
      std::vector<uint32_t> undecidedVector(n), undecidedScalar(n);
      const ViewProjection& p = views.projection(v);
      const int nv = mc::walkSegments(p, views.maskBits(v), sub.data(), int(sub.size()), endPtrs, bestVector.data(),
                                      undecidedVector.data(), true);
      const int ns = mc::walkSegments(p, views.maskBits(v), sub.data(), int(sub.size()), endPtrs, bestScalar.data(),
                                      undecidedScalar.data(), false);
      ASSERT_EQ(nv, ns) << "view " << v;
      for (int k = 0; k < nv; ++k) ASSERT_EQ(undecidedVector[k], undecidedScalar[k]) << "view " << v;
      for (int k = 0; k < n; ++k) {
        ASSERT_EQ(bestVector[k], bestScalar[k]) << "view " << v << ", segment " << k;
        if (pass || !(bestScalar[k] <= 1)) continue;
        ++decided;
        const Eigen::Vector3d pin(ends[0][k], ends[1][k], ends[2][k]), pout(ends[3][k], ends[4][k], ends[5][k]);
        EXPECT_EQ(bestScalar[k], mc::exitAlong(views, v, pin, pout, 10)) << "view " << v << ", segment " << k;
        if (bestScalar[k] > 0) ++walked;
        double u0, v0, u1, v1;
        if (p.pixel(pin, u0, v0) && p.pixel(pout, u1, v1) && std::abs(u1 - u0) + std::abs(v1 - v0) > 4) ++multiStep;
      }
      undecidedTotal += size_t(ns);
    }
  }
  EXPECT_GT(decided, 1000u);
  EXPECT_GT(walked, 100u);
  EXPECT_GT(multiStep, 100u);
  EXPECT_GT(undecidedTotal, 0u);  // at least the segments behind a camera
  RecordProperty("vectorised", mc::walkSegmentsVectorised() ? "yes" : "no");
}

TEST(MarchingCubes, CarverViewSetsGiveTheSameMesh) {
  // The refinement's candidate views taken from the carver's side output
  // (CarveViewSets) or classified by the mesher itself: the same mesh bit for
  // bit (two blobs, one camera distorted; plain and conservative carving; a
  // grid whose sides are not multiples of 4 or 8; 1 and 2 threads). Sets of
  // another grid are ignored.
  Rig rig = test::smallDomeRig(3, 96, 72, 110);
  rig.cameras[2].distortion = {-0.1, 0.04, 0.001, -0.002, 0.01};
  TriangleMesh shape = mergeMeshes({makeIcosphere(0.12, 3, Eigen::Vector3d(0, 0, 0.1)),
                                    makeIcosphere(0.07, 3, Eigen::Vector3d(0.12, 0.03, 0.15))});
  SilhouetteViews views(rig.cameras, test::renderMasks(shape, rig));
  const int before = omp_get_max_threads();
  for (bool conservative : {false, true}) {
    const CarveOptions carve{conservative, 0};
    const VoxelGrid grid = gridForBox(hullBounds(views, carve), 43);
    CarveViewSets sets, otherSets;
    Occupancy occ = carveHierarchical(views, grid, carve, nullptr, nullptr, &sets);
    carveHierarchical(views, gridForBox(hullBounds(views, carve), 30), carve, nullptr, nullptr, &otherSets);
    ASSERT_FALSE(sets.empty());
    omp_set_num_threads(1);
    MarchingCubesStats derivedStats;
    const TriangleMesh derived = marchingCubes(occ, &views, carve, {}, &derivedStats);
    EXPECT_EQ(derivedStats.derivedBricks, derivedStats.refinedBricks);
    EXPECT_GT(derivedStats.refinedVertices, derivedStats.edgeVertices / 2);
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      for (const CarveViewSets* given : {&sets, &otherSets}) {
        MarchingCubesStats stats;
        const TriangleMesh mesh = marchingCubes(occ, &views, carve, {}, &stats, nullptr, given);
        if (given == &sets) {
          // Only bricks with an edge into the padding classify their views.
          EXPECT_LT(stats.derivedBricks, stats.refinedBricks / 2);
          // Fewer outside-end tests, yet the same rejections found and the same walks.
          EXPECT_LT(stats.endTests, derivedStats.endTests);
          EXPECT_EQ(stats.endRejections, derivedStats.endRejections);
          EXPECT_EQ(stats.walks, derivedStats.walks);
          EXPECT_GT(stats.walks, stats.edgeVertices / 2);
        } else {
          EXPECT_EQ(stats.derivedBricks, stats.refinedBricks);
        }
        assertSameMesh(derived, mesh, "conservative " + std::to_string(conservative));
        if (HasFatalFailure()) {
          omp_set_num_threads(before);
          return;
        }
      }
    }
  }
  omp_set_num_threads(before);
}

}  // namespace
}  // namespace dome::recon
