// The AVX2 undistortion of 8-bit RGBX images (internal to correction.cpp),
// for CPUs without AVX-512.
#pragma once
#include "undistort_job.h"

namespace dome::acquire::detail {

// The common case, 8-bit RGBX (what the JPEG decoder writes) with lens
// distortion, eight pixels at a time with AVX2 gathers: one 32-bit gather per
// bilinear corner fetches a whole pixel, three more look up its channels'
// linear values, so linearisation, dark frame, interpolation and colour are
// one pass with no intermediate image. The scalar samplePixel is the
// reference; the tests compare the two.
bool haveAvx2();
// Output planes r, g, b of row y for x in [0, w / 8 * 8) (the caller finishes the row).
void undistortRowAvx2(const UndistortJob& job, int y, float* r, float* g, float* b);

}  // namespace dome::acquire::detail
