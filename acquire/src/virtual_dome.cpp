#include "dome/acquire/virtual_dome.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include <chrono>
#include <cmath>
#include <deque>
#include <sstream>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace dome::acquire {

VirtualImageSource imageSourceFromCapture(const Capture& capture) {
  std::string extension = fs::path(capture.imagePath(0, 0)).extension().string();
  if (!extension.empty() && extension[0] == '.') extension.erase(0, 1);
  return {extension, [capture](int cameraId, int lightId) {
            fs::path path = capture.imagePath(cameraId, lightId);
            if (!fs::exists(path))
              throw DeviceError("virtual dome: the source has no image for camera " + std::to_string(cameraId) +
                                " under light " + std::to_string(lightId) + " (" + path.string() + ")");
            return readFile(path);
          }};
}

VirtualImageSource imageSourceFromCallback(std::function<Image(int, int)> render, const std::string& extension) {
  return {extension, [render, extension](int cameraId, int lightId) {
            static std::atomic<unsigned> counter{0};
            fs::path scratch = fs::temp_directory_path() / ("dome-virtual-" + std::to_string(getpid()) + "-" +
                                                            std::to_string(counter++) + "." + extension);
            Image image = render(cameraId, lightId);
            if (extension == "exr")
              writeExr(scratch, image);
            else
              writeImage(scratch, image, ImageTransfer::Srgb, 8);
            std::string bytes = readFile(scratch);
            std::error_code ignored;
            fs::remove(scratch, ignored);
            return bytes;
          }};
}

VirtualFault parseVirtualFault(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream stream(text);
  for (std::string part; std::getline(stream, part, ':');) parts.push_back(part);
  auto bad = [&](const std::string& why) -> InputError {
    return InputError("fault \"" + text + "\": " + why + " (expected camera:disconnect|timeout|corrupt:exposure[:seconds])");
  };
  if (parts.size() < 3 || parts.size() > 4) throw bad("wrong number of fields");
  VirtualFault fault;
  try {
    size_t used = 0;
    fault.camera = std::stoi(parts[0], &used);
    if (used != parts[0].size()) throw bad("camera is not an integer");
    fault.exposure = std::stoi(parts[2], &used);
    if (used != parts[2].size() || fault.exposure < 0) throw bad("exposure is not a count");
    if (parts.size() == 4) {
      fault.seconds = std::stod(parts[3], &used);
      if (used != parts[3].size() || !(fault.seconds >= 0)) throw bad("seconds is not a duration");
    }
  } catch (const std::logic_error&) {
    throw bad("not a number");
  }
  if (parts[1] == "disconnect")
    fault.kind = VirtualFault::Kind::Disconnect;
  else if (parts[1] == "timeout")
    fault.kind = VirtualFault::Kind::Timeout;
  else if (parts[1] == "corrupt")
    fault.kind = VirtualFault::Kind::Corrupt;
  else
    throw bad("unknown kind \"" + parts[1] + "\"");
  return fault;
}

struct VirtualDome::State {
  mutable std::mutex mutex;
  std::map<int, bool> flashArmed;  // camera id -> flashmode On
  std::map<std::pair<int, int>, int> exposures, downloads;
  int totalExposures = 0;
};

namespace {

void sleepFor(double seconds) {
  if (seconds > 0) std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}

}  // namespace

class VirtualCamera : public CameraDevice {
 public:
  VirtualCamera(VirtualDome& dome, int cameraId) : dome_(dome), cameraId_(cameraId) {
    config_ = {{"imageformat", "Large Fine JPEG"}, {"iso", "100"}, {"shutterspeed", "1/125"},
               {"aperture", "8"}, {"flashmode", "Off"}, {"flashcompensation", "0"}};
  }

