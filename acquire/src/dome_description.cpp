#include "dome/acquire/dome_description.h"

#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"
#include "dome/datasets/json_keys.h"

#include <nlohmann/json.hpp>

#include <set>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::acquire {
namespace {

std::map<std::string, std::string> stringMap(const json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where + ": expected an object of widget names to values");
  std::map<std::string, std::string> out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it->is_string())
      out[it.key()] = it->get<std::string>();
    else if (it->is_number())
      out[it.key()] = it->dump();
    else
      throw InputError(where + ": key '" + it.key() + "': expected a string or number");
  }
  return out;
}

double seconds(const json& j, const char* key, double fallback, const std::string& where) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_number() || j[key].get<double>() < 0)
    throw InputError(where + ": key '" + std::string(key) + "': expected a non-negative number of seconds");
  return j[key].get<double>();
}

}  // namespace

const DomeCameraEntry& DomeDescription::camera(int id) const {
  for (const DomeCameraEntry& c : cameras)
    if (c.id == id) return c;
  throw InputError(file.string() + ": no physical camera for rig camera " + std::to_string(id));
}

std::optional<int> DomeDescription::flashLight(int cameraId) const {
  for (const DomeCameraEntry& c : cameras)
    if (c.id == cameraId && c.flash) return c.flash;
  int index = rig.cameraIndex(cameraId);
  if (index < 0) return std::nullopt;
  return rig.cameras[size_t(index)].flash;
}

int DomeDescription::cameraWithFlash(int lightId) const {
  for (const Camera& c : rig.cameras)
    if (flashLight(c.id) == lightId) return c.id;
  return -1;
}

std::map<std::string, std::string> DomeDescription::settingsFor(int cameraId) const {
  std::map<std::string, std::string> out = settings;
  for (const DomeCameraEntry& c : cameras)
    if (c.id == cameraId)
      for (const auto& [k, v] : c.settings) out[k] = v;
  return out;
}

