// A strict PLY reader for input that may be hostile (truncated, fuzzed or
// lying in its header): ascii and binary of either byte order. The header is
// checked line by line, the element counts it claims against the bytes that
// follow before anything is allocated, every face index against the vertex
// count and every coordinate for finiteness. Any fault is an InputError of one
// line naming the file; nothing is guessed.
#pragma once
#include "dome/datasets/mesh.h"

#include <filesystem>
#include <string>
#include <string_view>

namespace dome {

// Vertex x, y, z (any numeric type) and, when the vertex element has all of a
// group, normals (nx ny nz), uvs (u v, s t, texture_u texture_v or
// texture_s texture_t) and colours (red green blue, r g b or diffuse_red ...;
// integer channels scaled to [0, 1]). Faces are the "vertex_indices" (or
// "vertex_index") lists of the "face" element: polygons become fans, faces of
// fewer than 3 corners carry no surface and are left out. Other elements and
// properties are read past. Vertices are kept as they are in the file (no
// merging), faces in file order.
TriangleMesh readPly(const std::filesystem::path& path);
// The same from bytes in memory; `name` is what messages call the source.
TriangleMesh parsePly(std::string_view bytes, const std::string& name);

}  // namespace dome