  std::string model() const override { return "Virtual Dome Camera"; }
  std::string port() const override { return "virtual:" + std::to_string(cameraId_); }
  std::string serial() override {
    check("serial");
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "VIRTUAL-%03d", cameraId_);
    return buffer;
  }

  void connect() override {
    connected_ = false;
    if (Clock::now() < downUntil_) throw DeviceError(port() + ": no camera answers (virtual disconnect)");
    connected_ = true;
  }
  void disconnect() override { connected_ = false; }
  bool connected() const override { return connected_; }

  std::vector<ConfigEntry> listConfig() override {
    check("list config");
    std::vector<ConfigEntry> entries;
    for (const auto& [name, value] : config_) {
      ConfigEntry e{name, name, "text", value, {}, false};
      if (name == "flashmode") {
        e.type = "radio";
        e.choices = {"Off", "On"};
      }
      entries.push_back(e);
    }
    entries.push_back({"serialnumber", "Serial Number", "text", serial(), {}, true});
    return entries;
  }
  std::optional<std::string> getConfig(const std::string& name) override {
    check("get config");
    if (name == "serialnumber") return serial();
    auto it = config_.find(name);
    if (it == config_.end()) return std::nullopt;
    return it->second;
  }
  bool setConfig(const std::string& name, const std::string& value) override {
    check("set config");
    auto it = config_.find(name);
    if (it == config_.end()) return false;
    if (name == "flashmode") {
      if (value != "On" && value != "Off") throw DeviceError(port() + ": flashmode has no choice \"" + value + "\"");
      std::lock_guard<std::mutex> lock(dome_.state_->mutex);
      dome_.state_->flashArmed[cameraId_] = value == "On";
    }
    it->second = value;
    return true;
  }

  void triggerCapture() override {
    check("trigger");
    int exposure = triggers_++;
    for (const VirtualFault& f : dome_.options_.faults) {
      if (f.camera != cameraId_ || f.exposure != exposure) continue;
      if (f.kind == VirtualFault::Kind::Disconnect) {
        downUntil_ = std::isinf(f.seconds) ? Clock::time_point::max()
                                           : Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                                std::chrono::duration<double>(f.seconds));
        connected_ = false;
        throw DeviceError(port() + ": camera disconnected (virtual fault)");
      }
    }
    int light = -1;
    {
      std::lock_guard<std::mutex> lock(dome_.state_->mutex);
      int armed = 0;
      for (const auto& [camera, on] : dome_.state_->flashArmed) {
        if (!on) continue;
        ++armed;
        const Camera& c = dome_.rig_.camera(camera);
        if (c.flash) light = *c.flash;
      }
      if (armed != 1)
        throw DeviceError(port() + ": virtual dome needs exactly one armed flash, " + std::to_string(armed) + " are armed");
      dome_.state_->exposures[{cameraId_, light}]++;
      dome_.state_->totalExposures++;
    }
    char name[32];
    std::snprintf(name, sizeof name, "IMG_%04d.%s", exposure, dome_.source_.extension.c_str());
    Shot shot{light, false, false, Clock::now()};
    for (const VirtualFault& f : dome_.options_.faults)
      if (f.camera == cameraId_ && f.exposure == exposure) {
        if (f.kind == VirtualFault::Kind::Timeout) shot.lost = true;
        if (f.kind == VirtualFault::Kind::Corrupt) shot.corruptOnce = true;
      }
    card_[name] = shot;
    if (!shot.lost) added_.push_back(CameraFile{"/store_00010001/DCIM", name});
  }

  CameraFile waitForFileAdded(double timeoutSeconds) override {
    check("wait for event");
    if (added_.empty()) {
      sleepFor(std::min(timeoutSeconds, 0.05));
      throw DeviceTimeout(port() + ": no new file within " + std::to_string(timeoutSeconds) + " s");
    }
    CameraFile file = added_.front();
    added_.pop_front();
    // The exposure ends exposureSeconds after the trigger.
    double elapsed = std::chrono::duration<double>(Clock::now() - card_[file.name].triggered).count();
    sleepFor(dome_.options_.exposureSeconds - elapsed);
    return file;
  }

  std::string download(const CameraFile& file) override {
    check("download");
    auto it = card_.find(file.name);
    if (it == card_.end()) throw DeviceError(port() + ": no file " + file.path());
    sleepFor(dome_.options_.downloadSeconds);
    std::string bytes = dome_.source_.bytes(cameraId_, it->second.light);
    if (it->second.corruptOnce) {
      // A transfer error: the tail is lost and the rest garbled.
      it->second.corruptOnce = false;
      bytes.resize(bytes.size() / 2);
      for (size_t i = 0; i < bytes.size(); i += 7) bytes[i] = char(bytes[i] ^ 0x5a);
      return bytes;
    }
    std::lock_guard<std::mutex> lock(dome_.state_->mutex);
    dome_.state_->downloads[{cameraId_, it->second.light}]++;
    return bytes;
  }

  void deleteFile(const CameraFile& file) override {
    check("delete");
    if (!card_.erase(file.name)) throw DeviceError(port() + ": no file " + file.path());
  }

  std::vector<CameraFile> listFiles(const std::string& folder) override {
    check("list files");
    std::vector<CameraFile> files;
    for (const auto& [name, shot] : card_)
      if (folder == "/" || folder == "/store_00010001" || folder == "/store_00010001/DCIM")
        files.push_back({"/store_00010001/DCIM", name});
    return files;
  }

 private:
  struct Shot {
    int light;
    bool lost, corruptOnce;
    Clock::time_point triggered;
  };
  void check(const char* what) {
    if (Clock::now() < downUntil_) {
      connected_ = false;
      throw DeviceError(port() + ": " + what + ": camera not reachable (virtual disconnect)");
    }
    if (!connected_) throw DeviceError(port() + ": " + what + ": not connected");
  }

  VirtualDome& dome_;
  int cameraId_;
  bool connected_ = false;
  int triggers_ = 0;
  Clock::time_point downUntil_{};
  std::map<std::string, std::string> config_;
  std::map<std::string, Shot> card_;
  std::deque<CameraFile> added_;
};

VirtualDome::VirtualDome(Rig rig, VirtualImageSource source, VirtualDomeOptions options)
    : rig_(std::move(rig)), source_(std::move(source)), options_(std::move(options)), state_(new State) {
  for (const VirtualFault& f : options_.faults)
    if (rig_.cameraIndex(f.camera) < 0)
      throw InputError("fault names camera " + std::to_string(f.camera) + ", which is not in the rig");
}
VirtualDome::~VirtualDome() = default;

std::unique_ptr<CameraDevice> VirtualDome::open(int cameraId) {
  rig_.camera(cameraId);  // InputError for an unknown id
  return std::make_unique<VirtualCamera>(*this, cameraId);
}

int VirtualDome::exposures(int cameraId, int lightId) const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  auto it = state_->exposures.find({cameraId, lightId});
  return it == state_->exposures.end() ? 0 : it->second;
}
int VirtualDome::downloads(int cameraId, int lightId) const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  auto it = state_->downloads.find({cameraId, lightId});
  return it == state_->downloads.end() ? 0 : it->second;
}
int VirtualDome::totalExposures() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->totalExposures;
}

}  // namespace dome::acquire
