#include "dome/datasets/capture.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"

#include <limits>
#include <nlohmann/json.hpp>

#include <regex>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome {
namespace {

// Error context for one JSON object: "rig.json: cameras[3] (camera id 7): key 'K': ...".
struct Where {
  std::string file, path, who;
  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    std::string text = file + ": ";
    if (!path.empty()) text += path + " ";
    if (!who.empty()) text += "(" + who + ") ";
    text += "key '" + key + "': " + message;
    throw InputError(text);
  }
};

const json& require(const json& object, const char* key, const Where& where) {
  auto it = object.find(key);
  if (it == object.end()) where.fail(key, "missing");
  return *it;
}

double number(const json& value, const char* key, const Where& where) {
  if (!value.is_number()) where.fail(key, "expected a number, got " + std::string(value.type_name()));
  return value.get<double>();
}

int integer(const json& value, const char* key, const Where& where) {
  if (!value.is_number_integer()) where.fail(key, "expected an integer, got " + value.dump());
  // get<int>() wraps a larger one: camera 4294967297 would be read as camera 1.
  const bool fits = value.is_number_unsigned() ? value.get<uint64_t>() <= uint64_t(std::numeric_limits<int>::max())
                                               : value.get<int64_t>() >= std::numeric_limits<int>::min() &&
                                                     value.get<int64_t>() <= std::numeric_limits<int>::max();
  if (!fits) where.fail(key, "expected an integer within a 32-bit int, got " + value.dump());
  return value.get<int>();
}

std::string text(const json& value, const char* key, const Where& where) {
  if (!value.is_string()) where.fail(key, "expected a string, got " + std::string(value.type_name()));
  return value.get<std::string>();
}

Eigen::Vector3d vector3(const json& value, const char* key, const Where& where) {
  if (!value.is_array() || value.size() != 3) where.fail(key, "expected an array of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = number(value[i], key, where);
  return v;
}

Eigen::Matrix3d matrix3(const json& value, const char* key, const Where& where) {
  if (!value.is_array() || value.size() != 3) where.fail(key, "expected a 3x3 array of rows");
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    if (!value[r].is_array() || value[r].size() != 3) where.fail(key, "expected a 3x3 array of rows");
    for (int c = 0; c < 3; ++c) m(r, c) = number(value[r][c], key, where);
  }
  return m;
}

Camera cameraFromJson(const json& j, size_t index, const std::string& file) {
  Where where{file, "cameras[" + std::to_string(index) + "]", ""};
  if (!j.is_object()) where.fail("cameras", "each camera must be an object");
  Camera c;
  c.id = integer(require(j, "id", where), "id", where);
  where.who = "camera " + std::to_string(c.id);
  c.width = integer(require(j, "width", where), "width", where);
  c.height = integer(require(j, "height", where), "height", where);
  if (c.width <= 0) where.fail("width", "must be positive");
  if (c.height <= 0) where.fail("height", "must be positive");
  c.K = matrix3(require(j, "K", where), "K", where);
  if (!(c.K(0, 0) > 0) || !(c.K(1, 1) > 0)) where.fail("K", "focal length must be positive");
  if (c.K(1, 0) != 0 || c.K(2, 0) != 0 || c.K(2, 1) != 0 || c.K(2, 2) != 1)
    where.fail("K", "expected [[fx, s, cx], [0, fy, cy], [0, 0, 1]]");
  if (auto it = j.find("distortion"); it != j.end() && !it->is_null()) {
    if (!it->is_array() || it->size() > 5) where.fail("distortion", "expected up to 5 numbers [k1, k2, p1, p2, k3]");
    for (size_t i = 0; i < it->size(); ++i) c.distortion[i] = number((*it)[i], "distortion", where);
  }
  c.R = matrix3(require(j, "R", where), "R", where);
  if (!isRotation(c.R, 1e-4)) where.fail("R", "not a rotation (R R^T = I and det R = 1 within 1e-4)");
  c.t = vector3(require(j, "t", where), "t", where);
  if (auto it = j.find("flash"); it != j.end() && !it->is_null()) c.flash = integer(*it, "flash", where);
  return c;
}

Light lightFromJson(const json& j, size_t index, const std::string& file) {
  Where where{file, "lights[" + std::to_string(index) + "]", ""};
  if (!j.is_object()) where.fail("lights", "each light must be an object");
  Light l;
  l.id = integer(require(j, "id", where), "id", where);
  where.who = "light " + std::to_string(l.id);
  std::string type = text(require(j, "type", where), "type", where);
  if (type == "point") {
    l.type = Light::Type::Point;
    l.position = vector3(require(j, "position", where), "position", where);
    l.intensity = vector3(require(j, "intensity", where), "intensity", where);
  } else if (type == "directional") {
    l.type = Light::Type::Directional;
    l.direction = vector3(require(j, "direction", where), "direction", where);
    if (!(l.direction.norm() > 0)) where.fail("direction", "must be non-zero");
    l.direction.normalize();
    l.irradiance = vector3(require(j, "irradiance", where), "irradiance", where);
  } else {
    where.fail("type", "expected \"point\" or \"directional\", got \"" + type + "\"");
  }
  return l;
}

