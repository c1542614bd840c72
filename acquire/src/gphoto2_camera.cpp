#include "dome/acquire/gphoto2_camera.h"

#include "dome/datasets/error.h"

#include <gphoto2/gphoto2.h>
#include <gphoto2/gphoto2-version.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <mutex>

namespace dome::acquire {
namespace {

// libgphoto2 loads its driver lists with libltdl, which is not thread-safe:
// every list load and camera init goes through this lock.
std::mutex& libraryMutex() {
  static std::mutex mutex;
  return mutex;
}

std::string resultText(int result) { return gp_result_as_string(result); }

void check(int result, const std::string& what) {
  if (result < GP_OK) {
    if (result == GP_ERROR_TIMEOUT) throw DeviceTimeout(what + ": " + resultText(result));
    throw DeviceError(what + ": " + resultText(result));
  }
}

// Owned libgphoto2 objects, released on scope exit.
struct ListHolder {
  CameraList* list = nullptr;
  ListHolder() { gp_list_new(&list); }
  ~ListHolder() { gp_list_free(list); }
};
struct WidgetHolder {
  CameraWidget* root = nullptr;
  ~WidgetHolder() {
    if (root) gp_widget_free(root);
  }
};

std::string widgetTypeName(CameraWidgetType type) {
  switch (type) {
    case GP_WIDGET_TEXT: return "text";
    case GP_WIDGET_RANGE: return "range";
    case GP_WIDGET_TOGGLE: return "toggle";
    case GP_WIDGET_RADIO: return "radio";
    case GP_WIDGET_MENU: return "menu";
    case GP_WIDGET_DATE: return "date";
    case GP_WIDGET_BUTTON: return "button";
    default: return "section";
  }
}

std::string widgetValue(CameraWidget* widget) {
  CameraWidgetType type;
  gp_widget_get_type(widget, &type);
  switch (type) {
    case GP_WIDGET_TEXT:
    case GP_WIDGET_RADIO:
    case GP_WIDGET_MENU: {
      const char* value = nullptr;
      gp_widget_get_value(widget, &value);
      return value ? value : "";
    }
    case GP_WIDGET_RANGE: {
      float value = 0;
      gp_widget_get_value(widget, &value);
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%g", double(value));
      return buffer;
    }
    case GP_WIDGET_TOGGLE:
    case GP_WIDGET_DATE: {
      int value = 0;
      gp_widget_get_value(widget, &value);
      return std::to_string(value);
    }
    default: return "";
  }
}

class Gphoto2Camera : public CameraDevice {
 public:
  Gphoto2Camera(std::string model, std::string port) : model_(std::move(model)), port_(std::move(port)) {
    context_ = gp_context_new();
  }
  ~Gphoto2Camera() override {
    disconnect();
    gp_context_unref(context_);
  }

  std::string model() const override { return model_; }
  std::string port() const override { return port_; }

  std::string serial() override {
    for (const char* name : {"serialnumber", "eosserialnumber"})
      if (auto value = getConfig(name); value && !value->empty()) return *value;
    return "";
  }

  void connect() override {
    disconnect();
    std::lock_guard<std::mutex> lock(libraryMutex());
    ::Camera* camera = nullptr;
    check(gp_camera_new(&camera), port_ + ": gp_camera_new");
    auto fail = [&](int result, const std::string& what) {
      if (result < GP_OK) {
        gp_camera_free(camera);
        check(result, port_ + ": " + what);
      }
    };
    CameraAbilitiesList* abilitiesList = nullptr;
    gp_abilities_list_new(&abilitiesList);
    int result = gp_abilities_list_load(abilitiesList, context_);
    int index = result < GP_OK ? result : gp_abilities_list_lookup_model(abilitiesList, model_.c_str());
    CameraAbilities abilities;
    if (index >= GP_OK) result = gp_abilities_list_get_abilities(abilitiesList, index, &abilities);
    gp_abilities_list_free(abilitiesList);
    if (index < GP_OK) {
      gp_camera_free(camera);
      throw DeviceError(port_ + ": libgphoto2 has no driver for model \"" + model_ + "\"");
    }
    fail(result, "abilities");
    fail(gp_camera_set_abilities(camera, abilities), "set abilities");

    GPPortInfoList* portList = nullptr;
    gp_port_info_list_new(&portList);
    result = gp_port_info_list_load(portList);
    // A generic entry (e.g. "^disk:") matches any path of its kind.
    int portIndex = result < GP_OK ? result : gp_port_info_list_lookup_path(portList, port_.c_str());
    GPPortInfo info;
    if (portIndex >= GP_OK) result = gp_port_info_list_get_info(portList, portIndex, &info);
    if (portIndex < GP_OK || result < GP_OK) {
      gp_port_info_list_free(portList);
      gp_camera_free(camera);
      throw DeviceError(port_ + ": no such port");
    }
    result = gp_camera_set_port_info(camera, info);
    gp_port_info_list_free(portList);
    fail(result, "set port");
    fail(gp_camera_init(camera, context_), "cannot open camera");
    camera_ = camera;
  }

