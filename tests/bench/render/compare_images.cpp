// dome_render_compare REF.exr IMAGE.exr...: relative MSE of each image
// against the reference, mean over pixels and channels of
// (x - ref)^2 / (ref^2 + 0.01) (Rousselle et al.'s relMSE), one JSON line each.
#include "dome/datasets/image.h"

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s REF.exr IMAGE.exr...\n", argv[0]);
    return 2;
  }
  try {
    dome::Image ref = dome::readImage(argv[1], dome::ImageTransfer::Linear);
    for (int i = 2; i < argc; ++i) {
      dome::Image im = dome::readImage(argv[i], dome::ImageTransfer::Linear);
      if (im.width != ref.width || im.height != ref.height) {
        std::fprintf(stderr, "%s: size differs from %s\n", argv[i], argv[1]);
        return 2;
      }
      double sum = 0, meanRef = 0, meanIm = 0;
      for (size_t k = 0; k < ref.pixels.size(); ++k) {
        double d = double(im.pixels[k]) - ref.pixels[k];
        sum += d * d / (double(ref.pixels[k]) * ref.pixels[k] + 0.01);
        meanRef += ref.pixels[k], meanIm += im.pixels[k];
      }
      size_t n = ref.pixels.size();
      std::printf("{\"image\": \"%s\", \"relMSE\": %.6g, \"meanRef\": %.6g, \"mean\": %.6g}\n", argv[i], sum / n,
                  meanRef / n, meanIm / n);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
