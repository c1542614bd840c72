#include "dome/acquire/correction.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include <Eigen/LU>
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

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
  json j;
  try {
    j = json::parse(readFile(file));
  } catch (const json::parse_error& e) {
    throw InputError(file.string() + ": not valid JSON: " + e.what());
  }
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

// out(p) = sum over channels of matrix * bilinear(source, K distort(K^-1 p)).
Image resample(const Image& source, const Camera& camera, bool undistort, const Eigen::Matrix3f& colour) {
  const int w = source.width, h = source.height;
  Image out(w, h);
  const Eigen::Matrix3d Kinv = camera.K.inverse();
  const auto& d = camera.distortion;
  const double fx = camera.K(0, 0), s = camera.K(0, 1), cx = camera.K(0, 2), fy = camera.K(1, 1), cy = camera.K(1, 2);
  const bool distorted = undistort && camera.hasDistortion();
  const float* src = source.pixels.data();
  for (int y = 0; y < h; ++y) {
    float* row = out.at(0, y);
    for (int x = 0; x < w; ++x) {
      const float* sample;
      float rgb[3];
      if (!distorted) {
        sample = src + (size_t(y) * w + x) * 3;
      } else {
        // Normalised undistorted coordinates of the output pixel, then the
        // OpenCV model (as in dome::distortNormalized, written out for speed).
        double nx = Kinv(0, 0) * x + Kinv(0, 1) * y + Kinv(0, 2);
        double ny = Kinv(1, 1) * y + Kinv(1, 2);
        double r2 = nx * nx + ny * ny;
        double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
        double xd = nx * radial + 2 * d[2] * nx * ny + d[3] * (r2 + 2 * nx * nx);
        double yd = ny * radial + d[2] * (r2 + 2 * ny * ny) + 2 * d[3] * nx * ny;
        float sx = float(fx * xd + s * yd + cx), sy = float(fy * yd + cy);
        // Pixel centres are integers; the image spans [-0.5, w - 0.5].
        if (!(sx >= -0.5f && sx <= w - 0.5f && sy >= -0.5f && sy <= h - 0.5f)) {
          row[3 * x] = row[3 * x + 1] = row[3 * x + 2] = 0.f;
          continue;
        }
        sx = std::clamp(sx, 0.f, float(w - 1));
        sy = std::clamp(sy, 0.f, float(h - 1));
        int x0 = std::min(int(sx), w - 2 < 0 ? 0 : w - 2), y0 = std::min(int(sy), h - 2 < 0 ? 0 : h - 2);
        int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
        float ax = sx - float(x0), ay = sy - float(y0);
        const float* p00 = src + (size_t(y0) * w + x0) * 3;
        const float* p01 = src + (size_t(y0) * w + x1) * 3;
        const float* p10 = src + (size_t(y1) * w + x0) * 3;
        const float* p11 = src + (size_t(y1) * w + x1) * 3;
        for (int c = 0; c < 3; ++c) {
          float top = p00[c] + ax * (p01[c] - p00[c]);
          float bottom = p10[c] + ax * (p11[c] - p10[c]);
          rgb[c] = top + ay * (bottom - top);
        }
        sample = rgb;
      }
      for (int c = 0; c < 3; ++c)
        row[3 * x + c] = colour(c, 0) * sample[0] + colour(c, 1) * sample[1] + colour(c, 2) * sample[2];
    }
  }
  return out;
}

}  // namespace

Image undistortImage(const Image& image, const Camera& camera) {
  return resample(image, camera, true, Eigen::Matrix3f::Identity());
}

Image correctImage(const Image& encoded, const CameraCorrection& k, double exposure) {
  if (encoded.width != k.camera.width || encoded.height != k.camera.height)
    throw InputError("image is " + std::to_string(encoded.width) + "x" + std::to_string(encoded.height) + " but camera " +
                     std::to_string(k.camera.id) + " is " + std::to_string(k.camera.width) + "x" +
                     std::to_string(k.camera.height));
  if (!(exposure > 0)) throw InputError("exposure must be positive");
  Image linear = encoded;
  if (k.linearisation != Linearisation::None) {
    // A 4096-entry table per channel, interpolated: exact for 8-bit input
    // and within 1e-6 of the sRGB curve elsewhere.
    const ResponseCurve table = k.linearisation == Linearisation::Srgb ? srgbResponseCurve() : k.curve;
    for (size_t i = 0; i < linear.pixels.size(); ++i) linear.pixels[i] = table.linear(int(i % 3), linear.pixels[i]);
  }
  if (k.dark) {
    if (k.dark->width != linear.width || k.dark->height != linear.height)
      throw InputError("dark frame of camera " + std::to_string(k.camera.id) + " differs in size from its images");
    for (size_t i = 0; i < linear.pixels.size(); ++i) linear.pixels[i] -= k.dark->pixels[i];
  }
  Eigen::Matrix3f colour = (k.colour.combined() / exposure).cast<float>();
  return resample(linear, k.camera, k.undistort, colour);
}

CorrectionPool::CorrectionPool(std::map<int, CameraCorrection> corrections, int threads, size_t capacity,
                               std::string exrCompression)
    : corrections_(std::move(corrections)), compression_(std::move(exrCompression)), capacity_(std::max<size_t>(1, capacity)) {
  // Parallelism comes from whole images; OpenEXR's own threads would only compete.
  OIIO::attribute("exr_threads", 1);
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
      Image corrected = correctImage(readEncodedImage(job.input), k, job.exposure);
      ExrOptions options;
      options.compression = compression_;
      writeExr(job.output, corrected, options);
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
