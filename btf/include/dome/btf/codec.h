// BTF codecs behind one interface: encode a (complete) BTF into a
// CompressedBtf, decode it back, and its stored size in bytes.
//   lpca      local PCA (K clusters x C components; lpca.h)
//   pca       one global PCA of the ABRDF vectors (C components)
//   perview   a PCA per view direction over (light x RGB) x texel (C components)
//   fmf       full matrix factorisation per decorrelated colour channel, as
//             the Bonn UBO2014 DFMF files store it (colour model 11:
//             log(Y + eps), U / (Y + eps), V / (Y + eps))
//   analytic  per-texel Lambert + anisotropic GGX fitted with Ceres
// Parameters are JSON (keys per codec in btf/README.md); "half": true stores
// every factor as a half float (smaller, lossier). Missing entries are
// encoded as stored: complete a measured BTF first.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/btf_file.h"
#include "dome/btf/lpca.h"

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

namespace dome {
class ProgressBar;
}

namespace dome::btf {

class Codec {
 public:
  virtual ~Codec() = default;
  virtual std::string name() const = 0;
  virtual CompressedBtf encode(const Btf& btf) const = 0;
  virtual Btf decode(const CompressedBtf& compressed) const = 0;
  static size_t sizeBytes(const CompressedBtf& compressed) { return compressed.sizeBytes(); }
  // Advanced per LPCA iteration while encoding (may be null).
  ProgressBar* progress = nullptr;
};

const std::vector<std::string>& codecNames();
// InputError for an unknown codec name or parameter.
std::unique_ptr<Codec> makeCodec(const std::string& name, const nlohmann::json& params = nlohmann::json::object());
Btf decodeCompressed(const CompressedBtf& compressed);
// The model, assignment and coefficients of an "lpca" CompressedBtf, checked
// against its sizes (InputError naming the array otherwise).
struct LpcaCompressed {
  LpcaModel model;
  std::vector<int32_t> assignment;
  Eigen::MatrixXf coefficients;
};
LpcaCompressed lpcaFromCompressed(const CompressedBtf& compressed);

// Colour decorrelation of the UBO2014 files: models 0 (RGB), 1 (YUV),
// 11 (log Y, U/Y, V/Y) and 12 (log RGB); eps is their dynamic range offset.
bool colorModelSupported(int model);
Eigen::Vector3f decorrelate(int model, const Eigen::Vector3f& rgb, float eps);
Eigen::Vector3f undecorrelate(int model, const Eigen::Vector3f& values, float eps);

// Internal pieces shared with the UBO2014 conversion.
std::unique_ptr<Codec> makeAnalyticCodec(const nlohmann::json& params);
NpyArray floatArray(const Eigen::MatrixXf& m);  // row-major copy, shape (rows, cols)
Eigen::MatrixXf floatMatrix(const NpyArray& a, Eigen::Index rows, Eigen::Index cols, const std::string& what);
void storeHalf(CompressedBtf& compressed);      // convert every <f4 array to <f2

}  // namespace dome::btf
