// Triangle meshes as plain arrays, and their I/O: PLY (ascii and binary) and
// OFF by our own strict readers (ply_reader.h, off_reader.h), OBJ through
// assimp; meshes are written as binary PLY.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <vector>

namespace dome {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside
  std::vector<Eigen::Vector3f> normals;    // per vertex, or empty
  std::vector<Eigen::Vector2f> uvs;        // per vertex, or empty
  std::vector<Eigen::Vector3f> colors;     // per vertex in [0, 1], or empty

  size_t vertexCount() const { return positions.size(); }
  size_t triangleCount() const { return triangles.size(); }
};

// Reads PLY, OBJ or OFF. Vertices that coincide in every attribute are merged,
// so a closed mesh stays closed. Face indices are checked against the vertices
// and attributes for finiteness. InputError names the file on failure.
TriangleMesh readMesh(const std::filesystem::path& path);
// Binary little-endian PLY with whatever per-vertex attributes are present (written atomically).
void writePly(const std::filesystem::path& path, const TriangleMesh& mesh);

// Area-weighted vertex normals from the faces.
std::vector<Eigen::Vector3f> computeVertexNormals(const TriangleMesh& mesh);
// A vertex normal from its summed (area-weighted) face normals: unit length,
// +z where they cancel (computeVertexNormals' rule, for meshers that sum
// their own).
inline Eigen::Vector3f unitVertexNormal(const Eigen::Vector3f& sum) {
  const float length = sum.norm();
  return length > 0 ? Eigen::Vector3f(sum / length) : Eigen::Vector3f::UnitZ();
}
// Per triangle dp/du of the uv map (not normalised): the tangent a shading
// frame follows, so every stage that rebuilds the renderer's frame gets the
// same bits. Zero per triangle where the uvs are degenerate, all zero when the
// mesh has no uv per vertex.
std::vector<Eigen::Vector3f> computeTriangleTangents(const TriangleMesh& mesh);
Eigen::AlignedBox3f boundingBox(const TriangleMesh& mesh);
double surfaceArea(const TriangleMesh& mesh);

}  // namespace dome