  void disconnect() override {
    if (!camera_) return;
    gp_camera_exit(camera_, context_);
    gp_camera_free(camera_);
    camera_ = nullptr;
  }
  bool connected() const override { return camera_ != nullptr; }

  std::vector<ConfigEntry> listConfig() override {
    WidgetHolder config;
    int result = gp_camera_get_config(need(), &config.root, context_);
    if (result == GP_ERROR_NOT_SUPPORTED) return {};
    check(result, port_ + ": get config");
    std::vector<ConfigEntry> entries;
    std::function<void(CameraWidget*)> visit = [&](CameraWidget* widget) {
      CameraWidgetType type;
      gp_widget_get_type(widget, &type);
      if (type == GP_WIDGET_WINDOW || type == GP_WIDGET_SECTION) {
        for (int i = 0; i < gp_widget_count_children(widget); ++i) {
          CameraWidget* child = nullptr;
          if (gp_widget_get_child(widget, i, &child) == GP_OK) visit(child);
        }
        return;
      }
      ConfigEntry e;
      const char* text = nullptr;
      gp_widget_get_name(widget, &text);
      e.name = text ? text : "";
      gp_widget_get_label(widget, &text);
      e.label = text ? text : "";
      e.type = widgetTypeName(type);
      e.value = widgetValue(widget);
      int readOnly = 0;
      gp_widget_get_readonly(widget, &readOnly);
      e.readOnly = readOnly != 0;
      if (type == GP_WIDGET_RADIO || type == GP_WIDGET_MENU)
        for (int i = 0; i < gp_widget_count_choices(widget); ++i) {
          const char* choice = nullptr;
          if (gp_widget_get_choice(widget, i, &choice) == GP_OK && choice) e.choices.push_back(choice);
        }
      entries.push_back(e);
    };
    visit(config.root);
    return entries;
  }

  std::optional<std::string> getConfig(const std::string& name) override {
    WidgetHolder config;
    int result = gp_camera_get_config(need(), &config.root, context_);
    if (result == GP_ERROR_NOT_SUPPORTED) return std::nullopt;
    check(result, port_ + ": get config");
    CameraWidget* widget = nullptr;
    if (gp_widget_get_child_by_name(config.root, name.c_str(), &widget) < GP_OK) return std::nullopt;
    return widgetValue(widget);
  }

  bool setConfig(const std::string& name, const std::string& value) override {
    WidgetHolder config;
    int result = gp_camera_get_config(need(), &config.root, context_);
    if (result == GP_ERROR_NOT_SUPPORTED) return false;
    check(result, port_ + ": get config");
    CameraWidget* widget = nullptr;
    if (gp_widget_get_child_by_name(config.root, name.c_str(), &widget) < GP_OK) return false;
    CameraWidgetType type;
    gp_widget_get_type(widget, &type);
    std::string what = port_ + ": set " + name + " = \"" + value + "\"";
    switch (type) {
      case GP_WIDGET_TEXT: check(gp_widget_set_value(widget, value.c_str()), what); break;
      case GP_WIDGET_RADIO:
      case GP_WIDGET_MENU: {
        bool known = false;
        for (int i = 0; i < gp_widget_count_choices(widget) && !known; ++i) {
          const char* choice = nullptr;
          known = gp_widget_get_choice(widget, i, &choice) == GP_OK && choice && value == choice;
        }
        if (!known) throw DeviceError(what + ": not one of the widget's choices");
        check(gp_widget_set_value(widget, value.c_str()), what);
        break;
      }
      case GP_WIDGET_RANGE: {
        float number = std::strtof(value.c_str(), nullptr);
        check(gp_widget_set_value(widget, &number), what);
        break;
      }
      case GP_WIDGET_TOGGLE: {
        int number = std::atoi(value.c_str());
        check(gp_widget_set_value(widget, &number), what);
        break;
      }
      default: throw DeviceError(what + ": widget cannot be set");
    }
    check(gp_camera_set_config(camera_, config.root, context_), what);
    return true;
  }

  void triggerCapture() override { check(gp_camera_trigger_capture(need(), context_), port_ + ": trigger"); }

