#include "dome/datasets/mesh.h"

#include <gtest/gtest.h>
#include <cmath>
#include <fstream>

#include "dome/datasets/error.h"
#include "dome/datasets/mesh_check.h"
#include "dome/datasets/shapes.h"
#include "support/input_error.h"
#include "support/temp_dir.h"

using namespace dome;

TEST(MeshIo, ReadsTheGlmarkBunnyObjClosed) {
  TriangleMesh bunny = readMesh(DOME_TEST_BUNNY);
  EXPECT_EQ(bunny.vertexCount(), 34835u);
  EXPECT_EQ(bunny.triangleCount(), 69666u);
  MeshReport report = checkMesh(bunny);
  EXPECT_TRUE(report.closed()) << report.summary();
  EXPECT_TRUE(report.manifold()) << report.summary();
  EXPECT_TRUE(report.oriented()) << report.summary();
  EXPECT_EQ(report.genus, 0);
  EXPECT_EQ(report.components, 1);
  EXPECT_GT(std::abs(report.signedVolume), 0.0);
}

TEST(MeshIo, BinaryPlyRoundTripKeepsAttributes) {
  test::TempDir dir;
  TriangleMesh mesh = makeIcosphere(0.3, 2);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    mesh.uvs.emplace_back(float(i) / 1000.f, 0.25f);
    mesh.colors.emplace_back(1.f, 0.f, float(i % 256) / 255.f);
  }
  writePly(dir / "s.ply", mesh);
  TriangleMesh back = readMesh(dir / "s.ply");
  ASSERT_EQ(back.vertexCount(), mesh.vertexCount());
  ASSERT_EQ(back.triangleCount(), mesh.triangleCount());
  ASSERT_EQ(back.normals.size(), mesh.vertexCount());
  ASSERT_EQ(back.uvs.size(), mesh.vertexCount());
  ASSERT_EQ(back.colors.size(), mesh.vertexCount());
  // Same triangles through the vertex positions, whatever order the reader keeps.
  for (size_t f = 0; f < mesh.triangleCount(); ++f)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(back.positions[size_t(back.triangles[f][k])], mesh.positions[size_t(mesh.triangles[f][k])]);
  // The writer may reorder vertices: match them through the triangles.
  for (size_t f = 0; f < mesh.triangleCount(); ++f)
    for (int k = 0; k < 3; ++k) {
      size_t i = size_t(mesh.triangles[f][k]), j = size_t(back.triangles[f][k]);
      EXPECT_EQ(back.normals[j], mesh.normals[i]);
      EXPECT_EQ(back.uvs[j], mesh.uvs[i]);
      EXPECT_NEAR(back.colors[j].z(), mesh.colors[i].z(), 0.5f / 255.f);
    }
  EXPECT_TRUE(checkMesh(back).watertight());
}

// Vertices equal in every attribute are joined; a seam (same position,
// another uv) is kept; positions that differ in the last bit are kept too
// (the join is exact, not within a tolerance).
TEST(MeshIo, JoinsOnlyVerticesEqualInEveryAttribute) {
  test::TempDir dir;
  TriangleMesh mesh;
  const float x = 0.3f, nextX = std::nextafter(x, 1.f);
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {x, 1, 0}, {1, 0, 0}, {x, 1, 0}, {1, 1, 0}, {1, 0, 0}, {nextX, 1, 0}, {2, 1, 0}};
  mesh.uvs = {{0, 0}, {1, 0}, {0, 1}, {1, 0}, {0, 1}, {1, 1}, {0.5f, 0}, {0, 1}, {1, 1}};
  mesh.triangles = {{0, 1, 2}, {3, 5, 4}, {6, 8, 7}};
  writePly(dir / "dup.ply", mesh);
  TriangleMesh back = readMesh(dir / "dup.ply");
  // 3 and 4 are copies of 1 and 2; 6 is 1 with another uv; 7 is 2 moved by one ulp.
  EXPECT_EQ(back.vertexCount(), 7u);
  ASSERT_EQ(back.triangleCount(), 3u);
  EXPECT_EQ(back.triangles[1][0], back.triangles[0][1]);
  EXPECT_EQ(back.triangles[1][2], back.triangles[0][2]);
  EXPECT_NE(back.triangles[2][0], back.triangles[0][1]);
  EXPECT_NE(back.triangles[2][2], back.triangles[0][2]);
}

