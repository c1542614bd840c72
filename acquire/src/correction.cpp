#include "dome/acquire/correction.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/cpu_features.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"
#include "dome/datasets/json_keys.h"
#include "undistort_avx2.h"
#include "undistort_avx512.h"

#include <Eigen/LU>
#include <Imath/half.h>
#include <immintrin.h>
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace fs = std::filesystem;
namespace OIIO = OIIO_NAMESPACE;
using nlohmann::json;

namespace dome::acquire {

float ResponseCurve::linear(int channel, float encoded) const {
  const std::vector<float>& s = samples[size_t(channel)];
  float x = std::clamp(encoded, 0.f, 1.f) * float(s.size() - 1);
  size_t i = std::min(size_t(x), s.size() - 2);
  float f = x - float(i);
  return s[i] + f * (s[i + 1] - s[i]);
}

ResponseCurve srgbResponseCurve(int n) {
  ResponseCurve curve;
  for (auto& s : curve.samples) {
    s.resize(size_t(n));
    for (int i = 0; i < n; ++i) s[size_t(i)] = linearFromSrgb(float(i) / float(n - 1));
  }
  return curve;
}

ResponseCurve readResponseCurve(const fs::path& file) {
  json j = readJsonFile(file);
  auto table = [&](const json& values, const std::string& key) {
    if (!values.is_array() || values.size() < 2)
      throw InputError(file.string() + ": key '" + key + "': expected at least 2 numbers");
    std::vector<float> out;
    for (const json& v : values) {
      if (!v.is_number()) throw InputError(file.string() + ": key '" + key + "': expected numbers");
      out.push_back(v.get<float>());
      if (out.size() > 1 && out.back() < out[out.size() - 2])
        throw InputError(file.string() + ": key '" + key + "': a response curve must not decrease");
    }
    return out;
  };
  // Written by hand from a calibration: a misspelt key is refused, not
  // ignored, and a file with both tables is ambiguous.
  requireKnownKeys(j, {"format", "version", "curve", "curves"}, file.string());
  if (j.is_object() && j.value("format", std::string("dome-response-curve")) != "dome-response-curve")
    throw InputError(file.string() + ": key 'format': expected \"dome-response-curve\"");
  if (j.contains("curve") && j.contains("curves"))
    throw InputError(file.string() + ": keys 'curve' and 'curves': give one of them");
  ResponseCurve curve;
  if (j.contains("curve")) {
    std::vector<float> one = table(j["curve"], "curve");
    curve.samples = {one, one, one};
  } else if (j.contains("curves") && j["curves"].is_array() && j["curves"].size() == 3) {
    for (int c = 0; c < 3; ++c) curve.samples[size_t(c)] = table(j["curves"][size_t(c)], "curves");
  } else {
    throw InputError(file.string() + ": needs key 'curve' (one table) or 'curves' (three tables, R G B)");
  }
  return curve;
}

double exposureFromSettings(const std::map<std::string, std::string>& settings) {
  auto number = [&](const char* key, double fallback) {
    auto it = settings.find(key);
    if (it == settings.end() || it->second.empty()) return fallback;
    std::string text = it->second;
    if (text.rfind("f/", 0) == 0) text = text.substr(2);
    double value = 0;
    size_t slash = text.find('/');
    try {
      value = slash == std::string::npos ? std::stod(text) : std::stod(text.substr(0, slash)) / std::stod(text.substr(slash + 1));
    } catch (const std::logic_error&) {
      return fallback;  // "Auto", "bulb", ...: not a number we can use
    }
    return value > 0 && std::isfinite(value) ? value : fallback;
  };
  double t = number("shutterspeed", 1.0), iso = number("iso", 100.0), n = number("aperture", 1.0);
  return t * (iso / 100.0) / (n * n);
}

Image readEncodedImage(const fs::path& path) {
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) throw InputError(path.string() + ": cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  int channels = spec.nchannels;
  if (spec.width <= 0 || spec.height <= 0 || channels <= 0) throw InputError(path.string() + ": empty image");
  size_t n = size_t(spec.width) * spec.height;
  Image image(spec.width, spec.height);
  auto expand = [&](const auto* raw, float scale) {
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) image.pixels[i * 3 + c] = float(raw[i * channels + (channels >= 3 ? c : 0)]) * scale;
  };
  // 8-bit files (JPEG) are decoded as bytes: a quarter of the memory traffic of floats.
  if (spec.format == OIIO::TypeDesc::UINT8) {
    std::vector<unsigned char> raw(n * channels);
    if (!input->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, raw.data()))
      throw InputError(path.string() + ": cannot decode image: " + input->geterror());
    expand(raw.data(), 1.f / 255.f);
  } else {
    std::vector<float> raw(n * channels);
    if (!input->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data()))
      throw InputError(path.string() + ": cannot decode image: " + input->geterror());
    expand(raw.data(), 1.f);
  }
  return image;
}

