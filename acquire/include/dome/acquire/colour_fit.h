// Per-camera colour correction fitted from images of a colour or white
// target: the mean linear value of each patch is mapped onto its reference by
// least squares (Eigen). Three or more patches give the full 3x3 matrix,
// then factored into a neutral-preserving matrix and gains; a white target
// alone gives the gains (the white balance and scale).
#pragma once
#include "dome/acquire/correction.h"

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace dome::acquire {

struct ColourPatch {
  std::string name;
  Eigen::Vector3d reference;    // the linear value the patch should have after correction
  std::array<int, 4> box{};     // x0, y0, x1, y1 (inclusive pixel bounds) in the target image
};

// JSON (acquire/README.md): {"format": "dome-colour-target", "version": 1,
// "patches": [{"name", "reference": [r, g, b], "box": [x0, y0, x1, y1]}],
// "boxes": {"<camera id>": [[x0, y0, x1, y1], ...]}} (per-camera boxes, in
// patch order, override the shared ones).
struct ColourTarget {
  std::vector<ColourPatch> patches;
  std::map<int, std::vector<std::array<int, 4>>> cameraBoxes;
  std::vector<std::array<int, 4>> boxesFor(int cameraId) const;
};
ColourTarget readColourTarget(const std::filesystem::path& file);

// Mean of each patch's box in a linear image; InputError for a box outside it.
std::vector<Eigen::Vector3d> measurePatches(const Image& image, const std::vector<std::array<int, 4>>& boxes);

struct ColourFit {
  ColourCorrection correction;
  double rms = 0;  // root-mean-square residual over patches and channels
  int patches = 0;
  bool fullMatrix = false;
};
// measured[i] should map onto reference[i].
ColourFit fitColourCorrection(const std::vector<Eigen::Vector3d>& measured, const std::vector<Eigen::Vector3d>& reference);

// colour.json: {"format": "dome-colour-calibration", "version": 1,
// "cameras": [{"id", "matrix": 3x3 rows, "gains": [r, g, b], "rms", "patches"}]}.
void writeColourCalibration(const std::filesystem::path& file, const std::map<int, ColourFit>& fits);
std::map<int, ColourCorrection> readColourCalibration(const std::filesystem::path& file);

}  // namespace dome::acquire
