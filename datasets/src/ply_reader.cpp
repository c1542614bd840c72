#include "dome/datasets/ply_reader.h"

#include "dome/datasets/error.h"
#include "mesh_file_bytes.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace fs = std::filesystem;

namespace dome {
// A named namespace around the helpers: unity builds put this file in one
// translation unit with mesh.cpp, whose anonymous namespace would clash.
namespace ply {
namespace {

enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };
enum class Format { Ascii, BinaryLittle, BinaryBig };

struct Property {
  std::string name;
  Type type = Type::Float32;  // of the value, or of each item of a list
  bool list = false;
  Type countType = Type::UInt8;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
};

struct Header {
  Format format = Format::Ascii;
  std::vector<Element> elements;
  size_t bodyOffset = 0;
};

// The largest count of anything we index with int.
constexpr uint64_t kMaxCount = uint64_t(std::numeric_limits<int32_t>::max());

// Header text quoted in a message: short and on one line whatever the file holds.
std::string quote(std::string_view text) {
  std::string out = "'";
  for (char c : text.substr(0, 40)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (text.size() > 40) out += "...";
  return out + "'";
}

class Failure {
 public:
  explicit Failure(const std::string& name) : name_(name) {}
  [[noreturn]] void operator()(const std::string& what) const { throw InputError(name_ + ": " + what); }

 private:
  const std::string& name_;
};

bool typeFromName(std::string_view name, Type& type) {
  static const std::pair<const char*, Type> names[] = {
      {"char", Type::Int8},     {"int8", Type::Int8},       {"uchar", Type::UInt8},   {"uint8", Type::UInt8},
      {"short", Type::Int16},   {"int16", Type::Int16},     {"ushort", Type::UInt16}, {"uint16", Type::UInt16},
      {"int", Type::Int32},     {"int32", Type::Int32},     {"uint", Type::UInt32},   {"uint32", Type::UInt32},
      {"float", Type::Float32}, {"float32", Type::Float32}, {"double", Type::Float64}, {"float64", Type::Float64}};
  for (const auto& [n, t] : names)
    if (name == n) return type = t, true;
  return false;
}

size_t typeSize(Type t) {
  switch (t) {
    case Type::Int8: case Type::UInt8: return 1;
    case Type::Int16: case Type::UInt16: return 2;
    case Type::Int32: case Type::UInt32: case Type::Float32: return 4;
    case Type::Float64: return 8;
  }
  return 0;
}

bool isInteger(Type t) { return t != Type::Float32 && t != Type::Float64; }

// The full range of an integer type, for ascii values and colour scaling.
double typeMin(Type t) {
  switch (t) {
    case Type::Int8: return -128;
    case Type::Int16: return -32768;
    case Type::Int32: return -2147483648.0;
    default: return 0;
  }
}
double typeMax(Type t) {
  switch (t) {
    case Type::Int8: return 127;
    case Type::UInt8: return 255;
    case Type::Int16: return 32767;
    case Type::UInt16: return 65535;
    case Type::Int32: return 2147483647.0;
    case Type::UInt32: return 4294967295.0;
    default: return 1;  // float channels are already in [0, 1]
  }
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

Header parseHeader(std::string_view bytes, const Failure& fail) {
  Header h;
  size_t pos = 0;
  bool formatSeen = false, first = true;
  for (;;) {
    size_t end = bytes.find('\n', pos);
    // No end_header before the end of the file: a truncated or foreign file.
    if (end == std::string_view::npos) fail(first ? "not a PLY file (no header line)" : "PLY header has no end_header");
    std::string_view line = bytes.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    if (first) {
      if (line != "ply") fail("not a PLY file (it does not start with 'ply')");
      first = false;
      continue;
    }
    std::vector<std::string_view> w = words(line);
    if (w.empty()) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      if (w.size() != 1) fail("bad header line " + quote(line));
      break;
    }
    if (w[0] == "format") {
      if (formatSeen || w.size() != 3 || w[2] != "1.0") fail("bad format line " + quote(line));
      if (w[1] == "ascii") h.format = Format::Ascii;
      else if (w[1] == "binary_little_endian") h.format = Format::BinaryLittle;
      else if (w[1] == "binary_big_endian") h.format = Format::BinaryBig;
      else fail("unknown PLY format " + quote(w[1]));
      formatSeen = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) fail("bad element line " + quote(line));
      Element e;
      e.name = std::string(w[1]);
      for (const Element& other : h.elements)
        if (other.name == e.name) fail("element " + quote(e.name) + " declared twice");
      auto [ptr, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || ptr != w[2].data() + w[2].size()) fail("bad element count " + quote(w[2]));
      if (e.count > kMaxCount) fail("element " + quote(e.name) + " claims " + std::string(w[2]) + " items, more than can be indexed");
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty()) fail("property before any element: " + quote(line));
      Property p;
      p.list = w.size() == 5 && w[1] == "list";
      const bool ok = p.list ? typeFromName(w[2], p.countType) && isInteger(p.countType) && typeFromName(w[3], p.type)
                             : w.size() == 3 && typeFromName(w[1], p.type);
      if (!ok) fail("bad property line " + quote(line));
      p.name = std::string(w.back());
      for (const Property& other : h.elements.back().properties)
        if (other.name == p.name) fail("property " + quote(p.name) + " declared twice");
      h.elements.back().properties.push_back(std::move(p));
    } else {
      fail("unknown PLY header line " + quote(line));
    }
  }
  if (!formatSeen) fail("PLY header has no format line");
  for (const Element& e : h.elements)
    if (e.count > 0 && e.properties.empty()) fail("element " + quote(e.name) + " has no properties");
  h.bodyOffset = pos;
  return h;
}

// The fewest body bytes an element can take: its scalars and list counts in
// binary, a character and a separator per value in ascii. Counted against the
// file before any allocation, so a header claiming 10^9 faces is refused at once.
uint64_t minimumBytes(const Element& e, Format format) {
  uint64_t each = 0;
  for (const Property& p : e.properties)
    each += format == Format::Ascii ? 2 : typeSize(p.list ? p.countType : p.type);
  return e.count * each;  // count <= 2^31 and each <= 8 * properties: no overflow
}

// Reads the body one value at a time; every read checks what is left.
class Body {
 public:
  Body(std::string_view bytes, Format format, const Failure& fail) : bytes_(bytes), format_(format), fail_(fail) {}

