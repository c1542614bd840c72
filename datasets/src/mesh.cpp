#include "dome/datasets/mesh.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"
#include "dome/datasets/off_reader.h"
#include "dome/datasets/ply_reader.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <cstring>
#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <omp.h>
#include <fstream>
#include <limits>
#include <string>

namespace fs = std::filesystem;

namespace dome {
namespace {

// Merge vertices equal in every attribute, bit for bit (OBJ arrives with a
// vertex per face corner, and one with groups as several meshes). A fixed
// key of the 11 attribute floats and an open-addressing table: a million
// vertices in about a tenth of a second (assimp's own JoinIdenticalVertices
// took 0.9 s and a string-keyed map 1 s on a 532k-vertex PLY).
void weldIdenticalVertices(TriangleMesh& mesh) {
  const size_t n = mesh.positions.size();
  const bool hasN = !mesh.normals.empty(), hasUv = !mesh.uvs.empty(), hasC = !mesh.colors.empty();
  using Key = std::array<uint32_t, 11>;
  std::vector<Key> keys(n);
  for (size_t i = 0; i < n; ++i) {
    float v[11] = {mesh.positions[i].x(), mesh.positions[i].y(), mesh.positions[i].z(), 0, 0, 0, 0, 0, 0, 0, 0};
    if (hasN) v[3] = mesh.normals[i].x(), v[4] = mesh.normals[i].y(), v[5] = mesh.normals[i].z();
    if (hasUv) v[6] = mesh.uvs[i].x(), v[7] = mesh.uvs[i].y();
    if (hasC) v[8] = mesh.colors[i].x(), v[9] = mesh.colors[i].y(), v[10] = mesh.colors[i].z();
    std::memcpy(keys[i].data(), v, sizeof v);
  }
  auto hash = [](const Key& k) {
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (uint32_t w : k) h = (h ^ w) * 0xff51afd7ed558ccdull, h ^= h >> 32;
    return h;
  };
  size_t capacity = 16;
  while (capacity < 2 * n) capacity *= 2;
  std::vector<int> slot(capacity, -1);  // index of the first vertex with that key
  std::vector<int> remap(n);
  TriangleMesh out;
  for (size_t i = 0; i < n; ++i) {
    size_t s = hash(keys[i]) & (capacity - 1);
    while (slot[s] >= 0 && keys[size_t(slot[s])] != keys[i]) s = (s + 1) & (capacity - 1);
    if (slot[s] < 0) {
      slot[s] = int(i);
      remap[i] = int(out.positions.size());
      out.positions.push_back(mesh.positions[i]);
      if (hasN) out.normals.push_back(mesh.normals[i]);
      if (hasUv) out.uvs.push_back(mesh.uvs[i]);
      if (hasC) out.colors.push_back(mesh.colors[i]);
    } else {
      remap[i] = remap[size_t(slot[s])];
    }
  }
  for (auto& t : mesh.triangles) t = Eigen::Vector3i(remap[size_t(t[0])], remap[size_t(t[1])], remap[size_t(t[2])]);
  out.triangles = std::move(mesh.triangles);
  mesh = std::move(out);
}

// What assimp gives for OBJ, as arrays. Assimp does not check face
// indices against the vertex count nor coordinates for finiteness (checked
// after, by checkMeshData).
TriangleMesh readWithAssimp(const fs::path& path) {
  Assimp::Importer importer;
  // Keep faces as they are (no flipping, no vertex cache reordering); only
  // triangulate polygons. Identical vertices are joined below, exactly.
  const aiScene* scene = importer.ReadFile(path.string(), aiProcess_Triangulate);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    std::string why = importer.GetErrorString();
    std::replace(why.begin(), why.end(), '\n', ' ');  // one line per error
    throw InputError(path.string() + ": cannot read mesh: " + why);
  }
  TriangleMesh mesh;
  bool allNormals = true, allUvs = true, allColors = true;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* a = scene->mMeshes[m];
    allNormals &= a->HasNormals();
    allUvs &= a->HasTextureCoords(0);
    allColors &= a->HasVertexColors(0);
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* a = scene->mMeshes[m];
    if (!(a->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;  // points and lines carry no surface
    if (mesh.positions.size() + a->mNumVertices > size_t(std::numeric_limits<int>::max()))
      throw InputError(path.string() + ": more vertices than can be indexed");
    const int base = int(mesh.positions.size());
    for (unsigned v = 0; v < a->mNumVertices; ++v) {
      mesh.positions.emplace_back(a->mVertices[v].x, a->mVertices[v].y, a->mVertices[v].z);
      if (allNormals) mesh.normals.emplace_back(a->mNormals[v].x, a->mNormals[v].y, a->mNormals[v].z);
      if (allUvs) mesh.uvs.emplace_back(a->mTextureCoords[0][v].x, a->mTextureCoords[0][v].y);
      if (allColors) mesh.colors.emplace_back(a->mColors[0][v].r, a->mColors[0][v].g, a->mColors[0][v].b);
    }
    for (unsigned f = 0; f < a->mNumFaces; ++f) {
      const aiFace& face = a->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (unsigned k = 0; k < 3; ++k)
        if (face.mIndices[k] >= a->mNumVertices)
          throw InputError(path.string() + ": a face has vertex index " + std::to_string(face.mIndices[k]) +
                           ", past the " + std::to_string(a->mNumVertices) + " vertices");
      mesh.triangles.emplace_back(base + int(face.mIndices[0]), base + int(face.mIndices[1]), base + int(face.mIndices[2]));
    }
  }
  return mesh;
}

// Every index within the vertices and every attribute finite, whichever
// reader made the mesh: what the stages after assume without checking.
void checkMeshData(const TriangleMesh& mesh, const std::string& name) {
  const size_t n = mesh.positions.size();
  for (size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.triangles[f][k] < 0 || size_t(mesh.triangles[f][k]) >= n)
        throw InputError(name + ": triangle " + std::to_string(f) + " has vertex index " +
                         std::to_string(mesh.triangles[f][k]) + ", outside 0.." + std::to_string(int64_t(n) - 1));
  auto finite = [&](const auto& values, const char* what) {
    for (size_t i = 0; i < values.size(); ++i)
      if (!values[i].allFinite()) throw InputError(name + ": vertex " + std::to_string(i) + " has a non-finite " + what);
  };
  finite(mesh.positions, "coordinate");
  finite(mesh.normals, "normal");
  finite(mesh.uvs, "uv");
  finite(mesh.colors, "colour");
}

}  // namespace

TriangleMesh readMesh(const fs::path& path) {
  if (!fs::exists(path)) throw InputError(path.string() + ": no such mesh file");
  std::string extension = path.extension().string();
  for (char& c : extension) c = char(std::tolower(c));
  if (extension != ".ply" && extension != ".obj" && extension != ".off")
    throw InputError(path.string() + ": unsupported mesh format '" + extension + "' (PLY, OBJ or OFF)");
  // PLY and OFF through our own strict readers: assimp's crashed, hung, read
  // out of bounds or clamped bad indices on damaged files.
  TriangleMesh mesh = extension == ".ply" ? readPly(path) : extension == ".off" ? readOff(path) : readWithAssimp(path);
  checkMeshData(mesh, path.string());
  if (mesh.triangles.empty()) throw InputError(path.string() + ": mesh has no triangles");
  // Every stage samples, parameterises or renders the surface by its area.
  // A face counts when its height over the longest edge is more than float
  // rounding of collinear corners could make (a few ulps of the coordinates).
  double scale = 0;
  for (const Eigen::Vector3f& p : mesh.positions) scale = std::max(scale, double(p.cwiseAbs().maxCoeff()));
  const bool hasArea = std::any_of(mesh.triangles.begin(), mesh.triangles.end(), [&](const Eigen::Vector3i& t) {
    const Eigen::Vector3d a = mesh.positions[size_t(t[0])].cast<double>(), b = mesh.positions[size_t(t[1])].cast<double>(),
                          c = mesh.positions[size_t(t[2])].cast<double>();
    const double longest = std::sqrt(std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()}));
    const double height = longest > 0 ? (b - a).cross(c - a).norm() / longest : 0;
    return height > 1e-6 * scale && height > 1e-4 * longest;
  });
  if (!hasArea) throw InputError(path.string() + ": mesh has no surface area (every face degenerate)");
  weldIdenticalVertices(mesh);
  return mesh;
}

