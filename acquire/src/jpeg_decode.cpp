#include "dome/acquire/jpeg_decode.h"

#include "dome/datasets/error.h"

#include <stdexcept>
#include <turbojpeg.h>

namespace dome::acquire {

bool looksLikeJpeg(const unsigned char* data, size_t size) { return size >= 3 && data[0] == 0xff && data[1] == 0xd8 && data[2] == 0xff; }

JpegDecoder::JpegDecoder() : handle_(tjInitDecompress()) {
  if (!handle_) throw std::runtime_error("cannot start the TurboJPEG decompressor");
}

JpegDecoder::~JpegDecoder() { tjDestroy(static_cast<tjhandle>(handle_)); }

JpegDecoder::Header JpegDecoder::header(const unsigned char* data, size_t size, const std::string& name) {
  int w = 0, h = 0, subsampling = 0, colourspace = 0;
  if (tjDecompressHeader3(static_cast<tjhandle>(handle_), data, static_cast<unsigned long>(size), &w, &h, &subsampling,
                          &colourspace) != 0)
    throw InputError(name + ": cannot read JPEG header: " + tjGetErrorStr2(static_cast<tjhandle>(handle_)));
  if (w <= 0 || h <= 0) throw InputError(name + ": empty image");
  return {w, h, colourspace == TJCS_RGB || colourspace == TJCS_YCbCr || colourspace == TJCS_GRAY};
}

JpegDecoder::Header JpegDecoder::decodeRgbx(const unsigned char* data, size_t size, JpegDecodeMode mode,
                                            std::vector<unsigned char>& rgbx, const std::string& name) {
  Header head = header(data, size, name);
  if (!head.rgbOrGrey) throw InputError(name + ": CMYK JPEG: not decoded to RGB here");
  rgbx.resize(size_t(head.width) * size_t(head.height) * 4);
  int flags = mode == JpegDecodeMode::Fast ? TJFLAG_FASTDCT | TJFLAG_FASTUPSAMPLE : TJFLAG_ACCURATEDCT;
  // Warnings (a truncated file that libjpeg pads with grey) are errors: a
  // corrupt download must not turn into a plausible image.
  flags |= TJFLAG_STOPONWARNING;
  if (tjDecompress2(static_cast<tjhandle>(handle_), data, static_cast<unsigned long>(size), rgbx.data(), head.width, 0,
                    head.height, TJPF_RGBX, flags) != 0)
    throw InputError(name + ": cannot decode JPEG: " + tjGetErrorStr2(static_cast<tjhandle>(handle_)));
  return head;
}

}  // namespace dome::acquire
