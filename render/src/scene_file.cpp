#include "dome/render/scene_file.h"

#include "dome/datasets/capture.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"
#include "dome/datasets/json_keys.h"
#include "dome/datasets/shapes.h"
#include "dome/render/materials.h"
#include "dome/render/svbrdf.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <map>
#include <mutex>

namespace dome::render {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const std::string& where, const std::string& what) { throw InputError(where + ": " + what); }

const json& need(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) fail(where, std::string("missing key \"") + key + "\"");
  return j.at(key);
}

// Every quantity of a scene ends up in a float: a number past float's range
// (1e300) would become inf and poison the render without a word.
double floatRange(double v, const std::string& where) {
  if (!(std::abs(v) <= double(std::numeric_limits<float>::max())))
    fail(where, "must be a finite number within a float's range, got " + json(v).dump());
  return v;
}

double number(const json& j, const char* key, const std::string& where, double fallback) {
  if (!j.contains(key)) return fallback;
  if (!j.at(key).is_number()) fail(where + "." + key, "must be a number");
  return floatRange(j.at(key).get<double>(), where + "." + key);
}

// A whole number in [lo, hi], checked as a double before the cast (a double
// past the integer's range made the cast undefined).
int64_t wholeNumber(const json& j, const char* key, const std::string& where, int64_t fallback, int64_t lo,
                    int64_t hi) {
  const double v = number(j, key, where, double(fallback));
  if (!(v >= double(lo) && v <= double(hi)) || v != std::floor(v))
    fail(where + "." + key, "must be a whole number from " + std::to_string(lo) + " to " + std::to_string(hi) +
                                ", got " + json(v).dump());
  return int64_t(v);
}

Eigen::Vector3d vec3(const json& j, const std::string& where) {
  if (j.is_number()) return Eigen::Vector3d::Constant(floatRange(j.get<double>(), where));
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    fail(where, "must be a number or an array of 3 numbers");
  return {floatRange(j[0].get<double>(), where), floatRange(j[1].get<double>(), where),
          floatRange(j[2].get<double>(), where)};
}

RGB rgb(const json& j, const char* key, const std::string& where, const RGB& fallback) {
  if (!j.contains(key)) return fallback;
  return vec3(j.at(key), where + "." + key).cast<float>().array();
}

// An image side: a whole number in [1, kMaxImageSide], checked as a double
// so that 2^31 is not wrapped to a negative int on the way.
int imageSide(const json& j, const char* key, const std::string& where, int fallback) {
  const double v = number(j, key, where, fallback);
  if (!(v >= 1 && v <= kMaxImageSide) || v != std::floor(v))
    fail(where + "." + key, "must be a whole number of pixels from 1 to " + std::to_string(kMaxImageSide) + ", got " +
                                json(v).dump());
  return int(v);
}

fs::path resolve(const fs::path& base, const std::string& p) {
  fs::path path(p);
  return path.is_absolute() ? path : base / path;
}

Texture texture(const json& j, const char* key, const fs::path& base, const std::string& where, const RGB& fallback,
                ImageTransfer transfer) {
  if (!j.contains(key)) return Texture(fallback);
  const json& v = j.at(key);
  if (v.is_string()) return Texture::load(resolve(base, v.get<std::string>()), transfer);
  return Texture(vec3(v, where + "." + key).cast<float>().array().eval());
}

// The keys roughness() reads (conductor and plastic take them).
const std::vector<std::string> kRoughnessKeys = {"roughness", "roughnessU", "roughnessV", "alpha"};

GgxDistribution roughness(const json& j, const std::string& where, float fallback) {
  float r = float(number(j, "roughness", where, fallback));
  float ax = alphaFromRoughness(float(number(j, "roughnessU", where, r)));
  float ay = alphaFromRoughness(float(number(j, "roughnessV", where, r)));
  if (j.contains("alpha")) ax = ay = float(number(j, "alpha", where, 0));
  return {ax, ay};
}

struct MaterialType {
  std::vector<std::string> keys;  // with "type" and "emission"
  MaterialFactory factory;
};

std::vector<std::string> withCommonKeys(std::vector<std::string> keys) {
  keys.push_back("type");
  keys.push_back("emission");
  return keys;
}

std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

