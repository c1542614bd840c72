#include "dome/recon/carve.h"

#include "dome/datasets/random.h"
#include "recon/synthetic.h"

#include <gtest/gtest.h>

namespace dome::recon {
namespace {

struct Scene {
  Rig rig;
  std::vector<Mask> masks;
  SilhouetteViews views;
};

Scene sphereScene(int rings, double radius, bool distort = false) {
  Scene s;
  s.rig = test::smallDomeRig(rings, 96, 72, 110);
  if (distort)
    for (Camera& c : s.rig.cameras) c.distortion = {-0.12, 0.05, 0.002, -0.001, 0.01};
  s.masks = test::renderMasks(makeIcosphere(radius, 4, Eigen::Vector3d(0, 0, 0.1)), s.rig);
  s.views = SilhouetteViews(s.rig.cameras, s.masks);
  return s;
}

TEST(Projection, MatchesDatasetsCameraModel) {
  Rig rig = test::smallDomeRig(3, 64, 48, 70);
  rig.cameras[4].distortion = {-0.2, 0.07, 0.003, 0.002, -0.01};
  rig.cameras[4].K(0, 1) = 0.5;  // skew
  Rng rng(5);
  for (const Camera& camera : rig.cameras) {
    ViewProjection p(camera);
    for (int n = 0; n < 200; ++n) {
      Eigen::Vector3d X(rng.uniformDouble() - 0.5, rng.uniformDouble() - 0.5, rng.uniformDouble() * 0.6);
      auto expected = projectToPixel(camera, X);
      double u, v;
      ASSERT_EQ(p.pixel(X, u, v), expected.has_value());
      if (expected) {
        EXPECT_NEAR(u, expected->x(), 1e-9);
        EXPECT_NEAR(v, expected->y(), 1e-9);
      }
    }
  }
}

TEST(Projection, BoxRectContainsEveryPointOfTheBox) {
  Rig rig = test::smallDomeRig(4, 64, 48, 70);
  for (Camera& c : rig.cameras) c.distortion = {-0.25, 0.1, 0.004, -0.003, 0.02};
  Rng rng(9);
  for (const Camera& camera : rig.cameras) {
    ViewProjection p(camera);
    for (int n = 0; n < 30; ++n) {
      Eigen::Vector3d lo(rng.uniformDouble() * 0.4 - 0.2, rng.uniformDouble() * 0.4 - 0.2, rng.uniformDouble() * 0.3);
      Eigen::AlignedBox3d box(lo, lo + Eigen::Vector3d::Constant(0.01 + 0.1 * rng.uniformDouble()));
      PixelRect r;
      bool behind;
      ASSERT_TRUE(p.boxRect(box, kBoxMarginPx, r, behind));
      for (int m = 0; m < 200; ++m) {
        Eigen::Vector3d X = box.min() + (box.max() - box.min()).cwiseProduct(
                                            Eigen::Vector3d(rng.uniformDouble(), rng.uniformDouble(), rng.uniformDouble()));
        int ix, iy;
        ASSERT_TRUE(p.pixelIndex(X, ix, iy));
        EXPECT_TRUE(ix >= r.x0 && ix <= r.x1 && iy >= r.y0 && iy <= r.y1);
      }
    }
  }
}

TEST(Projection, BoundRectContainsEveryPointOfTheBox) {
  Rig rig = test::smallDomeRig(4, 64, 48, 70);
  for (size_t c = 0; c < rig.cameras.size(); c += 2) rig.cameras[c].distortion = {-0.25, 0.1, 0.004, -0.003, 0.02};
  Rng rng(11);
  for (const Camera& camera : rig.cameras) {
    ViewProjection p(camera);
    for (int n = 0; n < 30; ++n) {
      Eigen::Vector3d lo(rng.uniformDouble() * 0.4 - 0.2, rng.uniformDouble() * 0.4 - 0.2, rng.uniformDouble() * 0.3);
      Eigen::AlignedBox3d box(lo, lo + Eigen::Vector3d(0.001 + 0.1 * rng.uniformDouble(), 0.001 + 0.1 * rng.uniformDouble(),
                                                       0.001 + 0.1 * rng.uniformDouble()));
      PixelRect r, corners;
      bool behind, behindCorners;
      ASSERT_TRUE(p.boundRect(box, kBoxMarginPx, r, behind));
      ASSERT_TRUE(p.boxRect(box, kBoxMarginPx, corners, behindCorners));
      // Looser than the corners' rectangle, but not by much.
      EXPECT_TRUE(r.x0 <= corners.x0 && r.y0 <= corners.y0 && r.x1 >= corners.x1 && r.y1 >= corners.y1);
      EXPECT_LT((r.x1 - r.x0) - (corners.x1 - corners.x0), 0.3 * (corners.x1 - corners.x0) + 3);
      for (int m = 0; m < 200; ++m) {
        Eigen::Vector3d X = box.min() + (box.max() - box.min()).cwiseProduct(
                                            Eigen::Vector3d(rng.uniformDouble(), rng.uniformDouble(), rng.uniformDouble()));
        if (m < 8) X = Eigen::Vector3d(m & 1 ? box.max().x() : box.min().x(), m & 2 ? box.max().y() : box.min().y(),
                                       m & 4 ? box.max().z() : box.min().z());
        int ix, iy;
        ASSERT_TRUE(p.pixelIndex(X, ix, iy));
        EXPECT_TRUE(ix >= r.x0 && ix <= r.x1 && iy >= r.y0 && iy <= r.y1);
      }
    }
  }
}

TEST(SilhouetteViews, PyramidAnswersEqualBruteForce) {
  // Random blobs of inside pixels on frames of odd sizes; every rectangle's
  // coverage from the pyramid against counting its pixels.
  Rng rng(21);
  for (int trial = 0; trial < 6; ++trial) {
    const int w = 37 + int(rng.uniformInt(200)), h = 29 + int(rng.uniformInt(150));
    Rig rig = test::smallDomeRig(1, w, h, 60);
    Mask m(w, h);
    for (int b = 0; b < 5; ++b) {
      double cx = rng.uniformDouble() * w, cy = rng.uniformDouble() * h, r = 3 + rng.uniformDouble() * 0.3 * w;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          if ((x - cx) * (x - cx) + (y - cy) * (y - cy) < r * r) m.at(x, y) = 1;
    }
    for (int n = 0; n < 50; ++n) m.pixels[rng.uniformInt(uint32_t(m.pixels.size()))] ^= 1;
    if (trial == 5) m = Mask(w, h, 1);  // full: every level all inside
    std::vector<Camera> cameras{rig.cameras[0]};
    cameras[0].width = w, cameras[0].height = h;
    SilhouetteViews views(cameras, {m});
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) ASSERT_EQ(views.maskBit(0, x, y), m.at(x, y) != 0) << x << " " << y;
    EXPECT_FALSE(views.maskBit(0, -1, 0));
    EXPECT_FALSE(views.maskBit(0, w, h - 1));
    for (int q = 0; q < 3000; ++q) {
      PixelRect r;
      r.x0 = int(rng.uniformInt(uint32_t(w + 40))) - 20, r.y0 = int(rng.uniformInt(uint32_t(h + 40))) - 20;
      int size = q % 3 == 0 ? 1 + int(rng.uniformInt(4)) : 1 + int(rng.uniformInt(uint32_t(std::max(w, h))));
      r.x1 = r.x0 + int(rng.uniformInt(uint32_t(size))), r.y1 = r.y0 + int(rng.uniformInt(uint32_t(size)));
      size_t in = 0, area = 0;
      bool inFrame = r.x0 >= 0 && r.y0 >= 0 && r.x1 < w && r.y1 < h;
      for (int y = std::max(r.y0, 0); y <= std::min(r.y1, h - 1); ++y)
        for (int x = std::max(r.x0, 0); x <= std::min(r.x1, w - 1); ++x) in += m.at(x, y), ++area;
      Coverage truth = in == 0 ? Coverage::Outside : inFrame && in == area ? Coverage::Inside : Coverage::Mixed;
      ASSERT_EQ(views.rectCoverage(0, r, true), truth) << r.x0 << " " << r.y0 << " " << r.x1 << " " << r.y1;
      Coverage quick = views.rectCoverage(0, r);
      ASSERT_TRUE(quick == truth || quick == Coverage::Mixed);
      ASSERT_EQ(views.anyInside(0, r), in > 0);
    }
  }
}

TEST(SilhouetteViews, InsideBatchEqualsInsideAlsoAtPixelEdges) {
  // Every lane of insideBatch (and insideBlock) against inside(): random points (some behind
  // the camera, some off the frame) and points whose centre projects within
  // 1e-13 to 1e-8 px of a pixel edge (where an estimate of the quotient could
  // round to the neighbouring pixel), on random masks, for random lane sets.
  Rig rig = test::smallDomeRig(3, 64, 48, 70);
  rig.cameras[2].distortion = {-0.2, 0.07, 0.003, 0.002, -0.01};
  Rng rng(31);
  std::vector<Mask> masks;
  for (const Camera& c : rig.cameras) {
    Mask m(c.width, c.height);
    for (uint8_t& p : m.pixels) p = rng.uniformInt(2);
    masks.push_back(m);
  }
  SilhouetteViews views(rig.cameras, masks);
  const double offsets[] = {0.0, 1e-13, -1e-13, 1e-11, -1e-11, 1e-8, -1e-8};
  size_t edgePoints = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    const Camera& camera = views.camera(v);
    for (int trial = 0; trial < 40; ++trial) {
      double X[64], Y[64], Z[64];
      for (int n = 0; n < 64; ++n) {
        Eigen::Vector3d p;
        if (n % 4 == 0) {
          p = Eigen::Vector3d(rng.uniformDouble() * 4 - 2, rng.uniformDouble() * 4 - 2, rng.uniformDouble() * 2 - 0.5);
        } else {
          // A pixel edge (or corner) in u, v or both, nudged by a tiny offset.
          double u = int(rng.uniformInt(uint32_t(camera.width + 4))) - 2.5 + rng.uniformDouble();
          double w = int(rng.uniformInt(uint32_t(camera.height + 4))) - 2.5 + rng.uniformDouble();
          if (n % 4 != 2) u = std::floor(u) + 0.5 + offsets[rng.uniformInt(7)];
          if (n % 4 != 1) w = std::floor(w) + 0.5 + offsets[rng.uniformInt(7)];
          const Ray ray = worldRayFromPixel(camera, Eigen::Vector2d(u, w));
          p = ray.origin + (0.3 + 1.5 * rng.uniformDouble()) * ray.direction;
          ++edgePoints;
        }
        X[n] = p.x(), Y[n] = p.y(), Z[n] = p.z();
      }
      uint64_t lanes = trial % 3 == 0 ? ~uint64_t(0) : rng.uniformInt(~0u) | uint64_t(rng.uniformInt(~0u)) << 32;
      if (trial % 5 == 1) lanes &= 0xff00ff;  // whole vectors not asked for
      uint64_t expected = 0;
      for (int n = 0; n < 64; ++n)
        if ((lanes >> n) & 1) expected |= uint64_t(views.inside(v, Eigen::Vector3d(X[n], Y[n], Z[n]))) << n;
      ASSERT_EQ(views.insideBatch(v, X, Y, Z, lanes), expected) << "view " << v << " trial " << trial;
    }
  }
  EXPECT_GT(edgePoints, 10000u);

