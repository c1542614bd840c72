// A simulated camera dome: one virtual camera per rig camera, each with its
// own flash (the `flashmode` widget). A camera's exposure shows the light of
// whichever flashes are armed when it is triggered; the image comes from a
// source (a capture folder, or a callback that renders it on demand). Faults
// can be injected per camera: a disconnect lasting a given time, an exposure
// whose file never arrives, a corrupt download.
#pragma once
#include "dome/acquire/camera_device.h"
#include "dome/datasets/capture.h"

#include <atomic>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace dome::acquire {

// The file bytes a camera produces for a pair, and their extension ("exr", "jpg").
struct VirtualImageSource {
  std::string extension;
  std::function<std::string(int cameraId, int lightId)> bytes;
};
// Serve the images of an existing capture folder, file for file.
VirtualImageSource imageSourceFromCapture(const Capture& capture);
// Render on demand: the callback's image is encoded as `extension` (exr:
// linear half float; jpg/png/tif: 8-bit sRGB).
VirtualImageSource imageSourceFromCallback(std::function<Image(int cameraId, int lightId)> render,
                                           const std::string& extension);

struct VirtualFault {
  enum class Kind {
    Disconnect,  // from the given exposure on, every operation fails for `seconds` (infinity: for good)
    Timeout,     // that exposure's file never arrives
    Corrupt,     // the first download of that exposure's file returns damaged bytes
  };
  int camera = 0;     // rig camera id
  Kind kind = Kind::Disconnect;
  int exposure = 0;   // 0-based count of this camera's triggers at which the fault strikes
  double seconds = std::numeric_limits<double>::infinity();
};
// "camera:kind:exposure[:seconds]", e.g. "3:disconnect:5:0.5", "2:corrupt:0", "4:timeout:1".
VirtualFault parseVirtualFault(const std::string& text);

struct VirtualDomeOptions {
  double exposureSeconds = 0.0;  // time from trigger to file-added
  double downloadSeconds = 0.0;  // time a download takes
  std::vector<VirtualFault> faults;
};

class VirtualDome {
 public:
  VirtualDome(Rig rig, VirtualImageSource source, VirtualDomeOptions options = {});
  ~VirtualDome();

  const Rig& rig() const { return rig_; }
  // A device for rig camera `cameraId` (port "virtual:<id>", serial "VIRTUAL-<id>").
  std::unique_ptr<CameraDevice> open(int cameraId);

  // Statistics for tests: exposures and successful downloads per (camera, light).
  int exposures(int cameraId, int lightId) const;
  int downloads(int cameraId, int lightId) const;
  int totalExposures() const;

 private:
  friend class VirtualCamera;
  struct State;
  Rig rig_;
  VirtualImageSource source_;
  VirtualDomeOptions options_;
  std::unique_ptr<State> state_;
};

}  // namespace dome::acquire