std::map<std::string, MaterialType>& registry() {
  static std::map<std::string, MaterialType> r = {
      {"lambert",
       {withCommonKeys({"albedo"}),
        [](const json& j, const fs::path&, const std::string& where) -> std::shared_ptr<const Material> {
         return std::make_shared<LambertMaterial>(rgb(j, "albedo", where, RGB::Constant(0.5f)));
       }}},
      {"conductor",
       {withCommonKeys(plus({"eta", "k", "f0"}, kRoughnessKeys)),
        [](const json& j, const fs::path&, const std::string& where) -> std::shared_ptr<const Material> {
         ConductorFresnel f = j.contains("eta") ? ConductorFresnel::fromIor(rgb(j, "eta", where, RGB::Ones()),
                                                                            rgb(j, "k", where, RGB::Zero()))
                                                : ConductorFresnel::fromF0(rgb(j, "f0", where, RGB::Ones()));
         return std::make_shared<ConductorMaterial>(roughness(j, where, 0.3f), f);
       }}},
      {"plastic",
       {withCommonKeys(plus({"albedo", "specular", "eta"}, kRoughnessKeys)),
        [](const json& j, const fs::path&, const std::string& where) -> std::shared_ptr<const Material> {
         PlasticLobes l;
         l.diffuse = rgb(j, "albedo", where, l.diffuse);
         l.specularTint = rgb(j, "specular", where, l.specularTint);
         l.distribution = roughness(j, where, 0.3f);
         l.eta = float(number(j, "eta", where, 1.5));
         return std::make_shared<RoughPlasticMaterial>(l);
       }}},
      {"svbrdf",
       {withCommonKeys({"albedo", "roughness", "specular", "normal", "eta"}),
        [](const json& j, const fs::path& base, const std::string& where) -> std::shared_ptr<const Material> {
         SvbrdfMaps m;
         m.albedo = texture(j, "albedo", base, where, RGB::Constant(0.5f), ImageTransfer::FromFile);
         m.roughness = texture(j, "roughness", base, where, RGB::Constant(0.5f), ImageTransfer::Linear);
         m.specular = texture(j, "specular", base, where, RGB::Ones(), ImageTransfer::FromFile);
         if (j.contains("normal")) m.normal = texture(j, "normal", base, where, RGB(0.5f, 0.5f, 1.f), ImageTransfer::Linear);
         m.eta = float(number(j, "eta", where, 1.5));
         return std::make_shared<SvbrdfMaterial>(std::move(m));
       }}},
  };
  return r;
}
std::mutex registryMutex;

}  // namespace

void registerMaterialType(const std::string& type, std::vector<std::string> keys, MaterialFactory factory) {
  std::lock_guard<std::mutex> lock(registryMutex);
  registry()[type] = {withCommonKeys(std::move(keys)), std::move(factory)};
}

std::shared_ptr<const Material> materialFromJson(const json& j, const fs::path& baseDir, const std::string& where) {
  if (!j.is_object()) fail(where, "a material must be an object with a \"type\"");
  const json& type = need(j, "type", where);
  if (!type.is_string()) fail(where + ".type", "must be a string");
  MaterialType entry;
  {
    std::lock_guard<std::mutex> lock(registryMutex);
    auto it = registry().find(type.get<std::string>());
    if (it == registry().end()) fail(where + ".type", "unknown material type \"" + type.get<std::string>() + "\"");
    entry = it->second;
  }
  requireKnownKeys(j, entry.keys, where + " (" + type.get<std::string>() + ")");
  std::shared_ptr<const Material> m = entry.factory(j, baseDir, where);
  // Any type may also emit: "emission" is its constant radiance (an area light).
  if (j.contains("emission")) {
    RGB e = rgb(j, "emission", where, RGB::Zero());
    if (!(e >= 0).all() || !e.isFinite().all()) fail(where + ".emission", "must be finite and non-negative");
    if ((e > 0).any()) m = std::make_shared<EmissiveMaterial>(std::move(m), e);
  }
  return m;
}