namespace {

// The source of a resampling: fetch(i, rgb) gives the linear value of pixel index i.
struct FloatSource {
  const float* pixels;
  void fetch(size_t i, float* rgb) const {
    const float* p = pixels + i * 3;
    rgb[0] = p[0];
    rgb[1] = p[1];
    rgb[2] = p[2];
  }
};
// 8-bit stored values through a 256-entry table per channel, minus the dark
// frame (templated so the common case has no per-sample branches).
template <bool Rgb, bool Dark>
struct ByteSource {
  const unsigned char* bytes;
  int channels;  // 1 (grey), 3 or 4 (alpha ignored)
  const float (*table)[256];
  const float* dark;
  void fetch(size_t i, float* rgb) const {
    const unsigned char* b = bytes + i * size_t(channels);
    rgb[0] = table[0][b[0]];
    rgb[1] = table[1][b[Rgb ? 1 : 0]];
    rgb[2] = table[2][b[Rgb ? 2 : 0]];
    if (Dark) {
      const float* d = dark + i * 3;
      rgb[0] -= d[0];
      rgb[1] -= d[1];
      rgb[2] -= d[2];
    }
  }
};

// The lens and colour constants of a resampling, in single precision (ample:
// 1e-7 of a normalised coordinate is 1e-3 pixel at f = 10000).
struct Lens {
  Eigen::Matrix3f Kinv;
  float k1, k2, p1, p2, k3, fx, s, cx, fy, cy;
  bool distorted;
  float m[9];
  int w, h;
  Lens(const Camera& camera, bool undistort, const Eigen::Matrix3f& colour, int width, int height)
      : Kinv(camera.K.inverse().cast<float>()),
        k1(float(camera.distortion[0])), k2(float(camera.distortion[1])), p1(float(camera.distortion[2])),
        p2(float(camera.distortion[3])), k3(float(camera.distortion[4])), fx(float(camera.K(0, 0))),
        s(float(camera.K(0, 1))), cx(float(camera.K(0, 2))), fy(float(camera.K(1, 1))), cy(float(camera.K(1, 2))),
        distorted(undistort && camera.hasDistortion()), w(width), h(height) {
    for (int i = 0; i < 9; ++i) m[i] = colour(i / 3, i % 3);
  }
};

// out = colour * source(K distort(K^-1 (x, y))), bilinear; 0 outside the source.
template <class Source>
inline void samplePixel(const Source& source, const Lens& L, int x, int y, float* out) {
  const int w = L.w, h = L.h;
  float rgb[3];
  if (!L.distorted) {
    source.fetch(size_t(y) * w + x, rgb);
  } else {
    // The OpenCV model (as dome::distortNormalized, written out for speed).
    const float ny = L.Kinv(1, 1) * float(y) + L.Kinv(1, 2);
    const float nx = L.Kinv(0, 0) * float(x) + L.Kinv(0, 1) * float(y) + L.Kinv(0, 2);
    const float r2 = nx * nx + ny * ny;
    const float radial = 1 + r2 * (L.k1 + r2 * (L.k2 + r2 * L.k3));
    const float xd = nx * radial + 2 * L.p1 * nx * ny + L.p2 * (r2 + 2 * nx * nx);
    const float yd = ny * radial + L.p1 * (r2 + 2 * ny * ny) + 2 * L.p2 * nx * ny;
    float sx = L.fx * xd + L.s * yd + L.cx, sy = L.fy * yd + L.cy;
    // Pixel centres are integers; the image spans [-0.5, w - 0.5].
    if (!(sx >= -0.5f && sx <= w - 0.5f && sy >= -0.5f && sy <= h - 0.5f)) {
      out[0] = out[1] = out[2] = 0.f;
      return;
    }
    sx = std::clamp(sx, 0.f, float(w - 1));
    sy = std::clamp(sy, 0.f, float(h - 1));
    const int x0 = std::min(int(sx), std::max(0, w - 2)), y0 = std::min(int(sy), std::max(0, h - 2));
    const float ax = sx - float(x0), ay = sy - float(y0);
    const size_t i00 = size_t(y0) * w + x0, dx = w > 1 ? 1 : 0, dy = h > 1 ? size_t(w) : 0;
    float a[3], b[3], c[3], d[3];
    source.fetch(i00, a);
    source.fetch(i00 + dx, b);
    source.fetch(i00 + dy, c);
    source.fetch(i00 + dy + dx, d);
    for (int ch = 0; ch < 3; ++ch) {
      const float top = a[ch] + ax * (b[ch] - a[ch]);
      const float bottom = c[ch] + ax * (d[ch] - c[ch]);
      rgb[ch] = top + ay * (bottom - top);
    }
  }
  for (int c = 0; c < 3; ++c) out[c] = L.m[3 * c] * rgb[0] + L.m[3 * c + 1] * rgb[1] + L.m[3 * c + 2] * rgb[2];
}

// Rows are handed to `sink(y, row)` as they are finished.
template <class Source, class Sink>
void resampleRows(const Source& source, int w, int h, const Camera& camera, bool undistort, const Eigen::Matrix3f& colour,
                  std::vector<float>& rowBuffer, const Sink& sink) {
  rowBuffer.resize(size_t(w) * 3);
  const Lens lens(camera, undistort, colour, w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) samplePixel(source, lens, x, y, &rowBuffer[size_t(x) * 3]);
    sink(y, static_cast<const float*>(rowBuffer.data()));
  }
}

