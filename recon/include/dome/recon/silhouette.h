// Silhouettes: binary masks of the object in each camera's image under its own
// flash. No backdrop is used, so what is dark is outside (paper, Sec. 3).
#pragma once
#include "dome/datasets/capture.h"
#include "dome/datasets/image.h"
#include "dome/datasets/progress.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dome::recon {

struct Mask {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;  // 1 inside, 0 outside; row-major, top row first

  Mask() = default;
  Mask(int w, int h, uint8_t value = 0) : width(w), height(h), pixels(size_t(w) * h, value) {}
  uint8_t at(int x, int y) const { return pixels[size_t(y) * width + x]; }
  uint8_t& at(int x, int y) { return pixels[size_t(y) * width + x]; }
  size_t insideCount() const;
};

struct SilhouetteOptions {
  std::optional<double> threshold;  // fixed, on linear luminance; unset: Otsu on log-luminance
  int openRadius = 0;               // morphological opening (removes specks thinner than 2r+1 px)
  int closeRadius = 0;              // morphological closing (fills cracks thinner than 2r+1 px)
  int minComponentArea = 64;        // inside components smaller than this (px) are removed
  int maxHoleArea = 64;             // outside components not touching the border and smaller are filled
};

// Rec. 709 luminance of linear RGB.
inline double luminance(const float* rgb) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }

// Otsu's threshold (maximum between-class variance) on the histogram of
// log-luminance, returned as a linear luminance. Log because flash images span
// orders of magnitude between a dark rim and a bright highlight.
double otsuLogLuminanceThreshold(const Image& image);
// Inside where luminance > threshold.
Mask thresholdLuminance(const Image& image, double threshold);
// Opening, closing, small-component removal and hole filling, in that order.
void cleanMask(Mask& mask, const SilhouetteOptions& options);
Mask silhouetteFromImage(const Image& image, const SilhouetteOptions& options);

// A mask that would carve everything away (empty), nothing (full), or whose
// object is cut by the frame on every side (the object does not fit the view).
enum class MaskProblem { None, Empty, Full, TouchesAllBorders };
MaskProblem diagnoseMask(const Mask& mask);
const char* describeMaskProblem(MaskProblem problem);

// Masks on disk: 8-bit grey PNG, 255 inside. Files are named c<id:03>.png.
std::filesystem::path maskPath(const std::filesystem::path& folder, int cameraId);
void writeMaskPng(const std::filesystem::path& path, const Mask& mask);
// Any image OpenImageIO reads; inside where the value is above half the maximum.
Mask readMask(const std::filesystem::path& path);

// The silhouettes of a capture: one per camera that has a flash image (or a
// mask file), in camera order.
struct Silhouettes {
  std::vector<Camera> cameras;
  std::vector<Mask> masks;
  std::vector<std::string> skipped;  // "camera 12: empty mask" for each camera left out
};

struct SilhouetteSourceOptions {
  SilhouetteOptions silhouette;
  std::optional<std::filesystem::path> maskFolder;  // read masks from here instead of thresholding
  bool skipDegenerate = false;  // leave out degenerate cameras instead of stopping (InputError)
};

Silhouettes silhouettesFromCapture(const Capture& capture, const SilhouetteSourceOptions& options,
                                   ProgressBar* progress = nullptr);

}  // namespace dome::recon
