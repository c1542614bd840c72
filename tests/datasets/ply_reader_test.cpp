// The PLY reader on good files of every flavour and on the damaged ones that
// crashed, hung or read out of bounds through assimp (issue 26): each must
// end in an InputError of one line naming the file.
#include "dome/datasets/ply_reader.h"

#include "dome/datasets/error.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/shapes.h"
#include "support/input_error.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

using namespace dome;

namespace {

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// The message readMesh gives for `bytes` saved as `name`: it must be an
// InputError naming the file, on one line.
std::string refusal(const test::TempDir& dir, const std::string& name, const std::string& bytes) {
  spit(dir / name, bytes);
  std::string message = test::inputErrorOf([&] { readMesh(dir / name); });
  EXPECT_NE(message.find((dir / name).string()), std::string::npos) << name << ": message: " << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << "message: " << message;
  return message;
}

const std::string kAsciiHeader =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";

void appendLe(std::string& s, const void* data, size_t size) { s.append(static_cast<const char*>(data), size); }
void appendBe(std::string& s, const void* data, size_t size) {
  for (size_t i = size; i-- > 0;) s.push_back(static_cast<const char*>(data)[i]);
}

}  // namespace

TEST(PlyReader, TruncatedBinaryIsRefused) {
  test::TempDir dir;
  writePly(dir / "whole.ply", makeIcosphere(1, 2));
  std::string bytes = slurp(dir / "whole.ply");
  std::string message = refusal(dir, "cut.ply", bytes.substr(0, bytes.size() - 20));
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  // Cut inside the header, and a file of the header alone.
  refusal(dir, "cut_header.ply", bytes.substr(0, 40));
  refusal(dir, "header_only.ply", bytes.substr(0, bytes.find("end_header\n") + 11));
}

TEST(PlyReader, HeaderWithoutEndHeaderIsRefused) {
  test::TempDir dir;
  std::string message = refusal(dir, "open.ply", "ply\nformat binary_littl");
  EXPECT_NE(message.find("end_header"), std::string::npos) << message;
  refusal(dir, "empty.ply", "");
  refusal(dir, "text.ply", "hello world\n");
}

// The counts are checked against the file's length before anything is
// allocated or parsed: the message says "truncated" (a hang would be caught
// by ctest's timeout, not by timing here).
TEST(PlyReader, CountsBeyondTheFileAreRefusedBeforeAllocating) {
  test::TempDir dir;
  for (const char* format : {"ascii", "binary_little_endian"}) {
    std::string header = std::string("ply\nformat ") + format +
                         " 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                         "element face 1000000000\nproperty list uchar int vertex_indices\nend_header\n";
    std::string message = refusal(dir, std::string(format) + ".ply", header + "0 0 0 1 0 0 0 1 0 3 0 1 2\n");
    EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  }
  refusal(dir, "huge.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\nend_header\n");
  // A list length far past the file.
  std::string body = "0 0 0\n1 0 0\n0 1 0\n";
  refusal(dir, "list.ply", kAsciiHeader + body + "200 0 1 2\n");
}

TEST(PlyReader, IndicesOutsideTheVerticesAreRefused) {
  test::TempDir dir;
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n";
  std::string past = refusal(dir, "past.ply", kAsciiHeader + body + "3 0 1 3\n");
  EXPECT_NE(past.find("vertex index 3"), std::string::npos) << past;
  std::string negative = refusal(dir, "negative.ply", kAsciiHeader + body + "3 0 -1 2\n");
  EXPECT_NE(negative.find("vertex index -1"), std::string::npos) << negative;
  refusal(dir, "fraction.ply", kAsciiHeader + body + "3 0 1.5 2\n");
  // Binary: an int index of -7 and one of 2^31 - 1.
  for (int32_t bad : {-7, 2147483647}) {
    std::string bytes =
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    appendLe(bytes, v, sizeof v);
    const unsigned char three = 3;
    const int32_t corners[3] = {0, bad, 2};
    appendLe(bytes, &three, 1);
    appendLe(bytes, corners, sizeof corners);
    std::string message = refusal(dir, "binary.ply", bytes);
    EXPECT_NE(message.find("vertex index " + std::to_string(bad)), std::string::npos) << message;
  }
}