template <class Source>
void resample(const Source& source, int w, int h, const Camera& camera, bool undistort, const Eigen::Matrix3f& colour,
              Image& out) {
  if (out.width != w || out.height != h || out.pixels.size() != size_t(w) * h * 3) out = Image(w, h);
  std::vector<float> row;
  resampleRows(source, w, h, camera, undistort, colour, row,
               [&](int y, const float* values) { std::copy_n(values, size_t(w) * 3, out.at(0, y)); });
}

// Float to half: F16C when the CPU has it (checked at run time, so the binary stays portable).
__attribute__((target("f16c"))) void halfFromFloatF16c(const float* in, uint16_t* out, size_t n) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT));
  for (; i < n; ++i) out[i] = Imath::half(in[i]).bits();
}
void halfFromFloat(const float* in, uint16_t* out, size_t n) {
  static const bool f16c = dome::cpuHasF16c();
  if (f16c) return halfFromFloatF16c(in, out, n);
  for (size_t i = 0; i < n; ++i) out[i] = Imath::half(in[i]).bits();
}

// RGB half EXR, written under a temporary name and renamed.
void writeHalfExr(const fs::path& path, const uint16_t* pixels, int w, int h, const std::string& compression) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  fs::path partial = partialPathFor(path);
  OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::HALF);
  spec.channelnames = {"R", "G", "B"};
  spec.attribute("compression", compression);
  auto output = OIIO::ImageOutput::create(path.string());
  if (!output || !output->open(partial.string(), spec) || !output->write_image(OIIO::TypeDesc::HALF, pixels) ||
      !output->close()) {
    std::string error = output ? output->geterror() : OIIO::geterror();
    std::error_code ignored;
    fs::remove(partial, ignored);
    throw std::runtime_error(path.string() + ": cannot write image: " + error);
  }
  commitPartial(partial, path);
}

void checkSize(int w, int h, const CameraCorrection& k) {
  if (w != k.camera.width || h != k.camera.height)
    throw InputError("image is " + std::to_string(w) + "x" + std::to_string(h) + " but camera " +
                     std::to_string(k.camera.id) + " is " + std::to_string(k.camera.width) + "x" +
                     std::to_string(k.camera.height));
  if (k.dark && (k.dark->width != w || k.dark->height != h))
    throw InputError("dark frame of camera " + std::to_string(k.camera.id) + " differs in size from its images");
}