  size_t remaining() const { return bytes_.size() - pos_; }

  double value(Type t, const char* what) {
    return format_ == Format::Ascii ? asciiValue(t, what) : binaryValue(t, what);
  }

  // Binary elements without lists are read past in one step.
  void skip(uint64_t bytes, const char* what) {
    if (bytes > remaining()) truncated(what);
    pos_ += size_t(bytes);
  }

  [[noreturn]] void truncated(const char* what) const { fail_(std::string("file ends inside the ") + what + " data (truncated?)"); }

 private:
  double binaryValue(Type t, const char* what) {
    const size_t size = typeSize(t);
    if (size > remaining()) truncated(what);
    unsigned char b[8];
    std::memcpy(b, bytes_.data() + pos_, size);
    pos_ += size;
    const bool little = format_ == Format::BinaryLittle;
    uint64_t bits = 0;
    for (size_t i = 0; i < size; ++i) bits |= uint64_t(b[little ? i : size - 1 - i]) << (8 * i);
    switch (t) {
      case Type::Int8: return double(int8_t(uint8_t(bits)));
      case Type::UInt8: return double(uint8_t(bits));
      case Type::Int16: return double(int16_t(uint16_t(bits)));
      case Type::UInt16: return double(uint16_t(bits));
      case Type::Int32: return double(int32_t(uint32_t(bits)));
      case Type::UInt32: return double(uint32_t(bits));
      case Type::Float32: {
        uint32_t u = uint32_t(bits);
        float f;
        std::memcpy(&f, &u, 4);
        return double(f);
      }
      case Type::Float64: {
        double d;
        std::memcpy(&d, &bits, 8);
        return d;
      }
    }
    return 0;
  }

