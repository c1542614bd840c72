// What the SIMD undistortion kernels (internal to correction.cpp) read: one
// 8-bit RGBX source image, its linearisation, dark frame, lens and colour.
#pragma once
#include "dome/datasets/camera.h"

namespace dome::acquire::detail {

struct UndistortJob {
  const unsigned char* rgbx;
  const float (*table)[256];
  const float* dark;  // linear RGB, or null
  int w, h;
  const Camera* camera;
  const float* colour;  // row-major 3x3
};

}  // namespace dome::acquire::detail