// Linearise (and subtract the dark frame) in place.
void lineariseInPlace(std::vector<float>& pixels, const CameraCorrection& k) {
  if (k.linearisation != Linearisation::None) {
    // A 4096-entry table per channel, interpolated: within 1e-6 of the sRGB curve.
    const ResponseCurve table = k.linearisation == Linearisation::Srgb ? srgbResponseCurve() : k.curve;
    for (size_t i = 0; i < pixels.size(); i += 3)
      for (int c = 0; c < 3; ++c) pixels[i + c] = table.linear(c, pixels[i + c]);
  }
  if (k.dark)
    for (size_t i = 0; i < pixels.size(); ++i) pixels[i] -= k.dark->pixels[i];
}

Eigen::Matrix3f colourFor(const CameraCorrection& k, double exposure) {
  if (!(exposure > 0)) throw InputError("exposure must be positive");
  return (k.colour.combined() / exposure).cast<float>();
}

}  // namespace

Image undistortImage(const Image& image, const Camera& camera) {
  Image out;
  resample(FloatSource{image.pixels.data()}, image.width, image.height, camera, true, Eigen::Matrix3f::Identity(), out);
  return out;
}

Image correctImage(const Image& encoded, const CameraCorrection& k, double exposure) {
  checkSize(encoded.width, encoded.height, k);
  Eigen::Matrix3f colour = colourFor(k, exposure);
  std::vector<float> linear = encoded.pixels;
  lineariseInPlace(linear, k);
  Image out;
  resample(FloatSource{linear.data()}, encoded.width, encoded.height, k.camera, k.undistort, colour, out);
  return out;
}

namespace {

// The whole file into a reused buffer (the JPEG decoder reads from memory).
void readWholeFile(const fs::path& path, std::vector<unsigned char>& out) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path.string() + ": cannot read image: " + std::strerror(errno));
  struct stat info {};
  size_t used = 0;
  if (::fstat(fd, &info) == 0 && info.st_size > 0) out.resize(size_t(info.st_size));
  for (;;) {
    if (used == out.size()) out.resize(std::max<size_t>(4096, out.size() * 2));
    ssize_t n = ::read(fd, out.data() + used, out.size() - used);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      int saved = errno;
      ::close(fd);
      throw InputError(path.string() + ": cannot read image: " + std::strerror(saved));
    }
    if (n == 0) break;
    used += size_t(n);
  }
  ::close(fd);
  out.resize(used);
}

// Encoded byte -> linear value, per channel: exact, 256 entries.
void linearTables(const CameraCorrection& k, float (*table)[256]) {
  for (int c = 0; c < 3; ++c)
    for (int v = 0; v < 256; ++v) {
      float e = float(v) / 255.f;
      table[c][v] = k.linearisation == Linearisation::None   ? e
                    : k.linearisation == Linearisation::Srgb ? linearFromSrgb(e)
                                                             : k.curve.linear(c, e);
    }
}

}  // namespace

