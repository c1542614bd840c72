#include "dome/datasets/atomic_file.h"

#include "dome/datasets/error.h"

#include <atomic>
#include <fstream>
#include <sstream>
#include <system_error>
#include <unistd.h>

namespace fs = std::filesystem;

namespace dome {

fs::path partialPathFor(const fs::path& destination) {
  static std::atomic<unsigned> counter{0};
  std::string name = "." + destination.stem().string() + ".partial-" + std::to_string(getpid()) + "-" +
                     std::to_string(counter++) + destination.extension().string();
  return destination.parent_path() / name;
}

void commitPartial(const fs::path& partial, const fs::path& destination) {
  std::error_code error;
  fs::rename(partial, destination, error);
  if (error) {
    fs::remove(partial, error);
    throw std::runtime_error("cannot rename into place: " + destination.string());
  }
}

void writeFileAtomically(const fs::path& destination, const std::string& contents) {
  if (destination.has_parent_path()) fs::create_directories(destination.parent_path());
  fs::path partial = partialPathFor(destination);
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + partial.string());
    out.write(contents.data(), std::streamsize(contents.size()));
    out.flush();
    if (!out) {
      std::error_code ignored;
      fs::remove(partial, ignored);
      throw std::runtime_error("write failed: " + destination.string());
    }
  }
  commitPartial(partial, destination);
}

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace dome