  // insideBlock: a 4 x 4 x 4 lattice whose diagonal points (i = j = k) are
  // such edge points, against inside() point by point.
  for (size_t v = 0; v < views.size(); ++v) {
    const Camera& camera = views.camera(v);
    for (int trial = 0; trial < 40; ++trial) {
      double xs[4], ys[4], zs[4];
      for (int a = 0; a < 4; ++a) {
        const double u = int(rng.uniformInt(uint32_t(camera.width))) + 0.5 + offsets[rng.uniformInt(7)];
        const double w = int(rng.uniformInt(uint32_t(camera.height))) + 0.5 + offsets[rng.uniformInt(7)];
        const Ray ray = worldRayFromPixel(camera, Eigen::Vector2d(u, w));
        const Eigen::Vector3d p = ray.origin + (0.3 + 1.5 * rng.uniformDouble()) * ray.direction;
        xs[a] = p.x(), ys[a] = p.y(), zs[a] = p.z();
      }
      const uint64_t lanes = trial % 2 ? ~uint64_t(0) : rng.uniformInt(~0u) | uint64_t(rng.uniformInt(~0u)) << 32;
      uint64_t expected = 0;
      for (int n = 0; n < 64; ++n)
        if ((lanes >> n) & 1)
          expected |= uint64_t(views.inside(v, Eigen::Vector3d(xs[n & 3], ys[(n >> 2) & 3], zs[n >> 4]))) << n;
      ASSERT_EQ(views.insideBlock(v, xs, ys, zs, lanes), expected) << "view " << v << " trial " << trial;
    }
  }
}

