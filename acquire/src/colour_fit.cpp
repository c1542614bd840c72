#include "dome/acquire/colour_fit.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"
#include "dome/datasets/json_keys.h"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::acquire {
namespace {

std::array<int, 4> boxFromJson(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 4) throw InputError(where + ": expected a box [x0, y0, x1, y1]");
  std::array<int, 4> box{};
  for (int i = 0; i < 4; ++i) {
    if (!j[size_t(i)].is_number_integer()) throw InputError(where + ": box corners must be integers");
    box[size_t(i)] = j[size_t(i)].get<int>();
  }
  if (box[2] < box[0] || box[3] < box[1]) throw InputError(where + ": box has x1 < x0 or y1 < y0");
  return box;
}

json jsonFromMatrix(const Eigen::Matrix3d& m) {
  return json::array({{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}, {m(2, 0), m(2, 1), m(2, 2)}});
}

}  // namespace

std::vector<std::array<int, 4>> ColourTarget::boxesFor(int cameraId) const {
  if (auto it = cameraBoxes.find(cameraId); it != cameraBoxes.end()) return it->second;
  std::vector<std::array<int, 4>> boxes;
  for (const ColourPatch& p : patches) boxes.push_back(p.box);
  return boxes;
}

ColourTarget readColourTarget(const fs::path& file) {
  json j = readJsonFile(file);
  const std::string where = file.string();
  if (!j.is_object()) throw InputError(where + ": expected a JSON object");
  // Written by hand: a misspelt key ("bxo", "nmae") is refused, not ignored.
  requireKnownKeys(j, {"format", "version", "patches", "boxes"}, where);
  if (j.value("format", std::string("dome-colour-target")) != "dome-colour-target")
    throw InputError(where + ": key 'format': expected \"dome-colour-target\"");
  if (!j.contains("patches") || !j["patches"].is_array() || j["patches"].empty())
    throw InputError(where + ": key 'patches': expected a non-empty array");
  ColourTarget target;
  for (size_t i = 0; i < j["patches"].size(); ++i) {
    const json& p = j["patches"][i];
    std::string at = where + ": patches[" + std::to_string(i) + "]";
    requireKnownKeys(p, {"name", "reference", "box"}, at);
    ColourPatch patch;
    patch.name = p.value("name", "patch " + std::to_string(i));
    if (!p.contains("reference") || !p["reference"].is_array() || p["reference"].size() != 3)
      throw InputError(at + ": key 'reference': expected [r, g, b]");
    for (int c = 0; c < 3; ++c) patch.reference[c] = p["reference"][size_t(c)].get<double>();
    if (p.contains("box")) patch.box = boxFromJson(p["box"], at + ": key 'box'");
    else if (!j.contains("boxes")) throw InputError(at + ": key 'box': missing (and no per-camera 'boxes')");
    target.patches.push_back(patch);
  }
  if (j.contains("boxes")) {
    for (auto it = j["boxes"].begin(); it != j["boxes"].end(); ++it) {
      std::string at = where + ": boxes[\"" + it.key() + "\"]";
      int id = 0;
      try {
        id = std::stoi(it.key());
      } catch (const std::logic_error&) {
        throw InputError(at + ": the key must be a camera id");
      }
      if (!it->is_array() || it->size() != target.patches.size())
        throw InputError(at + ": expected one box per patch (" + std::to_string(target.patches.size()) + ")");
      std::vector<std::array<int, 4>> boxes;
      for (const json& b : *it) boxes.push_back(boxFromJson(b, at));
      target.cameraBoxes[id] = boxes;
    }
  }
  return target;
}

std::vector<Eigen::Vector3d> measurePatches(const Image& image, const std::vector<std::array<int, 4>>& boxes) {
  std::vector<Eigen::Vector3d> means;
  for (const auto& b : boxes) {
    if (b[0] < 0 || b[1] < 0 || b[2] >= image.width || b[3] >= image.height)
      throw InputError("patch box [" + std::to_string(b[0]) + ", " + std::to_string(b[1]) + ", " + std::to_string(b[2]) +
                       ", " + std::to_string(b[3]) + "] is outside the " + std::to_string(image.width) + "x" +
                       std::to_string(image.height) + " image");
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int y = b[1]; y <= b[3]; ++y)
      for (int x = b[0]; x <= b[2]; ++x) sum += Eigen::Vector3f(image.at(x, y)).cast<double>();
    means.push_back(sum / double((b[2] - b[0] + 1) * (b[3] - b[1] + 1)));
  }
  return means;
}