// Patterns must stay inside the capture folder.
void checkPattern(const std::string& pattern, const Where& where) {
  std::string sample = expandImagePattern(pattern, 0, 0);
  fs::path p(sample);
  if (p.is_absolute()) where.fail("pattern", "names a file outside the capture folder: \"" + pattern + "\"");
  for (const auto& part : p)
    if (part == "..") where.fail("pattern", "names a file outside the capture folder: \"" + pattern + "\"");
  if (pattern.find("{camera") == std::string::npos || pattern.find("{light") == std::string::npos)
    where.fail("pattern", "must contain both {camera} and {light}: \"" + pattern + "\"");
}

json jsonFromMatrix(const Eigen::Matrix3d& m) {
  return json::array({{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}, {m(2, 0), m(2, 1), m(2, 2)}});
}
json jsonFromVector(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

}  // namespace

const Camera& Rig::camera(int id) const {
  int i = cameraIndex(id);
  if (i < 0) throw InputError("rig " + name + ": no camera with id " + std::to_string(id));
  return cameras[size_t(i)];
}
const Light& Rig::light(int id) const {
  int i = lightIndex(id);
  if (i < 0) throw InputError("rig " + name + ": no light with id " + std::to_string(id));
  return lights[size_t(i)];
}
int Rig::cameraIndex(int id) const {
  for (size_t i = 0; i < cameras.size(); ++i)
    if (cameras[i].id == id) return int(i);
  return -1;
}
int Rig::lightIndex(int id) const {
  for (size_t i = 0; i < lights.size(); ++i)
    if (lights[i].id == id) return int(i);
  return -1;
}

std::string expandImagePattern(const std::string& pattern, int cameraId, int lightId) {
  // {camera}, {camera:03}, {light}, {light:3} ... ; the number after ':' is a zero-padded width.
  static const std::regex placeholder(R"(\{(camera|light)(?::0?([0-9]+))?\})");
  std::string out;
  auto begin = std::sregex_iterator(pattern.begin(), pattern.end(), placeholder);
  size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    const auto& m = *it;
    out += pattern.substr(last, size_t(m.position()) - last);
    int value = m[1] == "camera" ? cameraId : lightId;
    int width = m[2].matched ? std::stoi(m[2]) : 0;
    std::string digits = std::to_string(value);
    if (int(digits.size()) < width) digits.insert(0, size_t(width) - digits.size(), '0');
    out += digits;
    last = size_t(m.position() + m.length());
  }
  out += pattern.substr(last);
  if (out.find('{') != std::string::npos || out.find('}') != std::string::npos)
    throw InputError("image pattern \"" + pattern + "\": unknown placeholder (use {camera:03} and {light:03})");
  return out;
}

fs::path Capture::imagePath(int cameraId, int lightId) const {
  return folder / expandImagePattern(rig.images.pattern, cameraId, lightId);
}

bool Capture::hasImage(int cameraId, int lightId) const { return fs::exists(imagePath(cameraId, lightId)); }

Image Capture::loadImage(int cameraId, int lightId) const {
  const Camera& camera = rig.camera(cameraId);
  fs::path path = imagePath(cameraId, lightId);
  if (!fs::exists(path))
    throw InputError(path.string() + ": missing image of camera " + std::to_string(cameraId) + " under light " +
                     std::to_string(lightId));
  Image image = readImage(path, rig.images.encoding == Encoding::Srgb ? ImageTransfer::Srgb : ImageTransfer::Linear);
  if (image.width != camera.width || image.height != camera.height)
    throw InputError(path.string() + ": image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                     " but camera " + std::to_string(cameraId) + " is " + std::to_string(camera.width) + "x" +
                     std::to_string(camera.height));
  if (rig.images.scale != 1.0)
    for (float& v : image.pixels) v = float(v * rig.images.scale);
  return image;
}

