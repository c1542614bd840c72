#include "dome/acquire/half_exr.h"

#include "dome/datasets/atomic_file.h"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <stdexcept>
#include <string>
#include <unistd.h>

namespace fs = std::filesystem;

namespace dome::acquire {

namespace {

// Little-endian fields of the OpenEXR header.
struct HeaderBytes {
  std::vector<unsigned char> out;
  void u8(unsigned v) { out.push_back(static_cast<unsigned char>(v)); }
  void i32(int32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<uint32_t>(v) >> (8 * i) & 0xff);
  }
  void f32(float v) {
    int32_t bits;
    std::memcpy(&bits, &v, 4);
    i32(bits);
  }
  void text(const char* s) { out.insert(out.end(), s, s + std::strlen(s) + 1); }  // with its terminating 0
  void attribute(const char* name, const char* type, int32_t size) {
    text(name);
    text(type);
    i32(size);
  }
};

void storeU64(unsigned char* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}
void storeI32(unsigned char* p, int32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<unsigned char>(static_cast<uint32_t>(v) >> (8 * i));
}

}  // namespace

void HalfExrImage::reset(int width, int height) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("HalfExrImage: empty image");
  HeaderBytes h;
  h.i32(20000630);  // magic
  h.i32(2);         // version 2: single-part scanline file, short names
  h.attribute("channels", "chlist", 3 * 18 + 1);
  for (const char* name : {"B", "G", "R"}) {
    h.text(name);
    h.i32(1);  // HALF
    h.u8(0);   // pLinear
    h.u8(0), h.u8(0), h.u8(0);
    h.i32(1), h.i32(1);  // x and y sampling
  }
  h.u8(0);
  h.attribute("compression", "compression", 1);
  h.u8(0);  // NO_COMPRESSION: one scanline per chunk
  for (const char* window : {"dataWindow", "displayWindow"}) {
    h.attribute(window, "box2i", 16);
    h.i32(0), h.i32(0), h.i32(width - 1), h.i32(height - 1);
  }
  h.attribute("lineOrder", "lineOrder", 1);
  h.u8(0);  // INCREASING_Y
  h.attribute("pixelAspectRatio", "float", 4);
  h.f32(1.f);
  h.attribute("screenWindowCenter", "v2f", 8);
  h.f32(0.f), h.f32(0.f);
  h.attribute("screenWindowWidth", "float", 4);
  h.f32(1.f);
  h.u8(0);  // end of header

  const size_t lineBytes = size_t(width) * 3 * 2, chunkBytes = 8 + lineBytes;
  const size_t tableStart = h.out.size();
  pixelsStart_ = tableStart + size_t(height) * 8;
  size_ = pixelsStart_ + size_t(height) * chunkBytes;
  shift_ = pixelsStart_ % 2;  // chunk starts, and so every row, then lie at even addresses
  width_ = width;
  height_ = height;
  bytes_.resize(shift_ + size_);
  unsigned char* file = bytes_.data() + shift_;
  std::memcpy(file, h.out.data(), h.out.size());
  for (int y = 0; y < height; ++y) {
    const size_t chunk = pixelsStart_ + size_t(y) * chunkBytes;
    storeU64(file + tableStart + size_t(y) * 8, chunk);
    storeI32(file + chunk, y);
    storeI32(file + chunk + 4, int32_t(lineBytes));
  }
}

uint16_t* HalfExrImage::row(int y, int channel) {
  const size_t chunk = pixelsStart_ + size_t(y) * (8 + size_t(width_) * 6);
  const int plane = 2 - channel;  // B, G, R in the file
  return reinterpret_cast<uint16_t*>(bytes_.data() + shift_ + chunk + 8 + size_t(plane) * size_t(width_) * 2);
}

void HalfExrImage::write(const fs::path& path) const {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  const fs::path partial = partialPathFor(path);
  auto fail = [&](const char* what) {
    std::string reason = std::strerror(errno);
    std::error_code ignored;
    fs::remove(partial, ignored);
    throw std::runtime_error(path.string() + ": cannot " + what + ": " + reason);
  };
  int fd = ::open(partial.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("create the file");
  const unsigned char* p = data();
  size_t left = size_;
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      int saved = errno;
      ::close(fd);
      errno = saved;
      fail("write");
    }
    p += n;
    left -= size_t(n);
  }
  if (::close(fd) != 0) fail("write");
  commitPartial(partial, path);
}

}  // namespace dome::acquire
