// Low-level correction of raw dome images into linear radiance: linearise
// (inverse sRGB or a measured response curve), subtract the dark frame,
// remove lens distortion (the rig's OpenCV model, bilinear resampling), apply
// the camera's colour correction (3x3 matrix and gains) and normalise by the
// exposure; the result is written as linear EXR. A pool of workers runs
// corrections while the capture goes on.
#pragma once
#include "dome/datasets/camera.h"
#include "dome/datasets/image.h"
#include "dome/acquire/half_exr.h"
#include "dome/acquire/jpeg_decode.h"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace dome::acquire {

namespace detail {
struct LinearPlanes;
}

// Encoded value -> linear, sampled at n equally spaced encoded values in
// [0, 1] per channel (linear interpolation between samples).
struct ResponseCurve {
  std::array<std::vector<float>, 3> samples;
  float linear(int channel, float encoded) const;
};
// JSON: {"format": "dome-response-curve", "version": 1, "curve": [...]}
// (one curve for all channels) or "curves": [[R...], [G...], [B...]].
ResponseCurve readResponseCurve(const std::filesystem::path& file);
ResponseCurve srgbResponseCurve(int samples = 4096);

enum class Linearisation { None, Srgb, Curve };

// out = matrix * diag(gains) * in. `matrix` keeps neutrals neutral (rows sum
// to 1) when it comes from a fit; gains are the white balance and scale.
struct ColourCorrection {
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();
  Eigen::Vector3d gains = Eigen::Vector3d::Ones();
  Eigen::Matrix3d combined() const { return matrix * gains.asDiagonal(); }
};

struct CameraCorrection {
  Camera camera;                   // its K and distortion drive undistortion
  bool undistort = true;
  Linearisation linearisation = Linearisation::Srgb;
  ResponseCurve curve;             // for Linearisation::Curve
  std::shared_ptr<const Image> dark;  // linear dark frame of the same size (after linearisation), or null
  ColourCorrection colour;
};

// Relative exposure t * (ISO / 100) / N^2 from gphoto2-style settings
// ("shutterspeed": "1/125" or "0.5", "iso": "100", "aperture": "8" or "f/8");
// absent settings count as 1 (t = 1 s, ISO 100, N = 1).
double exposureFromSettings(const std::map<std::string, std::string>& settings);

// Encoded samples in [0, 1] -> corrected linear radiance. `exposure` divides.
Image correctImage(const Image& encoded, const CameraCorrection& correction, double exposure = 1.0);
// Undistortion alone: the output pixel p shows what the distorted image shows
// at K distort(K^-1 p); outside the source it is 0.
Image undistortImage(const Image& image, const Camera& camera);

// Read an image file's stored values in [0, 1] without any transfer curve
// (8 and 16-bit integers scaled by their maximum), through OpenImageIO.
Image readEncodedImage(const std::filesystem::path& path);

// The resamplers of 8-bit RGB images with lens distortion: Best takes the
// widest the CPU has (AVX-512, else AVX2, else scalar); the others are for
// the tests, which compare them.
enum class ResampleKernel { Best, Avx2, Scalar };

// Buffers one worker reuses from image to image.
struct CorrectionScratch {
  std::vector<unsigned char> file;   // the input file
  std::vector<unsigned char> bytes;  // 8-bit pixels (RGBX, or grey)
  std::vector<float> floats, row, planes;
  std::shared_ptr<detail::LinearPlanes> linear;  // the AVX-512 kernel's rows and ring depths
  std::vector<uint16_t> half;  // interleaved half output for a compressed EXR
  HalfExrWriter exr;           // uncompressed output, streamed band by band
  std::unique_ptr<JpegDecoder> jpeg;
  JpegDecodeMode jpegMode = JpegDecodeMode::Accurate;
  ResampleKernel kernel = ResampleKernel::Best;
};
// Decode, correct and write one file as linear half EXR (the pool's path).
// JPEGs are decoded by TurboJPEG straight to RGBX (the same bytes as
// OpenImageIO's decode in the accurate mode), other files through
// OpenImageIO; 8-bit values are linearised through exact 256-entry tables
// while resampling, and with compression "none" rows go straight into the
// EXR file's own layout, streamed to disk in bands. Gives the same result as
// correctImage(readEncodedImage(input), ...) up to the half rounding.
void correctFile(const std::filesystem::path& input, const std::filesystem::path& output,
                 const CameraCorrection& correction, double exposure, const std::string& exrCompression,
                 CorrectionScratch& scratch);
// One thread per image decode/encode inside OpenImageIO and OpenEXR (set by
// CorrectionPool: the parallelism is across images).
void useSingleThreadedImageIo();

struct CorrectionJob {
  int camera = 0, light = 0;
  std::filesystem::path input, output;
  double exposure = 1.0;
};

// A fixed set of worker threads correcting images from a queue (bounded: a
// producer waits when `capacity` jobs are queued).
class CorrectionPool {
 public:
  CorrectionPool(std::map<int, CameraCorrection> corrections, int threads, size_t capacity = 64,
                 std::string exrCompression = "none");
  ~CorrectionPool();
  void submit(CorrectionJob job);
  // Wait for every job; rethrows the first failure.
  void finish();
  size_t done() const;
  void setOnDone(std::function<void(const CorrectionJob&)> callback) { onDone_ = std::move(callback); }

 private:
  void work();
  std::map<int, CameraCorrection> corrections_;
  std::string compression_;
  size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<CorrectionJob> queue_;
  size_t active_ = 0, done_ = 0;
  bool stopping_ = false;
  std::exception_ptr error_;
  std::function<void(const CorrectionJob&)> onDone_;
  std::vector<std::thread> threads_;
};

}  // namespace dome::acquire
