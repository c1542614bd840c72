// The OFF reader on good files and on the damaged ones assimp accepted
// silently (a face index past the vertex count clamped to the last vertex) or
// took minutes over (a header claiming 10^9 faces), issue 26.
#include "dome/datasets/off_reader.h"

#include "dome/datasets/mesh.h"
#include "support/input_error.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

using namespace dome;

namespace {

// readMesh's message for `bytes` saved as `name`: an InputError naming the file, on
// one line (named apart from ply_reader_test's: unity builds join the files).
std::string offRefusal(const test::TempDir& dir, const std::string& name, const std::string& bytes) {
  std::ofstream(dir / name, std::ios::binary) << bytes;
  std::string message = test::inputErrorOf([&] { readMesh(dir / name); });
  EXPECT_NE(message.find((dir / name).string()), std::string::npos) << name << ": message: " << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  return message;
}

const std::string kOffVertices = "0 0 0\n1 0 0\n0 1 0\n";

}  // namespace

TEST(OffReader, BadIndicesAreRefused) {
  test::TempDir dir;
  std::string past = offRefusal(dir, "past.off", "OFF\n3 1 0\n" + kOffVertices + "3 0 1 7\n");
  EXPECT_NE(past.find("line 6: face 0 has vertex index 7, outside 0..2"), std::string::npos) << past;
  offRefusal(dir, "negative.off", "OFF\n3 1 0\n" + kOffVertices + "3 0 -1 2\n");
  offRefusal(dir, "fraction.off", "OFF\n3 1 0\n" + kOffVertices + "3 0 0.5 2\n");
  offRefusal(dir, "short.off", "OFF\n3 1 0\n" + kOffVertices + "4 0 1 2\n");
}

TEST(OffReader, CountsBeyondTheFileAreRefusedBeforeAllocating) {
  test::TempDir dir;
  std::string big = offRefusal(dir, "big.off", "OFF\n3 1000000000 0\n" + kOffVertices + "3 0 1 2\n");
  EXPECT_NE(big.find("truncated"), std::string::npos) << big;
  offRefusal(dir, "huge.off", "OFF\n99999999999 1 0\n");
  offRefusal(dir, "cut.off", "OFF\n3 2 0\n" + kOffVertices + "3 0 1 2\n");
  offRefusal(dir, "nocounts.off", "OFF\n");
  offRefusal(dir, "empty.off", "");
  offRefusal(dir, "text.off", "hello\n3 1 0\n");
}

TEST(OffReader, NonFiniteCoordinatesAreRefused) {
  test::TempDir dir;
  offRefusal(dir, "inf.off", "OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n");
  offRefusal(dir, "nan.off", "OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  offRefusal(dir, "big.off", "OFF\n3 1 0\n0 0 0\n1e300 0 0\n0 1 0\n3 0 1 2\n");
  offRefusal(dir, "word.off", "OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n");
}

TEST(OffReader, ReadsCommentsPolygonsNormalsAndColours) {
  TriangleMesh m = parseOff("# a quad\nOFF 4 2 0\n0 0 0\n1 0 0  # right\n\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n2 0 1\n", "q.off");
  ASSERT_EQ(m.vertexCount(), 4u);
  ASSERT_EQ(m.triangleCount(), 2u);  // the quad as a fan; the two-corner face left out
  EXPECT_EQ(m.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_TRUE(m.normals.empty());
  TriangleMesh c = parseOff("CNOFF\n3 1 0\n0 0 0 0 0 1 255 0 51\n1 0 0 0 0 1 0 255 0\n0 1 0 0 0 1 0.5 0 1 1\n3 0 1 2\n", "c.off");
  ASSERT_EQ(c.normals.size(), 3u);
  ASSERT_EQ(c.colors.size(), 3u);
  EXPECT_EQ(c.normals[2], Eigen::Vector3f(0, 0, 1));
  EXPECT_FLOAT_EQ(c.colors[0].z(), 0.2f);  // 0..255 scaled
  EXPECT_EQ(c.colors[2], Eigen::Vector3f(0.5f, 0, 1));
}