  CameraFile waitForFileAdded(double timeoutSeconds) override {
    auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeoutSeconds);
    for (;;) {
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      CameraEventType type;
      void* data = nullptr;
      check(gp_camera_wait_for_event(need(), int(left.count()), &type, &data, context_), port_ + ": wait for event");
      if (type == GP_EVENT_FILE_ADDED) {
        auto* path = static_cast<CameraFilePath*>(data);
        CameraFile file{path->folder, path->name};
        std::free(data);
        return file;
      }
      std::free(data);  // other events carry strings or paths we do not need
    }
    throw DeviceTimeout(port_ + ": no new file within " + std::to_string(timeoutSeconds) + " s");
  }

  std::string download(const CameraFile& file) override {
    ::CameraFile* data = nullptr;
    check(gp_file_new(&data), port_ + ": gp_file_new");
    int result = gp_camera_file_get(need(), file.folder.c_str(), file.name.c_str(), GP_FILE_TYPE_NORMAL, data, context_);
    const char* bytes = nullptr;
    unsigned long size = 0;
    if (result >= GP_OK) result = gp_file_get_data_and_size(data, &bytes, &size);
    std::string out = result >= GP_OK ? std::string(bytes, size) : std::string();
    gp_file_unref(data);
    check(result, port_ + ": download " + file.path());
    return out;
  }

  void deleteFile(const CameraFile& file) override {
    check(gp_camera_file_delete(need(), file.folder.c_str(), file.name.c_str(), context_),
          port_ + ": delete " + file.path());
  }

  std::vector<CameraFile> listFiles(const std::string& folder) override {
    std::vector<CameraFile> files;
    std::function<void(const std::string&)> walk = [&](const std::string& path) {
      ListHolder names;
      check(gp_camera_folder_list_files(need(), path.c_str(), names.list, context_), port_ + ": list " + path);
      for (int i = 0; i < gp_list_count(names.list); ++i) {
        const char* name = nullptr;
        gp_list_get_name(names.list, i, &name);
        files.push_back({path, name});
      }
      ListHolder folders;
      check(gp_camera_folder_list_folders(need(), path.c_str(), folders.list, context_), port_ + ": list " + path);
      for (int i = 0; i < gp_list_count(folders.list); ++i) {
        const char* name = nullptr;
        gp_list_get_name(folders.list, i, &name);
        walk(path == "/" ? "/" + std::string(name) : path + "/" + name);
      }
    };
    walk(folder);
    return files;
  }

 private:
  ::Camera* need() {
    if (!camera_) throw DeviceError(port_ + ": not connected");
    return camera_;
  }
  std::string model_, port_;
  GPContext* context_ = nullptr;
  ::Camera* camera_ = nullptr;
};

}  // namespace

std::vector<DetectedCamera> detectCameras() {
  std::lock_guard<std::mutex> lock(libraryMutex());
  GPContext* context = gp_context_new();
  ListHolder list;
  int result = gp_camera_autodetect(list.list, context);
  gp_context_unref(context);
  check(result, "auto-detect");
  std::vector<DetectedCamera> cameras;
  for (int i = 0; i < gp_list_count(list.list); ++i) {
    const char *model = nullptr, *port = nullptr;
    gp_list_get_name(list.list, i, &model);
    gp_list_get_value(list.list, i, &port);
    cameras.push_back({model ? model : "", port ? port : ""});
  }
  return cameras;
}

std::unique_ptr<CameraDevice> openGphoto2Camera(const std::string& model, const std::string& port) {
  return std::make_unique<Gphoto2Camera>(model, port);
}

std::unique_ptr<CameraDevice> openDomeCamera(const DomeCameraEntry& entry) {
  if (!entry.port.empty()) {
    std::string model = entry.model;
    if (model.empty())
      for (const DetectedCamera& d : detectCameras())
        if (d.port == entry.port) model = d.model;
    if (model.empty())
      throw DeviceError("camera " + std::to_string(entry.id) + ": nothing detected at port " + entry.port +
                        " (give 'model' in the dome description for ports that are not auto-detected)");
    return openGphoto2Camera(model, entry.port);
  }
  for (const DetectedCamera& d : detectCameras()) {
    auto device = openGphoto2Camera(d.model, d.port);
    try {
      device->connect();
      bool match = device->serial() == entry.serial;
      device->disconnect();
      if (match) return device;
    } catch (const DeviceError&) {
      // busy or gone: not the one
    }
  }
  throw DeviceError("camera " + std::to_string(entry.id) + ": no detected camera has serial " + entry.serial);
}

std::string gphoto2Version() {
  const char** version = gp_library_version(GP_VERSION_SHORT);
  return version && version[0] ? version[0] : "";
}

}  // namespace dome::acquire
