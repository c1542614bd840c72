// JPEG decoding straight through libjpeg-turbo's TurboJPEG API into the
// 4-bytes-per-pixel RGBX layout the correction's vector resampler reads (one
// aligned 32-bit load per pixel). OpenImageIO decodes JPEGs with the same
// library; going direct saves its scanline copies and conversions, and the
// accurate mode gives OpenImageIO's bytes exactly (the tests check this).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dome::acquire {

// Accurate: libjpeg's integer DCT and fancy (smooth) chroma upsampling, the
// same as OpenImageIO. Fast: libjpeg-turbo's fast DCT and box upsampling
// (lower quality; see jpeg_decode_test.cpp for the measured difference).
enum class JpegDecodeMode { Accurate, Fast };

// Whether the bytes start like a JPEG file (SOI marker).
bool looksLikeJpeg(const unsigned char* data, size_t size);

// One decoder per thread (it keeps libjpeg-turbo's state between images).
class JpegDecoder {
 public:
  JpegDecoder();
  ~JpegDecoder();
  JpegDecoder(const JpegDecoder&) = delete;
  JpegDecoder& operator=(const JpegDecoder&) = delete;

  struct Header {
    int width = 0, height = 0;
    bool rgbOrGrey = false;  // false for CMYK/YCCK, which this decoder leaves to OpenImageIO
  };
  // Throws InputError naming `name` on data that is not a readable JPEG.
  Header header(const unsigned char* data, size_t size, const std::string& name);
  // Decode into `rgbx` (width * height * 4 bytes; grey is replicated, X = 255).
  Header decodeRgbx(const unsigned char* data, size_t size, JpegDecodeMode mode, std::vector<unsigned char>& rgbx,
                    const std::string& name);

 private:
  void* handle_;
};

}  // namespace dome::acquire