void writePly(const fs::path& path, const TriangleMesh& mesh) {
  const size_t n = mesh.positions.size();
  const bool hasN = mesh.normals.size() == n && n > 0, hasUv = mesh.uvs.size() == n && n > 0,
             hasC = mesh.colors.size() == n && n > 0;
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by dome\n";
  header += "element vertex " + std::to_string(n) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (hasN) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (hasUv) header += "property float s\nproperty float t\n";
  if (hasC) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "element face " + std::to_string(mesh.triangles.size()) + "\n";
  header += "property list uchar int vertex_indices\nend_header\n";
  // Assimp 5.2 skips whitespace bytes at the start of each binary element
  // block, so a first vertex whose x begins with byte 0x0a (x = -0.04f does)
  // is misread and shifts everything after it. Put a vertex whose first byte
  // is not whitespace first (the order of vertices carries no meaning).
  std::vector<int> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = int(i);
  auto whitespace = [](unsigned char b) { return b == ' ' || (b >= 0x09 && b <= 0x0d); };
  bool safe = n == 0;
  for (size_t i = 0; i < n && !safe; ++i) {
    unsigned char first;
    std::memcpy(&first, mesh.positions[i].data(), 1);
    if (!whitespace(first)) {
      std::swap(order[0], order[i]);
      safe = true;
    }
  }
  // Every vertex starts with such a byte (a box of side 0.08 does): lead each
  // vertex with a one-byte guard property that readers ignore.
  const bool guard = !safe;
  std::vector<int> newIndex(n);
  for (size_t i = 0; i < n; ++i) newIndex[size_t(order[i])] = int(i);
  std::string body;
  body.reserve(n * 36 + mesh.triangles.size() * 13);
  auto put = [&body](const void* data, size_t size) { body.append(static_cast<const char*>(data), size); };
  static_assert(sizeof(float) == 4 && sizeof(int) == 4, "PLY writer assumes 32-bit float and int");
  if (guard) header.insert(header.find("property float x"), "property uchar dome_guard\n");
  for (size_t k = 0; k < n; ++k) {  // x86 and ARM are little-endian: bytes go out as they are
    size_t i = size_t(order[k]);
    if (guard) body.push_back('D');
    put(mesh.positions[i].data(), 12);
    if (hasN) put(mesh.normals[i].data(), 12);
    if (hasUv) put(mesh.uvs[i].data(), 8);
    if (hasC)
      for (int c = 0; c < 3; ++c) {
        unsigned char byte = (unsigned char)std::lround(std::clamp(mesh.colors[i][c], 0.f, 1.f) * 255.f);
        put(&byte, 1);
      }
  }
  for (const auto& t : mesh.triangles) {
    unsigned char three = 3;
    put(&three, 1);
    int remapped[3] = {newIndex[size_t(t[0])], newIndex[size_t(t[1])], newIndex[size_t(t[2])]};
    put(remapped, 12);
  }
  writeFileAtomically(path, header + body);
}

