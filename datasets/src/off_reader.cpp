#include "dome/datasets/off_reader.h"

#include "dome/datasets/error.h"
#include "mesh_file_bytes.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace fs = std::filesystem;

namespace dome {
// Named, so that unity builds do not merge these helpers with mesh.cpp's or
// ply_reader.cpp's.
namespace off {
namespace {

// The file a line at a time, comments and blank lines left out.
class Lines {
 public:
  Lines(std::string_view bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  // The next line's tokens; false at the end of the file.
  bool next(std::vector<std::string_view>& tokens) {
    while (pos_ < bytes_.size()) {
      size_t end = bytes_.find('\n', pos_);
      if (end == std::string_view::npos) end = bytes_.size();
      std::string_view line = bytes_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++number_;
      line = line.substr(0, line.find('#'));
      tokens.clear();
      size_t i = 0;
      while (i < line.size()) {
        while (i < line.size() && isSpace(line[i])) ++i;
        const size_t start = i;
        while (i < line.size() && !isSpace(line[i])) ++i;
        if (i > start) tokens.push_back(line.substr(start, i - start));
      }
      if (!tokens.empty()) return true;
    }
    return false;
  }

  size_t remaining() const { return pos_ < bytes_.size() ? bytes_.size() - pos_ : 0; }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(name_ + ": line " + std::to_string(number_) + ": " + what);
  }

  double number(std::string_view token) const {
    double v = 0;
    const char* start = token.data() + (token.size() > 1 && token[0] == '+');
    auto [ptr, ec] = std::from_chars(start, token.data() + token.size(), v);
    if (ec != std::errc() || ptr != token.data() + token.size()) fail("bad number " + shown(token));
    return v;
  }

  uint64_t count(std::string_view token, const char* what) const {
    uint64_t v = 0;
    auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
    if (ec != std::errc() || ptr != token.data() + token.size() || v > uint64_t(std::numeric_limits<int32_t>::max()))
      fail(std::string("bad ") + what + " " + shown(token));
    return v;
  }

 private:
  static bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
  // A token in a message: short and printable whatever the file holds.
  static std::string shown(std::string_view token) {
    std::string out = "'";
    for (char c : token.substr(0, 40)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
    return out + (token.size() > 40 ? "...'" : "'");
  }

  std::string_view bytes_;
  const std::string& name_;
  size_t pos_ = 0, number_ = 0;
};

}  // namespace
}  // namespace off

TriangleMesh parseOff(std::string_view bytes, const std::string& name) {
  off::Lines lines(bytes, name);
  std::vector<std::string_view> t;
  if (!lines.next(t)) throw InputError(name + ": empty OFF file");
  const std::string_view keyword = t[0];
  bool normals = false, colours = false;
  if (keyword == "NOFF") normals = true;
  else if (keyword == "COFF") colours = true;
  else if (keyword == "CNOFF") colours = normals = true;
  else if (keyword != "OFF") throw InputError(name + ": not an OFF file (it does not start with OFF, NOFF, COFF or CNOFF)");
  // The counts may share the keyword's line.
  std::vector<std::string_view> counts(t.begin() + 1, t.end());
  if (counts.empty()) {
    if (!lines.next(t)) lines.fail("the file ends before the vertex and face counts");
    counts = t;
  }
  if (counts.size() < 2 || counts.size() > 3) lines.fail("expected the vertex, face and edge counts");
  const uint64_t vertexCount = lines.count(counts[0], "vertex count"), faceCount = lines.count(counts[1], "face count");
  // Each vertex takes at least "0 0 0\n", each face at least "0\n": a header
  // claiming more than the file can hold is refused before allocating.
  if (6 * vertexCount + 2 * faceCount > lines.remaining() + 1)
    lines.fail("truncated: " + std::to_string(vertexCount) + " vertices and " + std::to_string(faceCount) +
               " faces cannot fit in the " + std::to_string(lines.remaining()) + " bytes that follow");
  const size_t perVertex = 3 + (normals ? 3 : 0) + (colours ? 3 : 0);
  TriangleMesh mesh;
  mesh.positions.resize(size_t(vertexCount));
  if (normals) mesh.normals.resize(size_t(vertexCount));
  if (colours) mesh.colors.resize(size_t(vertexCount));
  for (size_t v = 0; v < vertexCount; ++v) {
    if (!lines.next(t)) lines.fail("the file ends after " + std::to_string(v) + " of " + std::to_string(vertexCount) + " vertices");
    if (t.size() < perVertex) lines.fail("vertex " + std::to_string(v) + " has " + std::to_string(t.size()) + " numbers, not " + std::to_string(perVertex));
    float f[9];
    for (size_t k = 0; k < perVertex; ++k) {
      f[k] = float(lines.number(t[k]));
      // Finite after the narrowing to float: 1e300 becomes inf.
      if (!std::isfinite(f[k])) lines.fail("vertex " + std::to_string(v) + " has a non-finite value");
    }
    mesh.positions[v] = Eigen::Vector3f(f[0], f[1], f[2]);
    if (normals) mesh.normals[v] = Eigen::Vector3f(f[3], f[4], f[5]);
    if (colours) {
      Eigen::Vector3f c(f[perVertex - 3], f[perVertex - 2], f[perVertex - 1]);
      mesh.colors[v] = c.maxCoeff() > 1 ? Eigen::Vector3f(c / 255.f) : c;  // 0..255 integers
    }
  }
  mesh.triangles.reserve(size_t(faceCount));
  for (size_t f = 0; f < faceCount; ++f) {
    if (!lines.next(t)) lines.fail("the file ends after " + std::to_string(f) + " of " + std::to_string(faceCount) + " faces");
    const uint64_t corners = lines.count(t[0], "corner count");
    if (t.size() < 1 + corners) lines.fail("face " + std::to_string(f) + " lists fewer than its " + std::to_string(corners) + " corners");
    std::vector<int> face(corners);
    for (size_t k = 0; k < corners; ++k) {
      const double index = lines.number(t[1 + k]);
      if (index < 0 || index >= double(vertexCount) || index != std::floor(index))
        lines.fail("face " + std::to_string(f) + " has vertex index " + std::string(t[1 + k]) + ", outside 0.." +
                   std::to_string(int64_t(vertexCount) - 1));
      face[k] = int(index);
    }
    // A polygon as a fan from its first corner; points and lines have no surface.
    for (size_t c = 2; c < face.size(); ++c) mesh.triangles.emplace_back(face[0], face[c - 1], face[c]);
  }
  return mesh;
}

TriangleMesh readOff(const fs::path& path) { return parseOff(readMeshFileBytes(path), path.string()); }

}  // namespace dome
