// The whole of a mesh file, for the strict PLY and OFF readers (which parse
// bytes in memory, so that their counts can be checked against the length).
#pragma once
#include "dome/datasets/error.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace dome {

inline std::string readMeshFileBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (!in || ec || std::filesystem::is_directory(path)) throw InputError(path.string() + ": cannot read mesh file");
  std::string bytes(size_t(size), '\0');
  if (!in.read(bytes.data(), std::streamsize(size))) throw InputError(path.string() + ": cannot read mesh file");
  return bytes;
}

}  // namespace dome
