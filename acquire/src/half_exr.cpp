#include "dome/acquire/half_exr.h"

#include "dome/datasets/atomic_file.h"

#include <algorithm>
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
  void u64(uint64_t v) {
    for (int i = 0; i < 8; ++i) u8(static_cast<unsigned>(v >> (8 * i)) & 0xff);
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

void storeI32(unsigned char* p, int32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<unsigned char>(static_cast<uint32_t>(v) >> (8 * i));
}

}  // namespace

HalfExrWriter::~HalfExrWriter() { abandon(); }

void HalfExrWriter::abandon() {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
  std::error_code ignored;
  fs::remove(partial_, ignored);
}

void HalfExrWriter::writeBytes(const unsigned char* data, size_t size) {
  while (size > 0) {
    ssize_t n = ::write(fd_, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      std::string reason = n < 0 ? std::strerror(errno) : "nothing written";
      abandon();
      throw std::runtime_error(path_.string() + ": cannot write image: " + reason);
    }
    data += n;
    size -= size_t(n);
  }
}

void HalfExrWriter::open(const fs::path& path, int width, int height, int bandRows) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("HalfExrWriter: empty image");
  abandon();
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
  // The offset table: chunks follow one another after it.
  const size_t lineBytes = size_t(width) * 3 * 2;
  chunkBytes_ = 8 + lineBytes;
  const size_t pixelsStart = h.out.size() + size_t(height) * 8;
  for (int y = 0; y < height; ++y) h.u64(pixelsStart + size_t(y) * chunkBytes_);

  path_ = path;
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  partial_ = partialPathFor(path);
  fd_ = ::open(partial_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path.string() + ": cannot write image: " + std::strerror(errno));
  width_ = width, height_ = height, bandRows_ = std::max(1, bandRows), bandStart_ = 0, finished_ = 0;
  band_.resize(size_t(bandRows_) * chunkBytes_);
  writeBytes(h.out.data(), h.out.size());
}

uint16_t* HalfExrWriter::row(int y, int channel) {
  if (fd_ < 0 || y < bandStart_ || y >= bandStart_ + bandRows_ || y >= height_)
    throw std::logic_error("HalfExrWriter: row out of order");
  const size_t chunk = size_t(y - bandStart_) * chunkBytes_;  // chunks are 8 + 6 w bytes: halves stay 2-byte aligned
  const int plane = 2 - channel;  // B, G, R in the file
  return reinterpret_cast<uint16_t*>(band_.data() + chunk + 8 + size_t(plane) * size_t(width_) * 2);
}

void HalfExrWriter::flushBand() {
  const int rows = finished_ - bandStart_;
  if (rows <= 0) return;
  for (int i = 0; i < rows; ++i) {
    unsigned char* chunk = band_.data() + size_t(i) * chunkBytes_;
    storeI32(chunk, bandStart_ + i);
    storeI32(chunk + 4, int32_t(chunkBytes_ - 8));
  }
  writeBytes(band_.data(), size_t(rows) * chunkBytes_);
  bandStart_ = finished_;
}

void HalfExrWriter::finishRow(int y) {
  if (fd_ < 0 || y != finished_) throw std::logic_error("HalfExrWriter: rows must be finished in order");
  ++finished_;
  if (finished_ - bandStart_ == bandRows_) flushBand();
}

void HalfExrWriter::commit() {
  if (fd_ < 0 || finished_ != height_) throw std::logic_error("HalfExrWriter: commit before every row is finished");
  flushBand();
  int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    std::string reason = std::strerror(errno);
    std::error_code ignored;
    fs::remove(partial_, ignored);
    throw std::runtime_error(path_.string() + ": cannot write image: " + reason);
  }
  commitPartial(partial_, path_);
}

}  // namespace dome::acquire