std::shared_ptr<const Environment> environmentFromJson(const json& j, const fs::path& baseDir, const std::string& where) {
  requireKnownKeys(j, {"rotation", "scale", "file", "constant", "sky"}, where);
  float rotation = float(number(j, "rotation", where, 0) * M_PI / 180);
  float scale = float(number(j, "scale", where, 1));
  if (j.contains("file")) {
    if (!j.at("file").is_string()) fail(where + ".file", "must be a path");
    return ImageEnvironment::load(resolve(baseDir, j.at("file").get<std::string>()), rotation, scale);
  }
  if (j.contains("constant")) return std::make_shared<ConstantEnvironment>(rgb(j, "constant", where, RGB::Ones()) * scale);
  if (j.contains("sky")) {
    const json& s = j.at("sky");
    std::string w = where + ".sky";
    requireKnownKeys(s, {"sunElevation", "sunAzimuth", "sunRadius", "sunRadiance", "zenith", "horizon", "ground", "width"},
                     w);
    SkyParameters p;
    p.sunElevationDegrees = float(number(s, "sunElevation", w, p.sunElevationDegrees));
    p.sunAzimuthDegrees = float(number(s, "sunAzimuth", w, p.sunAzimuthDegrees));
    p.sunAngularRadiusDegrees = float(number(s, "sunRadius", w, p.sunAngularRadiusDegrees));
    p.sunRadiance = rgb(s, "sunRadiance", w, p.sunRadiance) * scale;
    p.zenith = rgb(s, "zenith", w, p.zenith) * scale;
    p.horizon = rgb(s, "horizon", w, p.horizon) * scale;
    p.ground = rgb(s, "ground", w, p.ground) * scale;
    // Bounded: the map is width x width/2 pixels made at load time.
    p.width = int(wholeNumber(s, "width", w, p.width, 1, kMaxSkyWidth));
    return makeSkyEnvironment(p, rotation);
  }
  fail(where, "needs one of \"file\", \"constant\" or \"sky\"");
}

Camera cameraFromJson(const json& j, const fs::path& baseDir, const std::string& where) {
  if (j.contains("rig")) {
    requireKnownKeys(j, {"rig", "id"}, where);
    fs::path rigPath = resolve(baseDir, need(j, "rig", where).get<std::string>());
    fs::path folder = fs::is_directory(rigPath) ? rigPath : rigPath.parent_path();
    Capture capture = readCapture(folder, {false});
    Camera c = capture.rig.camera(int(wholeNumber(j, "id", where, 0, std::numeric_limits<int>::min(),
                                                  std::numeric_limits<int>::max())));
    return c;
  }
  if (j.contains("K")) {
    requireKnownKeys(j, {"K", "R", "t", "distortion", "width", "height"}, where);
    Camera c;
    c.width = imageSide(j, "width", where, 0), c.height = imageSide(j, "height", where, 0);
    try {
      auto K = j.at("K").get<std::vector<std::vector<double>>>();
      auto R = j.at("R").get<std::vector<std::vector<double>>>();
      auto t = j.at("t").get<std::vector<double>>();
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) c.K(r, k) = K.at(r).at(k), c.R(r, k) = R.at(r).at(k);
      c.t = Eigen::Vector3d(t.at(0), t.at(1), t.at(2));
      if (j.contains("distortion")) {
        auto d = j.at("distortion").get<std::vector<double>>();
        for (size_t i = 0; i < 5 && i < d.size(); ++i) c.distortion[i] = d[i];
      }
    } catch (const std::exception&) {
      fail(where, "K and R must be 3x3 arrays and t an array of 3");
    }
    return c;
  }
  requireKnownKeys(j, {"eye", "target", "up", "fovY", "width", "height"}, where);
  const int width = imageSide(j, "width", where, 512), height = imageSide(j, "height", where, 384);
  Eigen::Vector3d eye = vec3(need(j, "eye", where), where + ".eye");
  Eigen::Vector3d target = j.contains("target") ? vec3(j.at("target"), where + ".target") : Eigen::Vector3d::Zero();
  Eigen::Vector3d up = j.contains("up") ? vec3(j.at("up"), where + ".up") : Eigen::Vector3d::UnitZ();
  const double fovY = number(j, "fovY", where, 40);
  const std::string problem = lookAtProblem(eye, target, up, fovY);
  if (!problem.empty()) fail(where, problem);
  return makeLookAtCamera(eye, target, up, fovY, width, height);
}

std::string lookAtProblem(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                          double fovYDegrees) {
  // fovY 0 made Embree abort and eye == target gave a black image without a word (issue 26).
  if (!(fovYDegrees > 0 && fovYDegrees < 180))
    return "fovY must be between 0 and 180 degrees (both excluded), got " + json(fovYDegrees).dump();
  if (!eye.allFinite() || !target.allFinite() || !up.allFinite()) return "eye, target and up must be finite";
  if (eye == target) return "eye and target are the same point: the camera looks nowhere";
  if (up.isZero(0)) return "up must not be the zero vector";
  return "";
}

