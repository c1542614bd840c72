// The small camera interface the capture run drives: open, configure, trigger,
// wait for the new file, download, delete. Two implementations: libgphoto2
// (gphoto2_camera.h) and the simulated dome (virtual_dome.h).
#pragma once
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace dome::acquire {

// A camera operation failed (disconnected, busy, I/O error): the capture run
// retries it and reconnects.
class DeviceError : public std::runtime_error {
 public:
  explicit DeviceError(const std::string& what) : std::runtime_error(what) {}
};
// The camera did not report a new file in time.
class DeviceTimeout : public DeviceError {
 public:
  explicit DeviceTimeout(const std::string& what) : DeviceError(what) {}
};

// A file on the camera's storage.
struct CameraFile {
  std::string folder;  // e.g. "/store_00010001/DCIM/100CANON"
  std::string name;    // e.g. "IMG_0001.JPG"
  std::string path() const { return folder == "/" ? "/" + name : folder + "/" + name; }
};

// One configuration widget (gphoto2's names: imageformat, iso, shutterspeed,
// aperture, flashmode, ...).
struct ConfigEntry {
  std::string name, label;
  std::string type;                  // text, radio, menu, range, toggle, date
  std::string value;                 // as text (ranges and toggles printed as numbers)
  std::vector<std::string> choices;  // radio and menu widgets
  bool readOnly = false;
};

class CameraDevice {
 public:
  virtual ~CameraDevice() = default;

  virtual std::string model() const = 0;
  virtual std::string port() const = 0;
  // Serial number ("" when the camera reports none); needs a connection.
  virtual std::string serial() = 0;

  // (Re)open the connection; DeviceError when the camera cannot be reached.
  virtual void connect() = 0;
  virtual void disconnect() = 0;
  virtual bool connected() const = 0;

  virtual std::vector<ConfigEntry> listConfig() = 0;
  // Nothing when the camera has no widget of that name.
  virtual std::optional<std::string> getConfig(const std::string& name) = 0;
  // False when the camera has no widget of that name; DeviceError when the
  // value is refused.
  virtual bool setConfig(const std::string& name, const std::string& value) = 0;

  // Start an exposure and return at once; the image is announced by
  // waitForFileAdded.
  virtual void triggerCapture() = 0;
  // Block until the camera reports a new file (GP_EVENT_FILE_ADDED); DeviceTimeout after the timeout.
  virtual CameraFile waitForFileAdded(double timeoutSeconds) = 0;
  virtual std::string download(const CameraFile& file) = 0;  // the file's bytes
  virtual void deleteFile(const CameraFile& file) = 0;
  // Every file below a folder, recursively.
  virtual std::vector<CameraFile> listFiles(const std::string& folder = "/") = 0;
};

}  // namespace dome::acquire
