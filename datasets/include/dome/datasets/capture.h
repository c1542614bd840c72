// The capture folder of shared/spec/capture-format.md (version 1): rig.json
// with cameras, lights and the image naming, and one image per (camera, light)
// pair. Reading validates everything and names the file, key and id at fault.
#pragma once
#include "dome/datasets/camera.h"
#include "dome/datasets/image.h"

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

namespace dome {

struct Light {
  enum class Type { Point, Directional };
  int id = 0;
  Type type = Type::Point;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // point: world metres
  Eigen::Vector3d intensity = Eigen::Vector3d::Ones();  // point: W/sr per channel
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ(); // directional: object toward light, unit
  Eigen::Vector3d irradiance = Eigen::Vector3d::Ones(); // directional: W/m^2 per channel
};

enum class Encoding { Linear, Srgb };

struct ImageNaming {
  std::string pattern = "images/c{camera:03}/l{light:03}.exr";
  Encoding encoding = Encoding::Linear;
  double scale = 1.0;
};

struct Rig {
  std::string name;
  std::vector<Camera> cameras;
  std::vector<Light> lights;
  ImageNaming images;

  const Camera& camera(int id) const;  // throws InputError naming the id
  const Light& light(int id) const;
  int cameraIndex(int id) const;  // -1 when absent
  int lightIndex(int id) const;
};

// A rig plus the folder it lives in.
struct Capture {
  std::filesystem::path folder;
  Rig rig;

  // Path of the image of a pair (whether or not it exists).
  std::filesystem::path imagePath(int cameraId, int lightId) const;
  bool hasImage(int cameraId, int lightId) const;
  // The pair's image as linear radiance (encoding undone, scale applied);
  // InputError when it is missing, unreadable or of the wrong size.
  Image loadImage(int cameraId, int lightId) const;
};

// Expand the image pattern for one pair; InputError for unknown placeholders.
std::string expandImagePattern(const std::string& pattern, int cameraId, int lightId);

struct CaptureReadOptions {
  bool checkImageSizes = true;  // open every present image's header and compare with its camera
};

// Parse and validate rig.json (the JSON object and the file name it came
// from, for messages).
Rig rigFromJson(const nlohmann::json& json, const std::string& fileName);
nlohmann::json jsonFromRig(const Rig& rig);

Capture readCapture(const std::filesystem::path& folder, const CaptureReadOptions& options = {});
// Write folder/rig.json (atomically). Keys of `extraKeys` (a JSON object) are
// merged in, so writers can add their own keys as the spec allows.
void writeRig(const std::filesystem::path& folder, const Rig& rig);
void writeRig(const std::filesystem::path& folder, const Rig& rig, const nlohmann::json& extraKeys);

}  // namespace dome
