// The Bonn BTF database's binary .btf files (UBO2014 and its FMF variants),
// layout in btf/UBO2014.md: "!DFMF08FCR" (decorrelated full matrix
// factorisation, one matrix per colour channel), "!FMF12FCER", "!FMF06FCR"
// and "!FMF06FC" (one RGB matrix). Reader and writer of the raw structure,
// and conversions to and from our BTF types.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/btf_file.h"

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

namespace dome::btf {

struct UboMatrixSet {            // one factorised matrix: rows x cols ~= U * SxV^T
  int scalarSize = 4;            // 2 (half), 4 (float), 8 (double) in the file
  uint32_t rows = 0, cols = 0, components = 0;
  std::vector<double> s;         // components (singular values, informational)
  std::vector<double> u;         // rows x components, row-major
  std::vector<double> sxv;       // cols x components, row-major (V scaled by S)
};

struct UboBtf {
  std::string signature = "!DFMF08FCR";
  uint32_t metaVersion = 4;      // of the common header (1..4)
  std::string measurementSetup, imageSensor, lightSource;  // at most 80 bytes each
  float pointsPerMm = 0;
  Eigen::Vector3f rgbScale = Eigen::Vector3f::Ones();
  uint32_t cosineInData = 1;     // version > 1
  std::string xml;               // version > 2
  std::vector<std::string> channelNames{"R", "G", "B"};  // version > 3
  std::vector<Eigen::Vector2f> views;                    // (theta, phi) radians
  std::vector<std::vector<Eigen::Vector2f>> lights;      // per view
  uint32_t width = 0, height = 0;
  std::vector<Eigen::Matrix3f> rotations;                // signatures ending in 'R'
  // DFMF
  uint32_t maxComponents = 0;
  int32_t colorModel = 11;
  Eigen::Vector3f colorMean = Eigen::Vector3f::Zero();
  Eigen::Matrix3f colorMatrix = Eigen::Matrix3f::Identity();
  // FMF12
  uint8_t fmfHeaderVersion = 2;
  uint32_t dynamicRangeReduction = 0;
  uint32_t heightMapWidth = 0, heightMapHeight = 0;
  std::vector<uint16_t> heightMap;                       // half floats
  std::vector<UboMatrixSet> channels;                    // DFMF: one per channel; FMF: one

  bool isDfmf() const { return signature == "!DFMF08FCR"; }
};

// InputError (naming the file) for a wrong signature, truncation or
// inconsistent sizes.
UboBtf readUbo2014(const std::filesystem::path& path);
void writeUbo2014(const std::filesystem::path& path, const UboBtf& ubo);

// Our compressed form of it ("fmf" codec; exact copy of the factors).
CompressedBtf compressedFromUbo(const UboBtf& ubo, const std::string& source);
Btf btfFromUbo(const UboBtf& ubo, const std::string& source);
// A DFMF file (colour model 11) of a BTF: per channel `components` factors,
// scalarSize 2 (half, as the database ships) or 4.
UboBtf uboFromBtf(const Btf& btf, int components, int chromaComponents, int scalarSize);

}  // namespace dome::btf
