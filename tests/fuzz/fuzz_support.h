// Shared by the fuzz targets: a scratch folder per process for readers that
// take a path, the one exception a reader may end with, and the promises a
// mesh reader makes about what it returns.
#pragma once
#include "dome/datasets/error.h"
#include "dome/datasets/mesh.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

namespace dome::fuzz {

// A folder made once per process (under TMPDIR) and removed at exit, so
// that millions of inputs do not leave millions of files behind.
inline const std::filesystem::path& scratchFolder() {
  struct Folder {
    std::filesystem::path path;
    Folder() {
      std::string pattern = (std::filesystem::temp_directory_path() / "dome-fuzz-XXXXXX").string();
      if (!mkdtemp(pattern.data())) {
        std::perror("dome fuzz: mkdtemp");
        std::abort();
      }
      path = pattern;
    }
    ~Folder() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static Folder folder;
  return folder.path;
}

inline std::string_view asText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

inline void writeFile(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "dome fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
}

// A broken promise of a reader is a finding like a crash: abort, so that
// libFuzzer keeps the input.
[[noreturn]] inline void broken(const char* what) {
  std::fprintf(stderr, "dome fuzz: %s\n", what);
  std::abort();
}

// Runs `read`; an InputError is the documented answer to bad input, anything
// else thrown escapes and ends the run (libFuzzer reports the abort).
// DOME_FUZZ_VERBOSE=1 prints the messages (to see why a seed is refused).
template <class Read>
void expectOnlyInputError(Read&& read) {
  static const bool verbose = std::getenv("DOME_FUZZ_VERBOSE") != nullptr;
  try {
    read();
  } catch (const InputError& e) {
    if (verbose) std::fprintf(stderr, "InputError: %s\n", e.what());
  }
}

// What every mesh reader promises (mesh.h, ply_reader.h, off_reader.h).
inline void checkMesh(const TriangleMesh& mesh) {
  const auto n = int64_t(mesh.positions.size());
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= n) broken("face index outside the vertices");
  for (const auto& p : mesh.positions)
    if (!p.allFinite()) broken("non-finite vertex position");
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size()) broken("normals not per vertex");
  if (!mesh.uvs.empty() && mesh.uvs.size() != mesh.positions.size()) broken("uvs not per vertex");
  if (!mesh.colors.empty() && mesh.colors.size() != mesh.positions.size()) broken("colours not per vertex");
  for (const auto& v : mesh.normals)
    if (!v.allFinite()) broken("non-finite normal");
  for (const auto& v : mesh.uvs)
    if (!v.allFinite()) broken("non-finite uv");
  for (const auto& v : mesh.colors)
    if (!v.allFinite()) broken("non-finite colour");
}

}  // namespace dome::fuzz