Rig rigFromJson(const json& j, const std::string& file) {
  Where where{file, "", ""};
  if (!j.is_object()) throw InputError(file + ": expected a JSON object");
  if (auto it = j.find("format"); it != j.end() && text(*it, "format", where) != "dome-capture")
    where.fail("format", "expected \"dome-capture\", got " + it->dump());
  const json& version = require(j, "version", where);
  if (!version.is_number_integer() || version.get<int64_t>() != 1)
    where.fail("version", "unknown version " + version.dump() + " (this reader knows version 1)");
  Rig rig;
  if (auto it = j.find("name"); it != j.end()) rig.name = text(*it, "name", where);

  const json& cameras = require(j, "cameras", where);
  if (!cameras.is_array()) where.fail("cameras", "expected an array");
  std::set<int> cameraIds;
  for (size_t i = 0; i < cameras.size(); ++i) {
    Camera c = cameraFromJson(cameras[i], i, file);
    if (!cameraIds.insert(c.id).second)
      Where{file, "cameras[" + std::to_string(i) + "]", "camera " + std::to_string(c.id)}.fail("id", "duplicate camera id");
    rig.cameras.push_back(c);
  }
  const json& lights = require(j, "lights", where);
  if (!lights.is_array()) where.fail("lights", "expected an array");
  std::set<int> lightIds;
  for (size_t i = 0; i < lights.size(); ++i) {
    Light l = lightFromJson(lights[i], i, file);
    if (!lightIds.insert(l.id).second)
      Where{file, "lights[" + std::to_string(i) + "]", "light " + std::to_string(l.id)}.fail("id", "duplicate light id");
    rig.lights.push_back(l);
  }
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    const Camera& c = rig.cameras[i];
    if (c.flash && !lightIds.count(*c.flash))
      Where{file, "cameras[" + std::to_string(i) + "]", "camera " + std::to_string(c.id)}.fail(
          "flash", "names light " + std::to_string(*c.flash) + ", which is not in lights");
  }

  const json& images = require(j, "images", where);
  Where imagesWhere{file, "images", ""};
  if (!images.is_object()) where.fail("images", "expected an object");
  rig.images.pattern = text(require(images, "pattern", imagesWhere), "pattern", imagesWhere);
  try {
    checkPattern(rig.images.pattern, imagesWhere);
  } catch (const InputError& e) {
    if (std::string(e.what()).find(file) == 0) throw;
    imagesWhere.fail("pattern", e.what());
  }
  if (auto it = images.find("encoding"); it != images.end()) {
    std::string encoding = text(*it, "encoding", imagesWhere);
    if (encoding == "linear")
      rig.images.encoding = Encoding::Linear;
    else if (encoding == "srgb")
      rig.images.encoding = Encoding::Srgb;
    else
      imagesWhere.fail("encoding", "expected \"linear\" or \"srgb\", got \"" + encoding + "\"");
  }
  if (auto it = images.find("scale"); it != images.end()) {
    rig.images.scale = number(*it, "scale", imagesWhere);
    if (!(rig.images.scale > 0)) imagesWhere.fail("scale", "must be positive");
  }
  return rig;
}

json jsonFromRig(const Rig& rig) {
  json j;
  j["format"] = "dome-capture";
  j["version"] = 1;
  j["name"] = rig.name;
  j["cameras"] = json::array();
  for (const Camera& c : rig.cameras) {
    json cj{{"id", c.id},
            {"width", c.width},
            {"height", c.height},
            {"K", jsonFromMatrix(c.K)},
            {"distortion", c.distortion},
            {"R", jsonFromMatrix(c.R)},
            {"t", jsonFromVector(c.t)}};
    if (c.flash) cj["flash"] = *c.flash;
    j["cameras"].push_back(cj);
  }
  j["lights"] = json::array();
  for (const Light& l : rig.lights) {
    json lj{{"id", l.id}};
    if (l.type == Light::Type::Point) {
      lj["type"] = "point";
      lj["position"] = jsonFromVector(l.position);
      lj["intensity"] = jsonFromVector(l.intensity);
    } else {
      lj["type"] = "directional";
      lj["direction"] = jsonFromVector(l.direction);
      lj["irradiance"] = jsonFromVector(l.irradiance);
    }
    j["lights"].push_back(lj);
  }
  j["images"] = {{"pattern", rig.images.pattern},
                 {"encoding", rig.images.encoding == Encoding::Linear ? "linear" : "srgb"},
                 {"scale", rig.images.scale}};
  return j;
}

Capture readCapture(const fs::path& folder, const CaptureReadOptions& options) {
  fs::path file = folder / "rig.json";
  if (!fs::is_directory(folder)) throw InputError(folder.string() + ": not a capture folder (no such directory)");
  if (!fs::exists(file)) throw InputError(file.string() + ": missing (a capture folder needs rig.json)");
  json j = readJsonFile(file);
  Capture capture{folder, rigFromJson(j, file.string())};
  if (options.checkImageSizes) {
    for (const Camera& c : capture.rig.cameras)
      for (const Light& l : capture.rig.lights) {
        fs::path path = capture.imagePath(c.id, l.id);
        if (!fs::exists(path)) continue;
        auto [w, h] = readImageSize(path);
        if (w != c.width || h != c.height)
          throw InputError(path.string() + ": image is " + std::to_string(w) + "x" + std::to_string(h) +
                           " but camera " + std::to_string(c.id) + " is " + std::to_string(c.width) + "x" +
                           std::to_string(c.height) + " (light " + std::to_string(l.id) + ")");
      }
  }
  return capture;
}

void writeRig(const fs::path& folder, const Rig& rig) { writeRig(folder, rig, json::object()); }

void writeRig(const fs::path& folder, const Rig& rig, const json& extraKeys) {
  json j = jsonFromRig(rig);
  for (auto it = extraKeys.begin(); it != extraKeys.end(); ++it)
    if (!j.contains(it.key())) j[it.key()] = it.value();
  // 17 significant digits so a round trip is exact.
  writeFileAtomically(folder / "rig.json", j.dump(2) + "\n");
}

}  // namespace dome