void correctFile(const fs::path& input, const fs::path& output, const CameraCorrection& k, double exposure,
                 const std::string& compression, CorrectionScratch& scratch) {
  const std::string name = input.string();
  const Eigen::Matrix3f colour = colourFor(k, exposure);
  int w = 0, h = 0;
  // 8-bit sources: `pixelBytes` bytes a pixel, R G B first (or one grey byte).
  bool eightBit = false, rgb = true;
  int pixelBytes = 4;
  readWholeFile(input, scratch.file);
  if (looksLikeJpeg(scratch.file.data(), scratch.file.size())) {
    // JPEGs (what cameras deliver): TurboJPEG decodes straight to RGBX.
    if (!scratch.jpeg) scratch.jpeg = std::make_unique<JpegDecoder>();
    JpegDecoder::Header head = scratch.jpeg->header(scratch.file.data(), scratch.file.size(), name);
    if (head.rgbOrGrey) {
      checkSize(head.width, head.height, k);
      scratch.jpeg->decodeRgbx(scratch.file.data(), scratch.file.size(), scratch.jpegMode, scratch.bytes, name);
      w = head.width, h = head.height, eightBit = true;
    }
  }
  if (w == 0) {
    // Everything else (and CMYK JPEGs) through OpenImageIO.
    auto in = OIIO::ImageInput::open(name);
    if (!in) throw InputError(name + ": cannot read image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    const int channels = spec.nchannels;
    w = spec.width, h = spec.height;
    if (w <= 0 || h <= 0 || channels <= 0) throw InputError(name + ": empty image");
    checkSize(w, h, k);
    const size_t n = size_t(w) * h;
    bool ok;
    if (spec.format == OIIO::TypeDesc::UINT8) {
      eightBit = true;
      rgb = channels >= 3;
      pixelBytes = rgb ? 4 : channels;  // RGB lands in the RGBX layout of the vector path
      scratch.bytes.resize(n * size_t(pixelBytes));
      ok = in->read_image(0, 0, 0, rgb ? 3 : channels, OIIO::TypeDesc::UINT8, scratch.bytes.data(), pixelBytes,
                          OIIO::stride_t(pixelBytes) * w);
    } else {
      std::vector<float> raw(n * channels);
      ok = in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data());
      scratch.floats.resize(n * 3);
      for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) scratch.floats[i * 3 + c] = raw[i * channels + (channels >= 3 ? c : 0)];
    }
    if (!ok || in->has_error()) throw InputError(name + ": cannot decode image: " + in->geterror());
  }

  // Rows go straight to half floats: into the uncompressed EXR's bytes, or
  // interleaved for OpenImageIO's (compressing) writer.
  const bool direct = compression == "none";
  // A failure from here on leaves no partial file behind.
  struct AbandonOnError {
    HalfExrWriter& exr;
    ~AbandonOnError() { exr.abandon(); }  // after commit() there is nothing left to abandon
  } guard{scratch.exr};
  if (direct)
    scratch.exr.open(output, w, h);
  else
    scratch.half.resize(size_t(w) * h * 3);
  scratch.row.resize(size_t(w) * 3);
  scratch.planes.resize(size_t(w) * 3);
  float* const r = scratch.planes.data();
  float* const g = r + w;
  float* const b = g + w;
  auto putPlanes = [&](int y) {
    if (direct) {
      halfFromFloat(r, scratch.exr.row(y, 0), size_t(w));
      halfFromFloat(g, scratch.exr.row(y, 1), size_t(w));
      halfFromFloat(b, scratch.exr.row(y, 2), size_t(w));
      scratch.exr.finishRow(y);
    } else {
      for (int x = 0; x < w; ++x) {
        scratch.row[3 * size_t(x)] = r[x];
        scratch.row[3 * size_t(x) + 1] = g[x];
        scratch.row[3 * size_t(x) + 2] = b[x];
      }
      halfFromFloat(scratch.row.data(), scratch.half.data() + size_t(y) * w * 3, size_t(w) * 3);
    }
  };
  auto putRow = [&](int y, const float* rgbRow) {
    if (!direct) return halfFromFloat(rgbRow, scratch.half.data() + size_t(y) * w * 3, size_t(w) * 3);
    for (int x = 0; x < w; ++x) {
      r[x] = rgbRow[3 * size_t(x)];
      g[x] = rgbRow[3 * size_t(x) + 1];
      b[x] = rgbRow[3 * size_t(x) + 2];
    }
    putPlanes(y);
  };
  std::vector<float> rowBuffer;  // the scalar paths' interleaved rows

  if (eightBit) {
    float table[3][256];
    linearTables(k, table);
    const float* dark = k.dark ? k.dark->pixels.data() : nullptr;
    const unsigned char* bytes = scratch.bytes.data();
    auto run = [&](auto source) { resampleRows(source, w, h, k.camera, k.undistort, colour, rowBuffer, putRow); };
    // Gather offsets are 32-bit: 4 * pixels must fit.
    const bool vector = rgb && pixelBytes == 4 && w >= 16 && h >= 2 && size_t(w) * h < (size_t(1) << 29) && k.undistort &&
                        k.camera.hasDistortion() && scratch.kernel != ResampleKernel::Scalar;
    float m[9];
    for (int i = 0; i < 9; ++i) m[i] = colour(i / 3, i % 3);
    const detail::UndistortJob job{bytes, table, dark, w, h, &k.camera, m};
    if (vector && scratch.kernel == ResampleKernel::Best && detail::haveAvx512()) {
      if (!scratch.linear) scratch.linear = std::make_shared<detail::LinearPlanes>();
      detail::preparePlanes(job, *scratch.linear);
      for (int y = 0; y < h; ++y) {
        detail::undistortRowAvx512(job, *scratch.linear, y, r, g, b);
        putPlanes(y);
      }
    } else if (vector && detail::haveAvx2()) {
      // Vector rows, with the scalar path finishing each row's last pixels.
      const int vectorWidth = w / 8 * 8;
      const Lens lens(k.camera, true, colour, w, h);
      for (int y = 0; y < h; ++y) {
        detail::undistortRowAvx2(job, y, r, g, b);
        for (int x = vectorWidth; x < w; ++x) {
          float out[3];
          if (dark)
            samplePixel(ByteSource<true, true>{bytes, 4, table, dark}, lens, x, y, out);
          else
            samplePixel(ByteSource<true, false>{bytes, 4, table, dark}, lens, x, y, out);
          r[x] = out[0], g[x] = out[1], b[x] = out[2];
        }
        putPlanes(y);
      }
    } else if (rgb)
      dark ? run(ByteSource<true, true>{bytes, pixelBytes, table, dark}) : run(ByteSource<true, false>{bytes, pixelBytes, table, dark});
    else
      dark ? run(ByteSource<false, true>{bytes, pixelBytes, table, dark}) : run(ByteSource<false, false>{bytes, pixelBytes, table, dark});
  } else {
    lineariseInPlace(scratch.floats, k);
    resampleRows(FloatSource{scratch.floats.data()}, w, h, k.camera, k.undistort, colour, rowBuffer, putRow);
  }
  if (direct)
    scratch.exr.commit();
  else
    writeHalfExr(output, scratch.half.data(), w, h, compression);
}

