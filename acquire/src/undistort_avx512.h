// The AVX-512 undistortion of 8-bit RGBX images (internal to correction.cpp).
//
// Source rows are first linearised (256-entry tables, minus the dark frame)
// into float planes, each source pixel once, just before the output rows
// need them, into a ring of rows just deep enough for the lens (found once
// per camera), so the planes stay in cache. Sixteen output pixels then take
// their bilinear corners from two 32-float windows of each plane row with
// in-register permutes instead of gathers: with a smooth lens the sixteen
// source points of a group lie within 31 columns and two adjacent rows. A
// group that does not (a strong distortion) falls back to gathers from the
// same planes; the result is the same arithmetic either way.
#pragma once
#include "undistort_job.h"

#include <map>
#include <vector>

namespace dome::acquire::detail {

struct LinearPlanes {
  std::vector<float> values;  // R, G, B planes of `rows` ring rows of `stride` floats
  int stride = 0, rows = 0, done = 0;
  size_t windowGroups = 0, gatherGroups = 0;  // how groups were fetched (the tests check both run)
  // Ring depth per lens (K, distortion and size), found once.
  std::map<std::vector<double>, int> ringRows;
};

bool haveAvx512();
// Size `planes` for the job (w >= 16, h >= 2, w * h < 2^29) and mark no row linearised.
void preparePlanes(const UndistortJob& job, LinearPlanes& planes);
// Output row y (0 outside the source) into the planes r, g, b of w floats.
void undistortRowAvx512(const UndistortJob& job, LinearPlanes& planes, int y, float* r, float* g, float* b);

}  // namespace dome::acquire::detail