ColourFit fitColourCorrection(const std::vector<Eigen::Vector3d>& measured, const std::vector<Eigen::Vector3d>& reference) {
  if (measured.size() != reference.size() || measured.empty())
    throw InputError("colour fit needs one reference per measured patch and at least one patch");
  const int n = int(measured.size());
  ColourFit fit;
  fit.patches = n;
  Eigen::MatrixXd M(n, 3), R(n, 3);
  for (int i = 0; i < n; ++i) {
    M.row(i) = measured[size_t(i)].transpose();
    R.row(i) = reference[size_t(i)].transpose();
  }
  Eigen::Matrix3d A;
  auto qr = M.colPivHouseholderQr();
  if (n >= 3 && qr.rank() == 3) {
    // A^T = argmin |M A^T - R|: three independent linear least-squares problems.
    A = qr.solve(R).transpose();
    // Factor A = matrix * diag(gains) with matrix * (1, 1, 1) = (1, 1, 1):
    // then 1 / gains = A^-1 (1, 1, 1).
    Eigen::Vector3d inverseGains = A.inverse() * Eigen::Vector3d::Ones();
    if ((inverseGains.array() > 0).all()) {
      fit.correction.gains = inverseGains.cwiseInverse();
      fit.correction.matrix = A * inverseGains.asDiagonal();
    } else {
      fit.correction.matrix = A;  // no neutral-preserving factorisation: keep the matrix whole
    }
    fit.fullMatrix = true;
  } else {
    // White (or grey) patches only: per-channel gains, least squares through the origin.
    for (int c = 0; c < 3; ++c) {
      double mm = M.col(c).squaredNorm();
      if (!(mm > 0)) throw InputError("colour fit: channel " + std::to_string(c) + " of the target reads zero");
      fit.correction.gains[c] = M.col(c).dot(R.col(c)) / mm;
    }
    A = fit.correction.combined();
  }
  double squared = 0;
  for (int i = 0; i < n; ++i) squared += (A * measured[size_t(i)] - reference[size_t(i)]).squaredNorm();
  fit.rms = std::sqrt(squared / (3.0 * n));
  return fit;
}

void writeColourCalibration(const fs::path& file, const std::map<int, ColourFit>& fits) {
  json j{{"format", "dome-colour-calibration"}, {"version", 1}, {"cameras", json::array()}};
  for (const auto& [id, fit] : fits) {
    const Eigen::Vector3d& g = fit.correction.gains;
    j["cameras"].push_back({{"id", id},
                            {"matrix", jsonFromMatrix(fit.correction.matrix)},
                            {"gains", {g[0], g[1], g[2]}},
                            {"rms", fit.rms},
                            {"patches", fit.patches}});
  }
  writeFileAtomically(file, j.dump(2) + "\n");
}

std::map<int, ColourCorrection> readColourCalibration(const fs::path& file) {
  json j = readJsonFile(file);
  if (!j.contains("cameras") || !j["cameras"].is_array())
    throw InputError(file.string() + ": key 'cameras': missing or not an array");
  std::map<int, ColourCorrection> out;
  for (size_t i = 0; i < j["cameras"].size(); ++i) {
    const json& c = j["cameras"][i];
    std::string at = file.string() + ": cameras[" + std::to_string(i) + "]";
    try {
      ColourCorrection k;
      for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) k.matrix(r, col) = c.at("matrix").at(size_t(r)).at(size_t(col)).get<double>();
      for (int r = 0; r < 3; ++r) k.gains[r] = c.at("gains").at(size_t(r)).get<double>();
      out[c.at("id").get<int>()] = k;
    } catch (const json::exception& e) {
      throw InputError(at + ": " + e.what());
    }
  }
  return out;
}

}  // namespace dome::acquire
