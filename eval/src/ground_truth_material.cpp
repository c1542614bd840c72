#include "dome/eval/ground_truth_material.h"

#include "dome/eval/vertex_colors_material.h"

#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"
#include "dome/render/scene_file.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace dome::eval {

float etaFromF0(double f0) {
  double r = std::sqrt(std::clamp(f0, 0.0, 0.99));
  return float((1 + r) / (1 - r));
}

render::PlasticLobes lobesFromSvbrdf(const SvbrdfSample& s) {
  render::PlasticLobes lobes;
  lobes.diffuse = s.albedo.cast<float>().array();
  lobes.specularTint = render::RGB::Ones();
  lobes.distribution = render::GgxDistribution(float(s.alphaU), float(s.alphaV));
  // A coat with no reflectance would have eta = 1: keep a hair above so the Fresnel term stays defined.
  lobes.eta = std::max(1.0001f, etaFromF0(s.specular));
  return lobes;
}

void registerGroundTruthMaterialType() {
  render::registerMaterialType(
      "groundtruth", {"file"}, [](const nlohmann::json& j, const std::filesystem::path& baseDir, const std::string& where) {
        auto it = j.find("file");
        if (it == j.end() || !it->is_string()) throw InputError(where + ": key 'file': missing or not a string");
        std::filesystem::path path = it->get<std::string>();
        if (path.is_relative()) path = baseDir / path;
        nlohmann::json material = readJsonFile(path);
        return std::make_shared<const GroundTruthMaterial>(mesoMaterialFromJson(material, path.string()));
      });
  // The renderer's tool registers eval's materials through this one call.
  registerVertexColorsMaterialType();
}

}  // namespace dome::eval
