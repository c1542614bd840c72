// Images as float RGB in linear radiance, and their I/O through OpenImageIO.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace dome {

struct Image {
  int width = 0, height = 0;
  std::vector<float> pixels;  // RGB interleaved, row-major, top row first

  Image() = default;
  Image(int w, int h, float value = 0.f) : width(w), height(h), pixels(size_t(w) * h * 3, value) {}
  float* at(int x, int y) { return &pixels[(size_t(y) * width + x) * 3]; }
  const float* at(int x, int y) const { return &pixels[(size_t(y) * width + x) * 3]; }
  bool empty() const { return pixels.empty(); }
};

// How stored integer values map to linear values.
enum class ImageTransfer { Linear, Srgb, FromFile };

// Read any format OpenImageIO knows as linear RGB (grey is replicated, alpha
// dropped). Srgb undoes the sRGB curve; FromFile does so for 8/16-bit files
// that OpenImageIO reports as sRGB. InputError names the file on failure.
Image readImage(const std::filesystem::path& path, ImageTransfer transfer = ImageTransfer::FromFile);
// Width and height from the header alone.
std::pair<int, int> readImageSize(const std::filesystem::path& path);

struct ExrOptions {
  bool half = true;
  std::string compression = "zip";  // none, rle, zips, zip, piz, pxr24, b44, dwaa, ...
};
// Named extra channel groups (AOVs) go into the same EXR as "name.R" etc.
struct ImageLayer {
  std::string name;
  const Image* image;
};

// All writes go to a temporary name in the same folder and are renamed when complete.
void writeExr(const std::filesystem::path& path, const Image& image, const ExrOptions& options = {},
              const std::vector<ImageLayer>& layers = {});
// 8-bit sRGB PNG of linear values times 2^exposure, clamped.
void writePngSrgb(const std::filesystem::path& path, const Image& image, double exposureStops = 0.0);
// 16-bit linear or 8-bit sRGB, picked by `transfer`, in any format by extension.
void writeImage(const std::filesystem::path& path, const Image& image, ImageTransfer transfer, int bits);

float srgbFromLinear(float linear);
float linearFromSrgb(float encoded);

}  // namespace dome
