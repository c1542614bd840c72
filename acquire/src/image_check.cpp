#include "dome/acquire/image_check.h"

#include <OpenImageIO/imageio.h>

#include <vector>

namespace OIIO = OIIO_NAMESPACE;

namespace dome::acquire {

std::string imageProblem(const std::filesystem::path& path, int width, int height) {
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) return "cannot open: " + OIIO::geterror();
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) return "empty image";
  if ((width && spec.width != width) || (height && spec.height != height))
    return "image is " + std::to_string(spec.width) + "x" + std::to_string(spec.height) + ", expected " +
           std::to_string(width) + "x" + std::to_string(height);
  // Decode every pixel in the file's own type: a truncated or garbled
  // transfer fails here even when the header survived.
  std::vector<unsigned char> pixels(spec.image_bytes());
  if (!input->read_image(0, 0, 0, spec.nchannels, spec.format, pixels.data())) return "cannot decode: " + input->geterror();
  if (input->has_error()) return "decode error: " + input->geterror();
  return "";
}

}  // namespace dome::acquire