TEST(SilhouetteViews, ClassifyCentersBatchEqualsClassifyCenters) {
  // Boxes of every size, some behind a camera or straddling its plane, on
  // plain and distorted views; the batch (its own rectangles, 8 per vector
  // where the CPU has AVX-512) must answer as classifyCenters box by box.
  Scene s = sphereScene(3, 0.15);
  s.rig.cameras[1].distortion = {-0.12, 0.05, 0.002, -0.001, 0.01};
  s.views = SilhouetteViews(s.rig.cameras, s.masks);
  Rng rng(41);
  const size_t boxes = 203;
  std::vector<double> c[3], h[3];
  for (int a = 0; a < 3; ++a) c[a].resize(boxes), h[a].resize(boxes);
  for (size_t i = 0; i < boxes; ++i)
    for (int a = 0; a < 3; ++a) {
      const double scale = i % 7 == 0 ? 3.0 : 0.3;  // some reach past the cameras
      c[a][i] = (rng.uniformDouble() - 0.5) * scale + (a == 2 ? 0.1 : 0.0);
      h[a][i] = 0.0005 + (i % 7 == 0 ? 0.5 : 0.05) * rng.uniformDouble() * rng.uniformDouble();
    }
  const double* cp[3] = {c[0].data(), c[1].data(), c[2].data()};
  const double* hp[3] = {h[0].data(), h[1].data(), h[2].data()};
  size_t seen[3] = {0, 0, 0}, behindBoxes = 0, straddling = 0;
  for (size_t v = 0; v < s.views.size(); ++v)
    for (size_t count : {size_t(1), size_t(13), size_t(64), size_t(150)}) {
      std::vector<uint16_t> idx(count);
      for (uint16_t& i : idx) i = uint16_t(rng.uniformInt(uint32_t(boxes)));
      std::vector<Coverage> got(count);
      s.views.classifyCentersBatch(v, cp, hp, idx.data(), count, got.data());
      for (size_t n = 0; n < count; ++n) {
        const double cc[3] = {c[0][idx[n]], c[1][idx[n]], c[2][idx[n]]};
        const double hh[3] = {h[0][idx[n]], h[1][idx[n]], h[2][idx[n]]};
        const Coverage expected = s.views.classifyCenters(v, cc, hh);
        ASSERT_EQ(got[n], expected) << "view " << v << " box " << idx[n];
        ++seen[int(expected)];
        PixelRect r;
        bool behind;
        if (!s.views.projection(v).boundRect(cc, hh, kBoxMarginPx, r, behind)) ++(behind ? behindBoxes : straddling);
      }
    }
  EXPECT_GT(seen[int(Coverage::Outside)], 100u);
  EXPECT_GT(seen[int(Coverage::Inside)], 100u);
  EXPECT_GT(seen[int(Coverage::Mixed)], 100u);
  EXPECT_GT(behindBoxes, 10u);
  EXPECT_GT(straddling, 10u);
}

