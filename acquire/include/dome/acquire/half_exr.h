// An uncompressed scanline OpenEXR file of half-float R, G, B, written band
// by band as the correction finishes its rows: each row goes straight into a
// band buffer laid out as the file's bytes, and a full band goes to disk in
// one write while it is still in cache. OpenImageIO's EXR writer (through
// OpenEXR's frame buffers) costs more than the correction itself at this
// size. With no compression the format is a header, an offset table and one
// chunk per scanline (y, byte count, then the B, G and R halves of the line:
// channels in name order), which is all this writes.
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace dome::acquire {

class HalfExrWriter {
 public:
  HalfExrWriter() = default;
  HalfExrWriter(const HalfExrWriter&) = delete;
  HalfExrWriter& operator=(const HalfExrWriter&) = delete;
  ~HalfExrWriter();  // an unfinished file is removed

  // Start `path` (parent folders are created) under a temporary name; rows
  // then come in order 0 .. height - 1. Throws std::runtime_error naming the file.
  void open(const std::filesystem::path& path, int width, int height, int bandRows = 32);
  // The `width` halves of channel `channel` (0 R, 1 G, 2 B) of row y, which
  // must be in the band being filled (y >= every row already finished).
  uint16_t* row(int y, int channel);
  // Row y is complete; a full band is written.
  void finishRow(int y);
  // Write what is left and rename the file into place (every row must be finished).
  void commit();
  // Remove the unfinished file.
  void abandon();

 private:
  void writeBytes(const unsigned char* data, size_t size);
  void flushBand();
  std::filesystem::path path_, partial_;
  int fd_ = -1;
  int width_ = 0, height_ = 0, bandRows_ = 0, bandStart_ = 0, finished_ = 0;
  size_t chunkBytes_ = 0;
  // The band's chunks; 2 spare bytes in front keep the halves 2-byte aligned
  // whatever the header's length.
  std::vector<unsigned char> band_;
};

}  // namespace dome::acquire
