// SHA-256 (FIPS 180-4) of a byte string, as 64 lower-case hex digits: the
// manifest's per-image checksum, comparable with `sha256sum`.
#pragma once
#include <filesystem>
#include <string>

namespace dome::acquire {

std::string sha256Hex(const std::string& bytes);
std::string sha256File(const std::filesystem::path& path);

}  // namespace dome::acquire