PixelFilter pixelFilterFromName(const std::string& name) {
  if (name == "box") return PixelFilter::Box;
  if (name == "gaussian") return PixelFilter::Gaussian;
  if (name == "blackman-harris") return PixelFilter::BlackmanHarris;
  throw InputError("unknown pixel filter \"" + name + "\" (box, gaussian, blackman-harris)");
}

void renderSettingsFromJson(const json& j, const std::string& where, RenderSettings& s) {
  requireKnownKeys(j, {"spp", "maxDepth", "rrDepth", "timeLimit", "seed", "filterRadius", "filter", "sampler"}, where);
  constexpr int64_t kIntMax = std::numeric_limits<int>::max();
  s.samplesPerPixel = int(wholeNumber(j, "spp", where, s.samplesPerPixel, 1, kIntMax));
  s.maxDepth = int(wholeNumber(j, "maxDepth", where, s.maxDepth, 0, kIntMax));
  s.russianRouletteDepth = int(wholeNumber(j, "rrDepth", where, s.russianRouletteDepth, 0, kIntMax));
  s.timeLimitSeconds = number(j, "timeLimit", where, s.timeLimitSeconds);
  // Seeds up to 2^53: every one of them is exact in the double JSON gives.
  s.seed = uint64_t(wholeNumber(j, "seed", where, int64_t(s.seed), 0, int64_t(1) << 53));
  s.filterRadius = float(number(j, "filterRadius", where, s.filterRadius));
  if (j.contains("filter")) {
    if (!j.at("filter").is_string()) fail(where + ".filter", "must be a string");
    try {
      s.filter = pixelFilterFromName(j.at("filter").get<std::string>());
    } catch (const InputError& e) {
      fail(where + ".filter", e.what());
    }
  }
  if (j.contains("sampler")) {
    std::string name = j.at("sampler").is_string() ? j.at("sampler").get<std::string>() : "";
    if (name == "sobol") s.sampler = SamplerType::Sobol;
    else if (name == "independent") s.sampler = SamplerType::Independent;
    else fail(where + ".sampler", "must be sobol or independent");
  }
}