TEST(Projection, PointsBehindTheCameraAreOutside) {
  Rig rig = test::smallDomeRig(1, 32, 32, 30);
  std::vector<Mask> masks{Mask(32, 32, 1)};
  SilhouetteViews views(rig.cameras, masks);
  const Camera& c = rig.cameras[0];
  // On the optical axis, behind the camera: it projects to the principal point when mirrored.
  Eigen::Vector3d behind = c.center() - 0.5 * c.viewDirection();
  EXPECT_FALSE(views.inside(0, behind));
  EXPECT_TRUE(views.inside(0, c.center() + 0.5 * c.viewDirection()));
}

TEST(Carve, HierarchicalEqualsPerVoxel) {
  Scene s = sphereScene(5, 0.15);
  VoxelGrid grid = gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, 0), Eigen::Vector3d(0.2, 0.2, 0.3)), 72);
  Occupancy ref = carvePerVoxel(s.views, grid);
  CarveStats stats;
  Occupancy fast = carveHierarchical(s.views, grid, {}, nullptr, &stats);
  EXPECT_EQ(test::differingVoxels(ref, fast), 0u);
  EXPECT_GT(ref.insideCount(), 1000u);
  EXPECT_LT(ref.insideCount(), grid.count() / 2);
  // It did skip work: far fewer single-voxel tests than voxels times views.
  EXPECT_LT(stats.voxelViewTests, grid.count() * s.views.size() / 10);
}