  double asciiValue(Type t, const char* what) {
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) ++pos_;
    if (pos_ == bytes_.size()) truncated(what);
    const char* start = bytes_.data() + pos_;
    size_t end = pos_;
    while (end < bytes_.size() && !std::isspace(static_cast<unsigned char>(bytes_[end]))) ++end;
    const char* stop = bytes_.data() + end;
    double v = 0;
    // from_chars refuses the leading '+' some writers put before positive numbers.
    auto [ptr, ec] = std::from_chars(start + (*start == '+' && stop - start > 1), stop, v);
    if (ec != std::errc() || ptr != stop)
      fail_(std::string("bad number ") + quote(std::string_view(start, size_t(stop - start))) + " in the " + what + " data");
    pos_ = end;
    if (isInteger(t) && (v != std::floor(v) || v < typeMin(t) || v > typeMax(t)))
      fail_(std::string("value ") + quote(std::string_view(start, size_t(stop - start))) + " in the " + what +
            " data does not fit its integer type");
    return v;
  }

  std::string_view bytes_;
  size_t pos_ = 0;
  Format format_;
  const Failure& fail_;
};

// A list's length, checked against what is left so a wild count cannot make
// us read (or allocate) past the file.
uint64_t listLength(Body& body, const Property& p, Format format, const char* what, const Failure& fail) {
  double n = body.value(p.countType, what);
  if (n < 0) fail(std::string("negative list length in the ") + what + " data");
  const uint64_t length = uint64_t(n);
  const uint64_t itemBytes = format == Format::Ascii ? 1 : typeSize(p.type);
  if (length * itemBytes > body.remaining()) body.truncated(what);
  return length;
}

void skipElement(Body& body, const Element& e, Format format, const Failure& fail) {
  const bool hasList = std::any_of(e.properties.begin(), e.properties.end(), [](const Property& p) { return p.list; });
  if (format != Format::Ascii && !hasList) return body.skip(minimumBytes(e, format), e.name.c_str());
  for (uint64_t i = 0; i < e.count; ++i)
    for (const Property& p : e.properties) {
      const uint64_t n = p.list ? listLength(body, p, format, e.name.c_str(), fail) : 1;
      if (format != Format::Ascii) {
        body.skip(n * typeSize(p.type), e.name.c_str());
      } else {
        for (uint64_t k = 0; k < n; ++k) body.value(p.type, e.name.c_str());
      }
    }
}

// Index of the property called one of `names` (a scalar), or -1.
int scalarIndex(const Element& e, std::initializer_list<const char*> names) {
  for (size_t i = 0; i < e.properties.size(); ++i)
    for (const char* n : names)
      if (e.properties[i].name == n && !e.properties[i].list) return int(i);
  return -1;
}

// The first of several spellings of a group (uv, colour) whose members are all present.
bool findGroup(const Element& e, std::initializer_list<std::initializer_list<const char*>> spellings, int* out, int size) {
  for (const auto& names : spellings) {
    int k = 0;
    for (const char* n : names) out[k++] = scalarIndex(e, {n});
    if (std::all_of(out, out + size, [](int i) { return i >= 0; })) return true;
  }
  return false;
}

void readVertices(Body& body, const Element& e, Format format, TriangleMesh& mesh, const Failure& fail) {
  int xyz[3], n[3], uv[2], rgb[3];
  if (!findGroup(e, {{"x", "y", "z"}}, xyz, 3)) fail("vertex element has no x, y and z");
  const bool hasN = findGroup(e, {{"nx", "ny", "nz"}}, n, 3);
  const bool hasUv = findGroup(e, {{"u", "v"}, {"s", "t"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}}, uv, 2);
  const bool hasC = findGroup(e, {{"red", "green", "blue"}, {"r", "g", "b"}, {"diffuse_red", "diffuse_green", "diffuse_blue"}}, rgb, 3);
  const size_t count = size_t(e.count);
  mesh.positions.resize(count);
  if (hasN) mesh.normals.resize(count);
  if (hasUv) mesh.uvs.resize(count);
  if (hasC) mesh.colors.resize(count);
  std::vector<double> v(e.properties.size());
  for (size_t i = 0; i < count; ++i) {
    for (size_t k = 0; k < e.properties.size(); ++k) {
      const Property& p = e.properties[k];
      if (!p.list) {
        v[k] = body.value(p.type, "vertex");
        continue;
      }
      const uint64_t items = listLength(body, p, format, "vertex", fail);
      for (uint64_t j = 0; j < items; ++j) body.value(p.type, "vertex");
    }
    // Finite after the narrowing to float too: a double of 1e300 becomes inf.
    auto finite = [&](const float* f, int size, const char* what) {
      for (int c = 0; c < size; ++c)
        if (!std::isfinite(f[c])) fail("vertex " + std::to_string(i) + " has a non-finite " + what);
    };
    mesh.positions[i] = Eigen::Vector3f(float(v[size_t(xyz[0])]), float(v[size_t(xyz[1])]), float(v[size_t(xyz[2])]));
    finite(mesh.positions[i].data(), 3, "coordinate");
    if (hasN) {
      mesh.normals[i] = Eigen::Vector3f(float(v[size_t(n[0])]), float(v[size_t(n[1])]), float(v[size_t(n[2])]));
      finite(mesh.normals[i].data(), 3, "normal");
    }
    if (hasUv) {
      mesh.uvs[i] = Eigen::Vector2f(float(v[size_t(uv[0])]), float(v[size_t(uv[1])]));
      finite(mesh.uvs[i].data(), 2, "uv");
    }
    if (hasC) {
      for (int c = 0; c < 3; ++c)
        mesh.colors[i][c] = float(v[size_t(rgb[c])] / typeMax(e.properties[size_t(rgb[c])].type));
      finite(mesh.colors[i].data(), 3, "colour");
    }
  }
}

