// The BTF data type: RGB values per (texel, view direction, light direction)
// over a texture atlas, with a missing mask beside them.
//
// Stored quantity (everywhere in dome, see btf/README.md): the apparent BRDF
// times cos(theta_l), i.e. the exitant radiance towards the view direction per
// unit irradiance that the light would give at normal incidence,
//   rho(x, w_l, w_v) = f_r(x, w_l, w_v) * cos(theta_l)        [1/sr],
// linear RGB, as in the Bonn BTF databases. A Lambert surface of albedo a
// stores a / pi * cos(theta_l).
//
// Frame: directions are unit vectors in the texel's local frame, z = outward
// surface normal, x = tangent along the atlas +u axis, y = z x x; both point
// away from the surface (towards the light, towards the camera).
// Texel t = y * width + x; texel (x, y) covers u in [x/W, (x+1)/W], v in
// [y/H, (y+1)/H].
// Order of values: [texel][view][light][rgb] (light fastest, as UBO2014), so
// a texel's ABRDF is one contiguous vector and texel ranges stream.
#pragma once
#include "dome/btf/half_float.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dome::btf {

// A set of unit directions in the local frame, with a name for the header
// (e.g. "bonn151", "bonn-rings7", "custom").
struct DirectionLayout {
  std::string name = "custom";
  std::vector<Eigen::Vector3f> directions;
  size_t size() const { return directions.size(); }
};

// The first `rings` rings of the Bonn dome (rings = 10: the 151 directions).
DirectionLayout bonnLayout(int rings = 10);
// Same count and each direction within `tolerance` (names are not compared).
bool sameDirections(const DirectionLayout& a, const DirectionLayout& b, float tolerance = 1e-5f);

// Why an entry is missing: the byte the missing mask holds (0: present).
// Every reader treats any non-zero byte as missing, so masks written before
// reasons were recorded (all 1) read as Unspecified. Measurement records the
// first that applies, in this order: Uncovered, Occluded, Shadowed, NoImage.
enum class MissingReason : uint8_t {
  Present = 0,
  Unspecified = 1,  // hidden by a tool that says no more (completion benchmarks, older files)
  Uncovered = 2,    // no camera or light of the rig near the direction in the texel's frame (or below its horizon)
  Occluded = 3,     // a camera the view interpolation needs does not see the point (faces away, out of frame, hidden)
  Shadowed = 4,     // a light the light interpolation needs does not reach the point (below its horizon, shadowed)
  NoImage = 5,      // the capture has no image of a (camera, light) pair the interpolation needs
};
constexpr int kMissingReasonCount = 6;
const char* missingReasonName(MissingReason reason);  // "present", "unspecified", "uncovered", ...

struct Btf {
  int width = 0, height = 0;
  DirectionLayout lights, views;
  std::vector<uint16_t> values;   // half floats, texelCount() * dimension()
  std::vector<uint8_t> missing;   // non-zero = missing (a MissingReason); empty means nothing is missing
  // Every missing entry has been filled (by completion): the mask is kept as
  // provenance, and the values may be used everywhere.
  bool completed = false;

  size_t texelCount() const { return size_t(width) * size_t(height); }
  size_t lightCount() const { return lights.size(); }
  size_t viewCount() const { return views.size(); }
  size_t entriesPerTexel() const { return lights.size() * views.size(); }  // per texel, per channel
  size_t dimension() const { return 3 * entriesPerTexel(); }               // the ABRDF vector length
  size_t entryIndex(size_t texel, size_t view, size_t light) const {
    return (texel * views.size() + view) * lights.size() + light;
  }
  float value(size_t texel, size_t view, size_t light, int channel) const {
    return halfToFloat(values[3 * entryIndex(texel, view, light) + size_t(channel)]);
  }
  Eigen::Vector3f rgb(size_t texel, size_t view, size_t light) const;
  void setRgb(size_t texel, size_t view, size_t light, const Eigen::Vector3f& rgb);
  bool isMissing(size_t texel, size_t view, size_t light) const {
    return !missing.empty() && missing[entryIndex(texel, view, light)] != 0;
  }
  bool hasMissing() const;
  // Every value may be used: nothing missing, or the missing ones completed.
  bool usable() const { return completed || !hasMissing(); }
  size_t missingCount() const;
};

// An all-zero BTF with nothing missing.
Btf makeBtf(int width, int height, DirectionLayout lights, DirectionLayout views);
// Throws std::invalid_argument naming what is inconsistent.
void checkBtf(const Btf& btf);

// Texels as rows of a float matrix (N x dimension, row-major), and back.
using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
RowMatrixXf texelMatrix(const Btf& btf, size_t firstTexel = 0, size_t count = size_t(-1));
void setTexels(Btf& btf, const RowMatrixXf& rows, size_t firstTexel = 0);
// Per texel: 1 where every entry is present.
std::vector<uint8_t> completeTexels(const Btf& btf);

// Error measures over all entries that are present in `reference`
// (RMSE in stored units; PSNR against the reference's peak value).
struct BtfError {
  double rmse = 0, psnr = 0, peak = 0;
  size_t entries = 0;
};
BtfError compareBtf(const Btf& reference, const Btf& test);

}  // namespace dome::btf