DomeDescription domeDescriptionFromJson(const json& j, const fs::path& file) {
  const std::string where = file.string();
  if (!j.is_object()) throw InputError(where + ": expected a JSON object");
  // A misspelt key would otherwise be ignored and its default used.
  requireKnownKeys(j, {"format", "version", "rig", "bonn", "images", "settings", "flash", "timing", "cameras"}, where);
  if (j.value("format", std::string("dome-description")) != "dome-description")
    throw InputError(where + ": key 'format': expected \"dome-description\"");
  if (j.value("version", 1) != 1) throw InputError(where + ": key 'version': this reader knows version 1");
  DomeDescription d;
  d.file = file;

  if (j.contains("rig")) {
    if (!j["rig"].is_string()) throw InputError(where + ": key 'rig': expected a path to rig.json or a capture folder");
    fs::path rigPath = file.parent_path() / j["rig"].get<std::string>();
    if (fs::is_directory(rigPath)) rigPath /= "rig.json";
    json rj = readJsonFile(rigPath);
    d.rig = rigFromJson(rj, rigPath.string());
  } else if (j.contains("bonn")) {
    const json& b = j["bonn"];
    requireKnownKeys(b, {"rings", "radius", "width", "height", "focal_px", "flash_offset", "name"}, where + ": bonn");
    DomeRigSpec spec;
    spec.directions = bonnDomeDirections(b.value("rings", 10));
    spec.radius = b.value("radius", spec.radius);
    spec.width = b.value("width", spec.width);
    spec.height = b.value("height", spec.height);
    spec.focalPx = b.value("focal_px", spec.focalPx);
    spec.flashOffset = b.value("flash_offset", spec.flashOffset);
    spec.name = b.value("name", std::string("bonn-dome"));
    d.rig = buildDomeRig(spec);
  } else {
    throw InputError(where + ": needs key 'rig' (path to rig.json) or 'bonn' (a generated Bonn layout)");
  }

  if (j.contains("images")) {
    const json& im = j["images"];
    requireKnownKeys(im, {"extension", "encoding"}, where + ": images");
    d.extension = im.value("extension", d.extension);
    std::string encoding = im.value("encoding", std::string("srgb"));
    if (encoding == "srgb")
      d.encoding = Encoding::Srgb;
    else if (encoding == "linear")
      d.encoding = Encoding::Linear;
    else
      throw InputError(where + ": images: key 'encoding': expected \"srgb\" or \"linear\"");
  }
  if (j.contains("settings")) d.settings = stringMap(j["settings"], where + ": settings");
  if (j.contains("flash")) {
    const json& f = j["flash"];
    requireKnownKeys(f, {"widget", "on", "off", "power_widget", "power"}, where + ": flash");
    d.flash.widget = f.value("widget", d.flash.widget);
    d.flash.on = f.value("on", d.flash.on);
    d.flash.off = f.value("off", d.flash.off);
    d.flash.powerWidget = f.value("power_widget", std::string());
    d.flash.power = f.value("power", std::string());
  }
  if (j.contains("timing")) {
    const json& t = j["timing"];
    requireKnownKeys(t, {"arm", "exposure", "download"}, where + ": timing");
    d.timing.arm = seconds(t, "arm", d.timing.arm, where + ": timing");
    d.timing.exposure = seconds(t, "exposure", d.timing.exposure, where + ": timing");
    d.timing.download = seconds(t, "download", d.timing.download, where + ": timing");
  }

  if (!j.contains("cameras") || !j["cameras"].is_array())
    throw InputError(where + ": key 'cameras': missing or not an array");
  std::set<int> ids;
  std::set<std::string> ports, serials;
  for (size_t i = 0; i < j["cameras"].size(); ++i) {
    const json& c = j["cameras"][i];
    std::string at = where + ": cameras[" + std::to_string(i) + "]";
    if (!c.is_object() || !c.contains("id") || !c["id"].is_number_integer())
      throw InputError(at + ": key 'id': missing or not an integer");
    DomeCameraEntry e;
    e.id = c["id"].get<int>();
    at += " (camera " + std::to_string(e.id) + ")";
    requireKnownKeys(c, {"id", "port", "serial", "model", "flash", "settings"}, at);
    if (d.rig.cameraIndex(e.id) < 0) throw InputError(at + ": key 'id': the rig has no such camera");
    if (!ids.insert(e.id).second) throw InputError(at + ": key 'id': listed twice");
    e.port = c.value("port", std::string());
    e.serial = c.value("serial", std::string());
    e.model = c.value("model", std::string());
    if (e.port.empty() && e.serial.empty()) throw InputError(at + ": needs 'port' or 'serial'");
    if (!e.port.empty() && !ports.insert(e.port).second) throw InputError(at + ": key 'port': used twice");
    if (!e.serial.empty() && !serials.insert(e.serial).second) throw InputError(at + ": key 'serial': used twice");
    if (c.contains("flash") && !c["flash"].is_null()) {
      if (!c["flash"].is_number_integer()) throw InputError(at + ": key 'flash': expected a light id");
      e.flash = c["flash"].get<int>();
      if (d.rig.lightIndex(*e.flash) < 0) throw InputError(at + ": key 'flash': the rig has no light " + c["flash"].dump());
    }
    if (c.contains("settings")) e.settings = stringMap(c["settings"], at + ": settings");
    d.cameras.push_back(e);
  }
  for (const Camera& c : d.rig.cameras)
    if (!ids.count(c.id))
      throw InputError(where + ": rig camera " + std::to_string(c.id) + " has no physical camera in 'cameras'");
  std::set<int> flashes;
  for (const Camera& c : d.rig.cameras)
    if (auto f = d.flashLight(c.id); f && !flashes.insert(*f).second)
      throw InputError(where + ": light " + std::to_string(*f) + " is the flash of two cameras");
  return d;
}

DomeDescription readDomeDescription(const fs::path& file) {
  json j = readJsonFile(file);
  return domeDescriptionFromJson(j, file);
}

DomeDescription virtualDomeDescription(const Rig& rig, const std::string& extension, Encoding encoding) {
  DomeDescription d;
  d.file = "virtual dome";
  d.rig = rig;
  d.extension = extension;
  d.encoding = encoding;
  d.timing = {0.0, 0.0, 0.0};
  for (const Camera& c : rig.cameras) {
    DomeCameraEntry e;
    e.id = c.id;
    e.port = "virtual:" + std::to_string(c.id);
    d.cameras.push_back(e);
  }
  return d;
}

}  // namespace dome::acquire