SceneFile sceneFromJson(const json& j, const fs::path& baseDir, const std::string& fileName) {
  if (!j.is_object()) fail(fileName, "a scene file is a JSON object");
  requireKnownKeys(j, {"materials", "meshes", "environment", "lights", "camera", "render"}, fileName);
  SceneFile out;
  out.scene = std::make_shared<Scene>();
  std::map<std::string, std::shared_ptr<const Material>> named;
  if (j.contains("materials")) {
    if (!j.at("materials").is_object()) fail(fileName + ": materials", "must be an object of named materials");
    for (auto& [name, m] : j.at("materials").items())
      named[name] = materialFromJson(m, baseDir, fileName + ": materials." + name);
  }
  const json& meshes = need(j, "meshes", fileName);
  if (!meshes.is_array() || meshes.empty()) fail(fileName + ": meshes", "must be a non-empty array");
  for (size_t i = 0; i < meshes.size(); ++i) {
    const json& m = meshes[i];
    std::string where = fileName + ": meshes[" + std::to_string(i) + "]";
    requireKnownKeys(m, {"file", "shape", "center", "radius", "subdivisions", "size", "scale", "translate", "rotate",
                         "material", "normals", "horizon"}, where);
    TriangleMesh mesh;
    if (m.contains("file")) {
      mesh = readMesh(resolve(baseDir, m.at("file").get<std::string>()));
    } else if (m.contains("shape")) {
      std::string shape = m.at("shape").get<std::string>();
      Eigen::Vector3d c = m.contains("center") ? vec3(m.at("center"), where + ".center") : Eigen::Vector3d::Zero();
      if (shape == "sphere") {
        const double radius = number(m, "radius", where, 1);
        if (!(radius > 0)) fail(where + ".radius", "must be positive, got " + json(radius).dump());
        // 4^subdivisions x 20 triangles: bounded so that a typo does not run for hours.
        mesh = makeIcosphere(radius, int(wholeNumber(m, "subdivisions", where, 4, 0, kMaxSphereSubdivisions)), c);
      } else if (shape == "box") {
        Eigen::Vector3d half = m.contains("size") ? Eigen::Vector3d(0.5 * vec3(m.at("size"), where + ".size")) : Eigen::Vector3d::Constant(0.5);
        if (!(half.array() > 0).all()) fail(where + ".size", "must be positive");
        mesh = makeBox(c - half, c + half);
      } else fail(where + ".shape", "unknown shape \"" + shape + "\" (sphere, box)");
    } else {
      fail(where, "needs \"file\" or \"shape\"");
    }
    if (m.contains("scale") || m.contains("translate") || m.contains("rotate")) {
      // p' = R (s p) + t, R from Euler angles in degrees applied about x, then y, then z.
      double s = number(m, "scale", where, 1);
      Eigen::Vector3f t = m.contains("translate") ? vec3(m.at("translate"), where + ".translate").cast<float>().eval()
                                                   : Eigen::Vector3f::Zero().eval();
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      if (m.contains("rotate")) e = vec3(m.at("rotate"), where + ".rotate") * (M_PI / 180);
      Eigen::Matrix3f R = (Eigen::AngleAxisd(e.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(e.y(), Eigen::Vector3d::UnitY()) *
                           Eigen::AngleAxisd(e.x(), Eigen::Vector3d::UnitX())).toRotationMatrix().cast<float>();
      for (auto& p : mesh.positions) p = R * (p * float(s)) + t;
      for (auto& n : mesh.normals) n = R * n;
    }
    // Sums of values each within range can still overflow a float (a large
    // centre plus a large size or translation); Embree must not see them.
    for (const auto& p : mesh.positions)
      if (!p.allFinite()) fail(where, "vertices are not finite once placed (center, size, radius, scale, translate)");
    std::shared_ptr<const Material> material;
    const json& mj = need(m, "material", where);
    if (mj.is_string()) {
      auto it = named.find(mj.get<std::string>());
      if (it == named.end()) fail(where + ".material", "no material named \"" + mj.get<std::string>() + "\"");
      material = it->second;
    } else {
      material = materialFromJson(mj, baseDir, where + ".material");
    }
    NormalMode mode = NormalMode::FromMesh;
    if (m.contains("normals")) {
      std::string n = m.at("normals").get<std::string>();
      if (n == "flat") mode = NormalMode::Flat;
      else if (n == "smooth") mode = NormalMode::Smooth;
      else if (n != "mesh") fail(where + ".normals", "must be mesh, flat or smooth");
    }
    Horizon horizon = Horizon::Geometric;
    if (m.contains("horizon")) {
      std::string h = m.at("horizon").is_string() ? m.at("horizon").get<std::string>() : "";
      if (h == "shading") horizon = Horizon::Shading;
      else if (h != "geometric") fail(where + ".horizon", "must be geometric or shading");
    }
    out.scene->setHorizon(out.scene->addMesh(mesh, material, mode), horizon);
  }
  if (j.contains("environment")) out.scene->setEnvironment(environmentFromJson(j.at("environment"), baseDir, fileName + ": environment"));
  if (j.contains("lights")) {
    const json& lights = j.at("lights");
    for (size_t i = 0; i < lights.size(); ++i) {
      std::string where = fileName + ": lights[" + std::to_string(i) + "]";
      const json& l = lights[i];
      Light light;
      light.id = int(i);
      std::string type = need(l, "type", where).get<std::string>();
      if (type == "point") {
        requireKnownKeys(l, {"type", "position", "intensity"}, where + " (point)");
        light.type = Light::Type::Point;
        light.position = vec3(need(l, "position", where), where + ".position");
        light.intensity = l.contains("intensity") ? vec3(l.at("intensity"), where + ".intensity") : Eigen::Vector3d::Ones();
      } else if (type == "directional") {
        requireKnownKeys(l, {"type", "direction", "irradiance"}, where + " (directional)");
        light.type = Light::Type::Directional;
        light.direction = vec3(need(l, "direction", where), where + ".direction").normalized();
        light.irradiance = l.contains("irradiance") ? vec3(l.at("irradiance"), where + ".irradiance") : Eigen::Vector3d::Ones();
      } else {
        fail(where + ".type", "must be point or directional");
      }
      out.scene->addLight(light);
    }
  }
  out.camera = cameraFromJson(need(j, "camera", fileName), baseDir, fileName + ": camera");
  if (j.contains("render")) renderSettingsFromJson(j.at("render"), fileName + ": render", out.settings);
  out.scene->commit();
  return out;
}

SceneFile loadSceneFile(const fs::path& path) {
  json j = readJsonFile(path);
  try {
    return sceneFromJson(j, path.parent_path(), path.string());
  } catch (const json::exception& e) {
    throw InputError(path.string() + ": " + e.what());
  }
}

}  // namespace dome::render
