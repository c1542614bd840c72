// The JSON scene file (format in render/README.md): meshes and their
// materials, environment, lights, camera and render settings. Materials are
// made by named factories so other stages (btf/) can add their own types.
#pragma once
#include "dome/datasets/camera.h"
#include "dome/render/integrator.h"
#include "dome/render/scene.h"

#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace dome::render {

struct SceneFile {
  std::shared_ptr<Scene> scene;  // committed
  Camera camera;
  RenderSettings settings;
};

// `where` names the file and key for InputError messages; `baseDir` resolves relative paths.
using MaterialFactory = std::function<std::shared_ptr<const Material>(
    const nlohmann::json& json, const std::filesystem::path& baseDir, const std::string& where)>;
// Register a material "type" (thread-safe; replaces an existing one of that
// name). `keys`: every key its factory reads; "type" and "emission" are
// added, and a material object with any other key is refused (a misspelt
// key would otherwise be ignored).
void registerMaterialType(const std::string& type, std::vector<std::string> keys, MaterialFactory factory);
std::shared_ptr<const Material> materialFromJson(const nlohmann::json& json, const std::filesystem::path& baseDir,
                                                 const std::string& where);
std::shared_ptr<const Environment> environmentFromJson(const nlohmann::json& json,
                                                       const std::filesystem::path& baseDir,
                                                       const std::string& where);
// The largest image side a scene or dome-render accepts: a bound that keeps
// a mistyped size (1e8) from ending in bad_alloc after a long wait.
constexpr int kMaxImageSide = 32768;
// Bounds on what a scene file makes at load time, so that a mistyped value
// cannot run for hours or exhaust memory: icosphere subdivisions (7: 328
// thousand triangles) and the width of the analytic sky's map (2048: the
// sun disc already spans a dozen pixels).
constexpr int kMaxSphereSubdivisions = 7;
constexpr int kMaxSkyWidth = 2048;
Camera cameraFromJson(const nlohmann::json& json, const std::filesystem::path& baseDir, const std::string& where);
// What is wrong with a look-at camera (fovY outside (0, 180), eye == target,
// a zero up, a non-finite vector), or "" when nothing is; names the keys as
// scene files spell them.
std::string lookAtProblem(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                          double fovYDegrees);
// Apply the "render" object's keys over `settings`.
void renderSettingsFromJson(const nlohmann::json& json, const std::string& where, RenderSettings& settings);
PixelFilter pixelFilterFromName(const std::string& name);  // box | gaussian | blackman-harris; InputError otherwise

SceneFile loadSceneFile(const std::filesystem::path& path);
SceneFile sceneFromJson(const nlohmann::json& json, const std::filesystem::path& baseDir, const std::string& fileName);

}  // namespace dome::render