TEST(MeshIo, BinaryPlyWhoseFirstByteIsWhitespaceRoundTrips) {
  // x = -0.04f is stored as 0a d7 23 bd: assimp skips a leading newline byte
  // of a binary element, so the writer must not start with such a vertex.
  test::TempDir dir;
  TriangleMesh box = makeBox({-0.04, -0.04, 0}, {0.04, 0.04, 0.004});
  ASSERT_EQ(box.positions[0].x(), -0.04f);
  writePly(dir / "box.ply", box);
  TriangleMesh back = readMesh(dir / "box.ply");
  ASSERT_EQ(back.triangleCount(), 12u);
  for (size_t f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(back.positions[size_t(back.triangles[f][k])], box.positions[size_t(box.triangles[f][k])]);
  EXPECT_TRUE(checkMesh(back).watertight());
}

TEST(MeshIo, AsciiPlyAndOff) {
  test::TempDir dir;
  {
    std::ofstream ply(dir / "t.ply");
    ply << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
           "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    std::ofstream off(dir / "t.off");
    off << "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  }
  for (const char* name : {"t.ply", "t.off"}) {
    TriangleMesh m = readMesh(dir / name);
    EXPECT_EQ(m.vertexCount(), 4u) << name;
    EXPECT_EQ(m.triangleCount(), 4u) << name;
    MeshReport r = checkMesh(m);
    EXPECT_TRUE(r.watertight()) << name << ": " << r.summary();
    EXPECT_NEAR(r.signedVolume, 1.0 / 6.0, 1e-7) << name;
  }
}

TEST(MeshIo, ObjWithQuadsIsTriangulated) {
  test::TempDir dir;
  {
    std::ofstream obj(dir / "cube.obj");
    obj << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
           "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  }
  TriangleMesh m = readMesh(dir / "cube.obj");
  EXPECT_EQ(m.vertexCount(), 8u);
  EXPECT_EQ(m.triangleCount(), 12u);
  MeshReport r = checkMesh(m);
  EXPECT_TRUE(r.watertight()) << r.summary();
  EXPECT_NEAR(r.signedVolume, 1.0, 1e-6);
}

TEST(MeshIo, ErrorsNameTheFile) {
  test::TempDir dir;
  EXPECT_THROW(readMesh(dir / "none.ply"), InputError);
  std::ofstream(dir / "bad.ply") << "ply\nformat ascii 1.0\nelement vertex 2\nend_header\n1 2\n";
  try {
    readMesh(dir / "bad.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.ply"), std::string::npos);
  }
  std::ofstream(dir / "x.stl") << "solid";
  EXPECT_THROW(readMesh(dir / "x.stl"), InputError);
}

TEST(MeshIo, AMeshOfDegenerateFacesIsRefused) {
  test::TempDir dir;
  TriangleMesh line;  // corners on one line, as float rounding leaves them
  for (int i = 0; i < 30; ++i) line.positions.emplace_back(0.001f * i, 0.001f * i, 0.02f + 0.001f * i);
  for (int i = 0; i < 10; ++i) line.triangles.emplace_back(3 * i, 3 * i + 1, 3 * i + 2);
  writePly(dir / "line.ply", line);
  const std::string message = test::inputErrorOf([&] { readMesh(dir / "line.ply"); });
  EXPECT_NE(message.find("line.ply"), std::string::npos) << message;
  EXPECT_NE(message.find("no surface area"), std::string::npos) << message;
}

TEST(MeshIo, VertexNormalsAndArea) {
  TriangleMesh sphere = makeIcosphere(1.0, 4);
  auto normals = computeVertexNormals(sphere);
  for (size_t i = 0; i < normals.size(); ++i) EXPECT_GT(normals[i].dot(sphere.positions[i]), 0.999f);
  EXPECT_NEAR(surfaceArea(sphere), 4 * M_PI, 4 * M_PI * 0.01);
  auto box = boundingBox(makeBox({-1, -2, -3}, {1, 2, 3}));
  EXPECT_EQ(box.min(), Eigen::Vector3f(-1, -2, -3));
}

TEST(Mesh, TriangleTangentsAreDpDu) {
  // A tilted triangle (z = x / 2) whose uv map is u = 2 x, v = y: dp/du = (1/2, 0, 1/4).
  dome::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0.5f}, {0, 1, 0}};
  m.uvs = {{0, 0}, {2, 0}, {0, 1}};
  m.triangles = {{0, 1, 2}, {0, 1, 1}};  // the second is degenerate in uv
  auto t = dome::computeTriangleTangents(m);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_LT((t[0] - Eigen::Vector3f(0.5f, 0, 0.25f)).norm(), 1e-6f);
  EXPECT_EQ(t[1], Eigen::Vector3f::Zero());
  m.uvs.clear();  // no uvs: no tangents
  for (const auto& v : dome::computeTriangleTangents(m)) EXPECT_EQ(v, Eigen::Vector3f::Zero());
}
