#include "dome/datasets/image.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <system_error>

namespace fs = std::filesystem;
namespace OIIO = OIIO_NAMESPACE;

namespace dome {

float srgbFromLinear(float v) {
  v = std::clamp(v, 0.f, 1.f);
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
}

float linearFromSrgb(float e) {
  return e <= 0.04045f ? e / 12.92f : std::pow((e + 0.055f) / 1.055f, 2.4f);
}

std::pair<int, int> readImageSize(const fs::path& path) {
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) throw InputError(path.string() + ": cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  return {spec.width, spec.height};
}

Image readImage(const fs::path& path, ImageTransfer transfer) {
  if (!fs::exists(path)) throw InputError(path.string() + ": no such image");
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) throw InputError(path.string() + ": cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    throw InputError(path.string() + ": empty image");
  int channels = spec.nchannels;
  std::vector<float> raw(size_t(spec.width) * spec.height * channels);
  if (!input->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data()))
    throw InputError(path.string() + ": cannot decode image: " + input->geterror());
  bool integer = spec.format.basetype != OIIO::TypeDesc::FLOAT && spec.format.basetype != OIIO::TypeDesc::HALF &&
                 spec.format.basetype != OIIO::TypeDesc::DOUBLE;
  bool linearise = transfer == ImageTransfer::Srgb;
  if (transfer == ImageTransfer::FromFile && integer) {
    std::string space = spec.get_string_attribute("oiio:ColorSpace");
    linearise = space.empty() || space == "sRGB" || space == "srgb";
  }
  Image image(spec.width, spec.height);
  size_t n = size_t(spec.width) * spec.height;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      float v = raw[i * channels + (channels >= 3 ? c : 0)];  // grey (and grey+alpha) replicated
      image.pixels[i * 3 + c] = linearise ? linearFromSrgb(v) : v;
    }
  return image;
}

namespace {

void writeWithOiio(const fs::path& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc dataType, const void* data) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  fs::path partial = partialPathFor(path);
  auto output = OIIO::ImageOutput::create(path.string());
  if (!output) throw std::runtime_error(path.string() + ": no writer for this format: " + OIIO::geterror());
  if (!output->open(partial.string(), spec) || !output->write_image(dataType, data) || !output->close()) {
    std::string error = output->geterror();
    std::error_code ignored;
    fs::remove(partial, ignored);
    throw std::runtime_error(path.string() + ": cannot write image: " + error);
  }
  commitPartial(partial, path);
}

}  // namespace

void writeExr(const fs::path& path, const Image& image, const ExrOptions& options,
              const std::vector<ImageLayer>& layers) {
  int channels = 3 * int(1 + layers.size());
  OIIO::ImageSpec spec(image.width, image.height, channels, options.half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"R", "G", "B"};
  for (const ImageLayer& layer : layers) {
    if (layer.image->width != image.width || layer.image->height != image.height)
      throw std::runtime_error(path.string() + ": layer " + layer.name + " differs in size from the image");
    for (const char* c : {"R", "G", "B"}) spec.channelnames.push_back(layer.name + "." + c);
  }
  spec.attribute("compression", options.compression);
  std::vector<float> interleaved;
  const float* data = image.pixels.data();
  if (!layers.empty()) {
    size_t n = size_t(image.width) * image.height;
    interleaved.resize(n * channels);
    for (size_t i = 0; i < n; ++i) {
      std::copy_n(&image.pixels[i * 3], 3, &interleaved[i * channels]);
      for (size_t l = 0; l < layers.size(); ++l)
        std::copy_n(&layers[l].image->pixels[i * 3], 3, &interleaved[i * channels + 3 * (l + 1)]);
    }
    data = interleaved.data();
  }
  writeWithOiio(path, spec, OIIO::TypeDesc::FLOAT, data);
}

void writeImage(const fs::path& path, const Image& image, ImageTransfer transfer, int bits) {
  if (bits != 8 && bits != 16) throw std::runtime_error("writeImage: bits must be 8 or 16");
  OIIO::ImageSpec spec(image.width, image.height, 3, bits == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16);
  bool srgb = transfer == ImageTransfer::Srgb;
  spec.attribute("oiio:ColorSpace", srgb ? "sRGB" : "Linear");
  std::vector<float> encoded(image.pixels.size());
  for (size_t i = 0; i < encoded.size(); ++i) {
    float v = std::clamp(image.pixels[i], 0.f, 1.f);
    encoded[i] = srgb ? srgbFromLinear(v) : v;
  }
  writeWithOiio(path, spec, OIIO::TypeDesc::FLOAT, encoded.data());
}

void writePngSrgb(const fs::path& path, const Image& image, double exposureStops) {
  if (exposureStops == 0.0) return writeImage(path, image, ImageTransfer::Srgb, 8);
  Image exposed = image;
  float gain = float(std::exp2(exposureStops));
  for (float& v : exposed.pixels) v *= gain;
  writeImage(path, exposed, ImageTransfer::Srgb, 8);
}

}  // namespace dome