void readFaces(Body& body, const Element& e, Format format, uint64_t vertexCount, TriangleMesh& mesh,
               const Failure& fail) {
  int corners = -1;
  for (size_t i = 0; i < e.properties.size(); ++i)
    if (e.properties[i].list && (e.properties[i].name == "vertex_indices" || e.properties[i].name == "vertex_index"))
      corners = int(i);
  if (corners < 0) fail("face element has no vertex_indices list");
  if (!isInteger(e.properties[size_t(corners)].type)) fail("face vertex_indices are not of an integer type");
  mesh.triangles.reserve(size_t(e.count));
  std::vector<int> face;
  for (uint64_t f = 0; f < e.count; ++f) {
    for (size_t k = 0; k < e.properties.size(); ++k) {
      const Property& p = e.properties[k];
      const uint64_t items = p.list ? listLength(body, p, format, "face", fail) : 1;
      if (int(k) != corners) {
        for (uint64_t j = 0; j < items; ++j) body.value(p.type, "face");
        continue;
      }
      face.clear();
      for (uint64_t j = 0; j < items; ++j) {
        const double index = body.value(p.type, "face");
        if (index < 0 || index >= double(vertexCount))
          fail("face " + std::to_string(f) + " has vertex index " + std::to_string(int64_t(index)) + ", outside 0.." +
               std::to_string(int64_t(vertexCount) - 1));
        face.push_back(int(index));
      }
    }
    // A polygon as a fan from its first corner; points and lines have no surface.
    for (size_t c = 2; c < face.size(); ++c) mesh.triangles.emplace_back(face[0], face[c - 1], face[c]);
  }
}

}  // namespace
}  // namespace ply

TriangleMesh parsePly(std::string_view bytes, const std::string& name) {
  using namespace ply;
  const Failure fail(name);
  const Header header = parseHeader(bytes, fail);
  Body body(bytes.substr(header.bodyOffset), header.format, fail);
  uint64_t needed = 0, vertexCount = 0;
  bool hasVertex = false;
  for (const Element& e : header.elements) {
    needed += minimumBytes(e, header.format);
    if (e.name == "vertex") vertexCount = e.count, hasVertex = true;
  }
  // The last ascii value needs no separator after it.
  const uint64_t slack = header.format == Format::Ascii ? 1 : 0;
  if (needed > body.remaining() + slack)
    fail("truncated: the header's element counts need at least " + std::to_string(needed) + " bytes of data, the file has " +
         std::to_string(body.remaining()));
  if (!hasVertex) fail("PLY header has no vertex element");
  TriangleMesh mesh;
  for (const Element& e : header.elements) {
    if (e.name == "vertex") readVertices(body, e, header.format, mesh, fail);
    else if (e.name == "face") readFaces(body, e, header.format, vertexCount, mesh, fail);
    else skipElement(body, e, header.format, fail);
  }
  return mesh;
}

TriangleMesh readPly(const fs::path& path) { return parsePly(readMeshFileBytes(path), path.string()); }

}  // namespace dome