void useSingleThreadedImageIo() {
  // Parallelism comes from whole images; OpenEXR's and OpenImageIO's own
  // threads would only compete with the workers.
  OIIO::attribute("exr_threads", -1);  // -1: OpenEXR works in the calling thread
  OIIO::attribute("threads", 1);
}

CorrectionPool::CorrectionPool(std::map<int, CameraCorrection> corrections, int threads, size_t capacity,
                               std::string exrCompression)
    : corrections_(std::move(corrections)), compression_(std::move(exrCompression)), capacity_(std::max<size_t>(1, capacity)) {
  useSingleThreadedImageIo();
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this] { work(); });
}

CorrectionPool::~CorrectionPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    changed_.notify_all();
  }
  for (auto& t : threads_) t.join();
}

void CorrectionPool::submit(CorrectionJob job) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!corrections_.count(job.camera)) throw InputError("no correction for camera " + std::to_string(job.camera));
  changed_.wait(lock, [&] { return queue_.size() < capacity_ || error_; });
  if (error_) return;  // finish() reports it
  queue_.push_back(std::move(job));
  changed_.notify_all();
}

void CorrectionPool::finish() {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return (queue_.empty() && active_ == 0) || error_; });
  if (error_) std::rethrow_exception(error_);
}

size_t CorrectionPool::done() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return done_;
}

void CorrectionPool::work() {
  CorrectionScratch scratch;  // buffers reused image after image (no page faults on fresh memory)
  for (;;) {
    CorrectionJob job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [&] { return !queue_.empty() || stopping_; });
      if (queue_.empty()) return;
      job = std::move(queue_.front());
      queue_.pop_front();
      ++active_;
      changed_.notify_all();
    }
    try {
      const CameraCorrection& k = corrections_.at(job.camera);
      correctFile(job.input, job.output, k, job.exposure, compression_, scratch);
      if (onDone_) onDone_(job);
    } catch (const InputError& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::make_exception_ptr(InputError(job.input.string() + ": " + e.what()));
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    --active_;
    ++done_;
    changed_.notify_all();
  }
}

}  // namespace dome::acquire
