#include "dome/datasets/mesh_check.h"

#include <gtest/gtest.h>

#include "dome/datasets/mesh.h"
#include "dome/datasets/shapes.h"

using namespace dome;

TEST(MeshCheck, ClosedShapesAndTheirGenus) {
  MeshReport sphere = checkMesh(makeIcosphere(1.0, 3));
  EXPECT_TRUE(sphere.watertight()) << sphere.summary();
  EXPECT_EQ(sphere.genus, 0);
  EXPECT_NEAR(sphere.signedVolume, 4.0 / 3.0 * M_PI, 0.05);

  MeshReport torus = checkMesh(makeTorus(1.0, 0.3, 48, 24));
  EXPECT_TRUE(torus.watertight()) << torus.summary();
  EXPECT_EQ(torus.genus, 1);
  // The polygonal torus is inscribed in the smooth one: 48 x 24 segments lose about 1.4% of the volume.
  EXPECT_NEAR(torus.signedVolume, 2 * M_PI * M_PI * 1.0 * 0.09, 0.02 * 2 * M_PI * M_PI * 0.09);
  EXPECT_LT(torus.signedVolume, 2 * M_PI * M_PI * 1.0 * 0.09);

  MeshReport box = checkMesh(makeBox({0, 0, 0}, {1, 2, 3}));
  EXPECT_TRUE(box.watertight()) << box.summary();
  EXPECT_NEAR(box.signedVolume, 6.0, 1e-6);
  EXPECT_NEAR(box.area, 22.0, 1e-6);
}

TEST(MeshCheck, TwoComponentsAndGenusAddUp) {
  TriangleMesh two = mergeMeshes({makeTorus(1, 0.2, 24, 12), makeTorus(1, 0.2, 24, 12, {5, 0, 0}), makeIcosphere(1, 1, {0, 9, 0})});
  MeshReport r = checkMesh(two);
  EXPECT_EQ(r.components, 3);
  EXPECT_EQ(r.genus, 2);
  EXPECT_TRUE(r.watertight());
}

TEST(MeshCheck, DetectsAHole) {
  TriangleMesh m = makeIcosphere(1.0, 2);
  m.triangles.pop_back();
  MeshReport r = checkMesh(m);
  EXPECT_FALSE(r.closed());
  EXPECT_EQ(r.boundaryEdges, 3u);
  EXPECT_FALSE(r.watertight());
}

TEST(MeshCheck, DetectsAFlippedFace) {
  TriangleMesh m = makeIcosphere(1.0, 2);
  std::swap(m.triangles[7][0], m.triangles[7][1]);
  MeshReport r = checkMesh(m);
  EXPECT_TRUE(r.closed());
  EXPECT_EQ(r.misorientedEdges, 3u);
  EXPECT_FALSE(r.watertight());
}

TEST(MeshCheck, DetectsInsideOut) {
  TriangleMesh m = makeIcosphere(1.0, 2);
  for (auto& t : m.triangles) std::swap(t[0], t[1]);
  MeshReport r = checkMesh(m);
  EXPECT_TRUE(r.oriented());
  EXPECT_LT(r.signedVolume, 0);
  EXPECT_FALSE(r.watertight());
}

TEST(MeshCheck, DetectsNonManifoldEdgeAndVertex) {
  TriangleMesh m = makeIcosphere(1.0, 1);
  m.triangles.push_back(m.triangles[0]);  // a third face on three edges
  EXPECT_GT(checkMesh(m).nonManifoldEdges, 0u);

  // Two tetrahedra sharing one vertex: every edge is fine, the vertex is not.
  TriangleMesh a;
  a.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
  a.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}, {0, 4, 5}, {0, 6, 4}, {0, 5, 6}, {4, 6, 5}};
  MeshReport r = checkMesh(a);
  EXPECT_EQ(r.nonManifoldEdges, 0u);
  EXPECT_EQ(r.nonManifoldVertices, 1u);
  EXPECT_FALSE(r.watertight());
}

TEST(MeshCheck, DetectsDegenerateFaces) {
  TriangleMesh m = makeIcosphere(1.0, 1);
  m.triangles.push_back({0, 0, 1});
  EXPECT_EQ(checkMesh(m).degenerateTriangles, 1u);
  TriangleMesh flat = makeBox({0, 0, 0}, {1, 1, 1});
  flat.positions.push_back({0.5f, 0.5f, 0.f});
  flat.positions.push_back({0.5f, 0.5f, 0.f});
  flat.triangles.push_back({8, 9, 0});
  EXPECT_GE(checkMesh(flat).degenerateTriangles, 1u);
}