TEST(Carve, HierarchicalEqualsPerVoxelWithDistortionConservativeAndTolerance) {
  Scene s = sphereScene(4, 0.12, true);
  // Noisy masks: flip some pixels so that tolerance matters.
  Rng rng(3);
  for (Mask& m : s.masks)
    for (int n = 0; n < 40; ++n) m.pixels[rng.uniformInt(uint32_t(m.pixels.size()))] ^= 1;
  s.views = SilhouetteViews(s.rig.cameras, s.masks);
  VoxelGrid grid = gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, 0), Eigen::Vector3d(0.2, 0.2, 0.3)), 48);
  for (bool conservative : {false, true})
    for (int tolerance : {0, 1, 3}) {
      CarveOptions o{conservative, tolerance};
      Occupancy ref = carvePerVoxel(s.views, grid, o);
      Occupancy fast = carveHierarchical(s.views, grid, o);
      EXPECT_EQ(test::differingVoxels(ref, fast), 0u) << "conservative " << conservative << " tolerance " << tolerance;
      EXPECT_GT(ref.insideCount(), 0u);
    }
}

TEST(Carve, ViewSetsHoldEveryViewThatRejectsAVoxelCentre) {
  // Brute force over every voxel and view: a view rejecting the centre is in
  // the set of the voxel's 4^3 cell; a cell marked kNone has only centres
  // every view accepts. Odd grid sizes (cells and octree nodes clipped at the
  // far faces), with distortion, and in conservative mode (the sets are about
  // the point test, which the mesher's refinement uses).
  for (bool distort : {false, true}) {
    Scene s = sphereScene(4, 0.12, distort);
    VoxelGrid grid =
        gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.19, -0.17, 0), Eigen::Vector3d(0.2, 0.16, 0.27)), 45);
    ASSERT_NE(grid.dims.y() % 4, 0);
    for (bool conservative : {false, true}) {
      const CarveOptions o{conservative, 0};
      CarveViewSets sets;
      Occupancy occ = carveHierarchical(s.views, grid, o, nullptr, nullptr, &sets);
      EXPECT_EQ(test::differingVoxels(occ, carveHierarchical(s.views, grid, o)), 0u);
      ASSERT_FALSE(sets.empty());
      ASSERT_EQ(sets.cells, Eigen::Vector3i((grid.dims.array() + 3) / 4));
      size_t rejections = 0;
      for (int k = 0; k < grid.dims.z(); ++k)
        for (int j = 0; j < grid.dims.y(); ++j)
          for (int i = 0; i < grid.dims.x(); ++i) {
            const uint32_t id = sets.setOfVoxel(i, j, k);
            const Eigen::Vector3d c = grid.center(i, j, k);
            for (size_t v = 0; v < s.views.size(); ++v) {
              if (s.views.inside(v, c)) continue;
              ++rejections;
              ASSERT_NE(id, CarveViewSets::kNone) << "voxel " << i << " " << j << " " << k << ", view " << v;
              ASSERT_TRUE((sets.set(id)[v >> 6] >> (v & 63)) & 1)
                  << "voxel " << i << " " << j << " " << k << ", view " << v << ", distort " << distort
                  << ", conservative " << conservative;
            }
          }
      // Cells holding inside and outside voxels (the surface, where the
      // mesher looks) do not hold every view: those whose rim crosses the
      // 4^3 leaf (measured: ~55% here, coarse 96 x 72 views; ~20% of the
      // benchmark's 151 views at 512^3).
      size_t surfaceCells = 0, inSets = 0;
      for (int ck = 0; ck < sets.cells.z(); ++ck)
        for (int cj = 0; cj < sets.cells.y(); ++cj)
          for (int ci = 0; ci < sets.cells.x(); ++ci) {
            int in = 0, out = 0;
            for (int k = 4 * ck; k < std::min(4 * ck + 4, grid.dims.z()); ++k)
              for (int j = 4 * cj; j < std::min(4 * cj + 4, grid.dims.y()); ++j)
                for (int i = 4 * ci; i < std::min(4 * ci + 4, grid.dims.x()); ++i) (occ.at(i, j, k) ? in : out)++;
            if (!in || !out) continue;
            ++surfaceCells;
            const uint64_t* set = sets.set(sets.setOfVoxel(4 * ci, 4 * cj, 4 * ck));
            for (size_t v = 0; v < s.views.size(); ++v) inSets += (set[v >> 6] >> (v & 63)) & 1;
          }
      EXPECT_GT(surfaceCells, 50u);
      EXPECT_LT(inSets, surfaceCells * s.views.size() * 3 / 4);
      EXPECT_GT(rejections, 0u);
    }
  }
  // With tolerance the carver gives no sets (the mesher then classifies).
  Scene s = sphereScene(3, 0.12);
  CarveViewSets sets;
  carveHierarchical(s.views, gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, 0), Eigen::Vector3d(0.2, 0.2, 0.3)), 24),
                    {false, 1}, nullptr, nullptr, &sets);
  EXPECT_TRUE(sets.empty());
}

