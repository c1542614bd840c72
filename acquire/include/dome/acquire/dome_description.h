// The dome description: which physical camera (libgphoto2 port or serial
// number) plays each rig camera, which light its flash is, how a flash is
// switched, the exposure settings to apply, and timings for the plan. The JSON
// format is documented in acquire/README.md.
#pragma once
#include "dome/datasets/capture.h"

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace dome::acquire {

// How a camera's own flash is switched through its configuration.
struct FlashControl {
  std::string widget = "flashmode";
  std::string on = "On", off = "Off";
  std::string powerWidget;  // e.g. "flashcompensation"; empty: leave the power alone
  std::string power;
};

struct DomeCameraEntry {
  int id = 0;               // rig camera id
  std::string port;         // libgphoto2 port, e.g. "usb:001,004" or "ptpip:192.168.1.20"
  std::string serial;       // serial number; opens by serial when no port is given (checked when both are)
  std::string model;        // libgphoto2 model name; empty: as detected
  std::optional<int> flash; // id of the light this camera's flash is; default: the rig camera's flash
  std::map<std::string, std::string> settings;  // per-camera widget values, over the dome-wide ones
};

struct DomeTiming {  // seconds, for the plan's estimate
  double arm = 0.2;       // switching the flashes for a light
  double exposure = 0.5;  // trigger to file-added
  double download = 1.0;  // one image over the camera's link
};

struct DomeDescription {
  std::filesystem::path file;  // where it was read from (for messages)
  Rig rig;                     // from "rig" (a rig.json path) or "bonn" (a generated Bonn layout)
  std::string extension = "jpg";                 // the files the cameras deliver
  Encoding encoding = Encoding::Srgb;            // how those files store values
  std::map<std::string, std::string> settings;   // dome-wide widget values (imageformat, iso, ...)
  FlashControl flash;
  DomeTiming timing;
  std::vector<DomeCameraEntry> cameras;

  const DomeCameraEntry& camera(int id) const;  // InputError naming the id
  // The light each camera's flash is (entry's flash, else the rig's).
  std::optional<int> flashLight(int cameraId) const;
  // The camera whose flash is light `lightId`, or -1.
  int cameraWithFlash(int lightId) const;
  // Dome-wide settings with the camera's own over them.
  std::map<std::string, std::string> settingsFor(int cameraId) const;
};

DomeDescription readDomeDescription(const std::filesystem::path& file);
DomeDescription domeDescriptionFromJson(const nlohmann::json& json, const std::filesystem::path& file);
// A description for a simulated dome over a rig: camera i is "virtual:<i>".
DomeDescription virtualDomeDescription(const Rig& rig, const std::string& extension, Encoding encoding);

}  // namespace dome::acquire