TEST(PlyReader, NonFiniteCoordinatesAreRefused) {
  test::TempDir dir;
  const std::string faces = "3 0 1 2\n";
  std::string nan = refusal(dir, "nan.ply", kAsciiHeader + "0 0 0\n1 nan 0\n0 1 0\n" + faces);
  EXPECT_NE(nan.find("vertex 1"), std::string::npos) << nan;
  refusal(dir, "inf.ply", kAsciiHeader + "0 0 0\n1 0 0\n0 1 inf\n" + faces);
  // A finite double that overflows float.
  std::string header = kAsciiHeader;
  header.replace(header.find("property float x"), 16, "property double x");
  refusal(dir, "big.ply", header + "1e300 0 0\n1 0 0\n0 1 0\n" + faces);
}

TEST(PlyReader, BadHeadersAreRefused) {
  test::TempDir dir;
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  auto with = [&](const std::string& from, const std::string& to) {
    std::string h = kAsciiHeader;
    h.replace(h.find(from), from.size(), to);
    return h + body;
  };
  refusal(dir, "format.ply", with("format ascii 1.0", "format binary_middle_endian 1.0"));
  refusal(dir, "noformat.ply", with("format ascii 1.0\n", ""));
  refusal(dir, "type.ply", with("property float x", "property quad x"));
  refusal(dir, "nox.ply", with("property float x", "property float w"));
  refusal(dir, "listfloat.ply", with("list uchar int", "list float int"));
  refusal(dir, "junk.ply", with("end_header", "bogus line\nend_header"));
  refusal(dir, "count.ply", with("element vertex 3", "element vertex -3"));
  refusal(dir, "noface.ply", with("vertex_indices", "corners"));
  // Control characters in a header line are not copied into the message.
  std::string message = refusal(dir, "control.ply", with("end_header", "bad\x1b[2J\rline\nend_header"));
  EXPECT_EQ(message.find('\x1b'), std::string::npos);
}

