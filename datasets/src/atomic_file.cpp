#include "dome/datasets/atomic_file.h"

#include "dome/datasets/error.h"

#include <atomic>
#include <fstream>
#include <sstream>
#include <system_error>
#include <fcntl.h>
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

namespace {

// The contents written to a partial file beside `destination`, for the
// caller to commit; the partial is removed when the write fails.
fs::path writePartial(const fs::path& destination, const std::string& contents) {
  if (destination.has_parent_path()) fs::create_directories(destination.parent_path());
  fs::path partial = partialPathFor(destination);
  std::ofstream out(partial, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + partial.string());
  out.write(contents.data(), std::streamsize(contents.size()));
  out.flush();
  if (!out) {
    out.close();
    std::error_code ignored;
    fs::remove(partial, ignored);
    throw std::runtime_error("write failed: " + destination.string());
  }
  return partial;
}

void syncPath(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(path.string() + ": cannot open to sync");
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  if (!ok) throw std::runtime_error(path.string() + ": fsync failed");
}

}  // namespace

void writeFileAtomically(const fs::path& destination, const std::string& contents) {
  commitPartial(writePartial(destination, contents), destination);
}

void commitPartialDurably(const fs::path& partial, const fs::path& destination) {
  try {
    syncPath(partial, O_RDONLY);
  } catch (...) {
    std::error_code ignored;
    fs::remove(partial, ignored);
    throw;
  }
  commitPartial(partial, destination);
  const fs::path folder = destination.has_parent_path() ? destination.parent_path() : fs::path(".");
  syncPath(folder, O_RDONLY | O_DIRECTORY);
}

void writeFileDurably(const fs::path& destination, const std::string& contents) {
  commitPartialDurably(writePartial(destination, contents), destination);
}

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace dome
