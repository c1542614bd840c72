// Real cameras through libgphoto2 (USB, PTP/IP, and the "Directory Browse"
// driver over a disk: port, which the tests use): auto-detection, opening by
// port or serial number, configuration widgets, trigger, file-added events,
// download and delete.
#pragma once
#include "dome/acquire/camera_device.h"
#include "dome/acquire/dome_description.h"

#include <memory>
#include <string>
#include <vector>

namespace dome::acquire {

struct DetectedCamera {
  std::string model, port;
};

// Cameras libgphoto2 finds on the USB bus (gp_camera_autodetect).
std::vector<DetectedCamera> detectCameras();

// A camera by libgphoto2 model name and port ("usb:001,004", "ptpip:10.0.0.2",
// "disk:/some/folder" with model "Directory Browse"). Not yet connected.
std::unique_ptr<CameraDevice> openGphoto2Camera(const std::string& model, const std::string& port);

// The physical camera of a dome description entry: by port (model from the
// entry or from detection), else by serial among the detected cameras.
std::unique_ptr<CameraDevice> openDomeCamera(const DomeCameraEntry& entry);

// libgphoto2's version string, e.g. "2.5.30".
std::string gphoto2Version();

}  // namespace dome::acquire
