// Whether a downloaded file is a complete image of the expected size: the
// capture run decodes every download before it commits it, so a transfer
// error is caught and the file fetched again.
#pragma once
#include <filesystem>
#include <stdexcept>
#include <string>

namespace dome::acquire {

class CorruptImage : public std::runtime_error {
 public:
  explicit CorruptImage(const std::string& what) : std::runtime_error(what) {}
};

// "" when the file decodes fully (through OpenImageIO) to width x height
// (0: any size); otherwise what is wrong.
std::string imageProblem(const std::filesystem::path& path, int width = 0, int height = 0);

}  // namespace dome::acquire