TEST(PlyReader, ReadsAsciiWithAttributesPolygonsAndOtherElements) {
  test::TempDir dir;
  spit(dir / "quad.ply",
       "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nelement vertex 4\r\n"
       "property double x\r\nproperty double y\r\nproperty double z\r\n"
       "property float nx\r\nproperty float ny\r\nproperty float nz\r\n"
       "property float texture_u\r\nproperty float texture_v\r\n"
       "property ushort red\r\nproperty ushort green\r\nproperty ushort blue\r\nproperty float confidence\r\n"
       "element face 2\r\nproperty list uchar uint vertex_indices\r\nproperty uchar flags\r\n"
       "element edge 1\r\nproperty list int int vertex_pair\r\nend_header\r\n"
       "0 0 0 0 0 1 0 0 65535 0 0 1\r\n1 0 0 0 0 1 1 0 0 65535 0 1\r\n+1 1 0 0 0 1 1 1 0 0 65535 1\r\n"
       "0 1 0 0 0 1 0 1 0 0 0 1\r\n4 0 1 2 3 7\r\n2 0 1 0\r\n2 0 2\r\n");
  TriangleMesh m = parsePly(slurp(dir / "quad.ply"), "quad.ply");
  ASSERT_EQ(m.vertexCount(), 4u);
  ASSERT_EQ(m.triangleCount(), 2u);  // the quad as a fan; the two-corner face left out
  EXPECT_EQ(m.triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(m.triangles[1], Eigen::Vector3i(0, 2, 3));
  ASSERT_EQ(m.normals.size(), 4u);
  ASSERT_EQ(m.uvs.size(), 4u);
  ASSERT_EQ(m.colors.size(), 4u);
  EXPECT_EQ(m.positions[2], Eigen::Vector3f(1, 1, 0));
  EXPECT_EQ(m.normals[3], Eigen::Vector3f(0, 0, 1));
  EXPECT_EQ(m.uvs[2], Eigen::Vector2f(1, 1));
  EXPECT_EQ(m.colors[0], Eigen::Vector3f(1, 0, 0));
  EXPECT_EQ(m.colors[2], Eigen::Vector3f(0, 0, 1));
}

TEST(PlyReader, ReadsBigEndianBinary) {
  std::string bytes =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty double z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 1\nproperty list ushort short vertex_index\nend_header\n";
  const float xy[3][2] = {{0.5f, -2}, {1, 0}, {0, 1}};
  for (int i = 0; i < 3; ++i) {
    appendBe(bytes, &xy[i][0], 4);
    appendBe(bytes, &xy[i][1], 4);
    const double z = 0.25 * i;
    appendBe(bytes, &z, 8);
    const unsigned char rgb[3] = {255, 0, 51};
    bytes.append(reinterpret_cast<const char*>(rgb), 3);
  }
  const uint16_t n = 3;
  const int16_t corners[3] = {2, 1, 0};
  appendBe(bytes, &n, 2);
  for (int16_t c : corners) appendBe(bytes, &c, 2);
  TriangleMesh m = parsePly(bytes, "be.ply");
  ASSERT_EQ(m.vertexCount(), 3u);
  ASSERT_EQ(m.triangleCount(), 1u);
  EXPECT_EQ(m.positions[0], Eigen::Vector3f(0.5f, -2, 0));
  EXPECT_EQ(m.positions[2], Eigen::Vector3f(0, 1, 0.5f));
  EXPECT_EQ(m.triangles[0], Eigen::Vector3i(2, 1, 0));
  EXPECT_FLOAT_EQ(m.colors[1].z(), 0.2f);
  EXPECT_TRUE(m.normals.empty());
  EXPECT_TRUE(m.uvs.empty());
}

// A cheap stand-in for the fuzzing the issue asks for: every mutation of a
// small binary and ascii PLY either reads or is an InputError, never a crash,
// a hang or another exception (51 of 167 such files crashed or hung before).
TEST(PlyReader, MutatedFilesReadOrAreRefused) {
  test::TempDir dir;
  TriangleMesh mesh = makeIcosphere(1, 1);
  for (size_t i = 0; i < mesh.positions.size(); ++i) mesh.uvs.emplace_back(0.1f * float(i), 0.5f);
  writePly(dir / "binary.ply", mesh);
  std::string ascii = kAsciiHeader + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  std::mt19937 random(26);
  for (const std::string& original : {slurp(dir / "binary.ply"), ascii}) {
    for (int trial = 0; trial < 400; ++trial) {
      std::string bytes = original;
      const int edits = 1 + int(random() % 4);
      for (int e = 0; e < edits; ++e) {
        const size_t at = random() % bytes.size();
        switch (random() % 4) {
          case 0: bytes[at] = char(random()); break;                           // a byte changed
          case 1: bytes.erase(at, 1 + random() % 8); break;                    // bytes lost
          case 2: bytes.insert(at, 1 + random() % 4, char(random())); break;  // bytes added
          case 3: bytes.resize(at); break;                                     // truncated
        }
        if (bytes.empty()) bytes = "p";
      }
      try {
        TriangleMesh m = parsePly(bytes, "mutated.ply");
        for (const auto& t : m.triangles)
          for (int k = 0; k < 3; ++k) ASSERT_LT(size_t(t[k]), m.vertexCount());
      } catch (const InputError& e) {
        ASSERT_EQ(std::strncmp(e.what(), "mutated.ply: ", 13), 0) << e.what();
      }
    }
  }
}

// OBJ still goes through assimp: what it gives is checked after.
TEST(MeshIo, ObjIndicesAndCoordinatesAreChecked) {
  test::TempDir dir;
  refusal(dir, "past.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  refusal(dir, "nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
}