std::vector<Eigen::Vector3f> computeVertexNormals(const TriangleMesh& mesh) {
  // In parallel with the bits of a serial loop: each thread owns a range of
  // vertices and adds, in triangle order, the triangles touching it, so every
  // vertex sums the same terms in the same order whatever the thread count.
  // The cross product's length is twice the area: area weighting for free.
  std::vector<Eigen::Vector3f> normals(mesh.positions.size());
  const size_t vertices = mesh.positions.size();
#pragma omp parallel
  {
    const size_t threads = size_t(omp_get_num_threads()), t = size_t(omp_get_thread_num());
    const size_t lo = vertices * t / threads, hi = vertices * (t + 1) / threads;
    for (size_t v = lo; v < hi; ++v) normals[v].setZero();
    for (const Eigen::Vector3i& tri : mesh.triangles) {
      const size_t a = size_t(tri[0]), b = size_t(tri[1]), c = size_t(tri[2]);
      const bool ina = a - lo < hi - lo, inb = b - lo < hi - lo, inc = c - lo < hi - lo;
      if (!(ina | inb | inc)) continue;
      const Eigen::Vector3f n = (mesh.positions[b] - mesh.positions[a]).cross(mesh.positions[c] - mesh.positions[a]);
      if (ina) normals[a] += n;
      if (inb) normals[b] += n;
      if (inc) normals[c] += n;
    }
    for (size_t v = lo; v < hi; ++v) normals[v] = unitVertexNormal(normals[v]);
  }
  return normals;
}

std::vector<Eigen::Vector3f> computeTriangleTangents(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3f> tangents(mesh.triangles.size(), Eigen::Vector3f::Zero());
  if (mesh.uvs.size() != mesh.positions.size()) return tangents;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& tri = mesh.triangles[i];
    // Solve [p02 p12] = dp/du d02.x + dp/dv d02.y (and so for d12) for dp/du.
    Eigen::Vector2f d02 = mesh.uvs[size_t(tri[0])] - mesh.uvs[size_t(tri[2])];
    Eigen::Vector2f d12 = mesh.uvs[size_t(tri[1])] - mesh.uvs[size_t(tri[2])];
    Eigen::Vector3f p02 = mesh.positions[size_t(tri[0])] - mesh.positions[size_t(tri[2])];
    Eigen::Vector3f p12 = mesh.positions[size_t(tri[1])] - mesh.positions[size_t(tri[2])];
    float det = d02.x() * d12.y() - d02.y() * d12.x();
    if (std::abs(det) > 1e-12f) tangents[i] = (d12.y() * p02 - d02.y() * p12) / det;
  }
  return tangents;
}

Eigen::AlignedBox3f boundingBox(const TriangleMesh& mesh) {
  Eigen::AlignedBox3f box;
  for (const auto& p : mesh.positions) box.extend(p);
  return box;
}

double surfaceArea(const TriangleMesh& mesh) {
  double area = 0;
  for (const auto& t : mesh.triangles) {
    Eigen::Vector3d a = mesh.positions[size_t(t[0])].cast<double>(), b = mesh.positions[size_t(t[1])].cast<double>(),
                    c = mesh.positions[size_t(t[2])].cast<double>();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

}  // namespace dome
