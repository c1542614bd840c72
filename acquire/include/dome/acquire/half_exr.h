// An uncompressed scanline OpenEXR file of half-float R, G, B assembled in
// memory, so the correction writes each output row straight into the file's
// bytes and the file goes to disk in one write. OpenImageIO's EXR writer
// (through OpenEXR's frame buffers) costs more than the correction itself at
// this size; with no compression the format is a header, an offset table and
// one chunk per scanline (y, byte count, then the B, G and R halves of the
// line: channels in name order), which is all this writes.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace dome::acquire {

class HalfExrImage {
 public:
  // Lay out a width x height image (the pixels are left as they were).
  void reset(int width, int height);
  int width() const { return width_; }
  int height() const { return height_; }
  // The `width` halves of channel `channel` (0 R, 1 G, 2 B) of row y.
  uint16_t* row(int y, int channel);
  // The file's bytes.
  const unsigned char* data() const { return bytes_.data() + shift_; }
  size_t size() const { return size_; }
  // Write under a temporary name in the same folder and rename into place
  // (creates parent folders); throws std::runtime_error naming the file.
  void write(const std::filesystem::path& path) const;

 private:
  int width_ = 0, height_ = 0;
  size_t pixelsStart_ = 0, size_ = 0;
  // One spare byte in front keeps the halves 2-byte aligned in memory
  // whatever the header's length.
  size_t shift_ = 0;
  std::vector<unsigned char> bytes_;
};

}  // namespace dome::acquire
