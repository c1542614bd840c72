// A strict OFF reader (Geomview's "object file format"), for the same reason
// as ply_reader.h: assimp clamped a face index past the vertex count to the
// last vertex without a word, and took minutes over a header claiming 10^9
// faces. Counts are checked against the file length before allocation,
// indices against the vertex count and coordinates for finiteness; any fault
// is an InputError of one line naming the file and line.
#pragma once
#include "dome/datasets/mesh.h"

#include <filesystem>
#include <string>
#include <string_view>

namespace dome {

// Keywords OFF, NOFF (a normal after each position), COFF (a colour after
// it: r g b [a], floats in [0, 1] or, where one exceeds 1, 0..255) and CNOFF;
// the counts may follow the keyword on its line; '#' starts a comment.
// Polygons become fans; faces of fewer than 3 corners are left out; tokens
// after a face's indices (its colour) are read past. Vertices as in the file.
TriangleMesh readOff(const std::filesystem::path& path);
// The same from bytes in memory; `name` is what messages call the source.
TriangleMesh parseOff(std::string_view bytes, const std::string& name);

}  // namespace dome