TEST(Carve, ConservativeAndToleranceOnlyAddVoxels) {
  Scene s = sphereScene(4, 0.12);
  VoxelGrid grid = gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, 0), Eigen::Vector3d(0.2, 0.2, 0.3)), 40);
  Occupancy plain = carveHierarchical(s.views, grid);
  Occupancy cons = carveHierarchical(s.views, grid, {true, 0});
  Occupancy tol = carveHierarchical(s.views, grid, {false, 2});
  size_t extraCons = 0, extraTol = 0;
  for (size_t i = 0; i < plain.inside.size(); ++i) {
    if (plain.inside[i]) {
      EXPECT_TRUE(cons.inside[i]);
      EXPECT_TRUE(tol.inside[i]);
    }
    extraCons += cons.inside[i] && !plain.inside[i];
    extraTol += tol.inside[i] && !plain.inside[i];
  }
  EXPECT_GT(extraCons, 0u);
  EXPECT_GT(extraTol, 0u);
}

TEST(Carve, SphereVoxelsAgreeWithTheTrueSphere) {
  // Every voxel whose centre is inside the true sphere is kept (silhouettes of
  // a convex object contain its projection), and a voxel whose centre is
  // well outside the sphere's cone from the top is carved.
  Scene s = sphereScene(5, 0.12);
  VoxelGrid grid = gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, 0), Eigen::Vector3d(0.2, 0.2, 0.3)), 40);
  Occupancy occ = carveHierarchical(s.views, grid);
  const Eigen::Vector3d centre(0, 0, 0.1);
  size_t missed = 0, insideSphere = 0;
  for (int k = 0; k < grid.dims.z(); ++k)
    for (int j = 0; j < grid.dims.y(); ++j)
      for (int i = 0; i < grid.dims.x(); ++i) {
        double d = (grid.center(i, j, k) - centre).norm();
        if (d < 0.12 - 2 * grid.voxelSize) insideSphere++, missed += !occ.at(i, j, k);
        if (d > 0.2) {
          EXPECT_FALSE(occ.at(i, j, k));
        }
      }
  EXPECT_GT(insideSphere, 0u);
  EXPECT_EQ(missed, 0u);
}

TEST(Carve, HullBoundsContainTheHullAndAreTight) {
  Scene s = sphereScene(5, 0.12);
  Eigen::AlignedBox3d box = hullBounds(s.views);
  EXPECT_TRUE(box.contains(Eigen::Vector3d(0, 0, 0.1)));
  EXPECT_LE(box.min().z(), 0.0 + 1e-12 + 0.05);
  EXPECT_GE(box.min().z(), 0.0);
  // The sphere's box, with the slack of cone intersections seen from above.
  EXPECT_LE(box.max().x(), 0.25);
  EXPECT_GE(box.max().x(), 0.12);
  VoxelGrid grid = gridForBox(box, 40);
  Occupancy occ = carveHierarchical(s.views, grid);
  VoxelGrid wide = gridForBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.6, -0.6, 0), Eigen::Vector3d(0.6, 0.6, 0.8)), 60);
  Occupancy wideOcc = carveHierarchical(s.views, wide);
  for (int k = 0; k < wide.dims.z(); ++k)
    for (int j = 0; j < wide.dims.y(); ++j)
      for (int i = 0; i < wide.dims.x(); ++i)
        if (wideOcc.at(i, j, k)) {
          EXPECT_TRUE(box.contains(wide.center(i, j, k)));
        }
  EXPECT_GT(occ.insideCount(), 0u);
}

}  // namespace
}  // namespace dome::recon
