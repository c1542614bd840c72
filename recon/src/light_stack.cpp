#include "dome/recon/light_stack.h"

#include "dome/datasets/error.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace dome::recon {

Eigen::Vector3d rigCentre(const Rig& rig) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero(), mean = Eigen::Vector3d::Zero();
  for (const Camera& camera : rig.cameras) {
    Eigen::Vector3d d = camera.viewDirection().normalized(), c = camera.center();
    Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * c;
    mean += c;
  }
  if (rig.cameras.empty()) return mean;
  mean /= double(rig.cameras.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(A);
  // Parallel axes leave A singular along them: no point where they meet.
  if (eigen.eigenvalues().minCoeff() < 1e-6 * std::max(1.0, eigen.eigenvalues().maxCoeff())) return mean;
  return A.ldlt().solve(b);
}

namespace {

Eigen::Vector3d towardLight(const Light& light, const Eigen::Vector3d& centre) {
  if (light.type == Light::Type::Directional) return light.direction.normalized();
  Eigen::Vector3d d = light.position - centre;
  return d.norm() > 0 ? d.normalized() : Eigen::Vector3d::UnitZ();
}

}  // namespace

std::vector<int> silhouetteLights(const Capture& capture, const Camera& camera, const Eigen::Vector3d& centre,
                                  const LightStackOptions& options) {
  std::vector<int> ids;
  if (!camera.flash || !capture.hasImage(camera.id, *camera.flash)) return ids;
  ids.push_back(*camera.flash);
  if (options.maxLights == 1) return ids;
  Eigen::Vector3d toCamera = camera.center() - centre;
  toCamera = toCamera.norm() > 0 ? toCamera.normalized() : Eigen::Vector3d::UnitZ();
  const double cosCone = std::cos(options.coneDegrees * M_PI / 180);
  std::vector<std::pair<double, int>> others;  // (-cos angle, id): nearest first
  for (const Light& light : capture.rig.lights) {
    if (light.id == *camera.flash) continue;
    double c = towardLight(light, centre).dot(toCamera);
    if (c >= cosCone && capture.hasImage(camera.id, light.id)) others.emplace_back(-c, light.id);
  }
  std::sort(others.begin(), others.end());
  for (const auto& [negCos, id] : others) {
    if (options.maxLights > 0 && int(ids.size()) >= options.maxLights) break;
    ids.push_back(id);
  }
  return ids;
}

std::optional<Image> loadDarkFrame(const std::filesystem::path& folder, const Camera& camera) {
  char name[32];
  std::snprintf(name, sizeof name, "c%03d.exr", camera.id);
  std::filesystem::path path = folder / name;
  if (!std::filesystem::exists(path)) path = folder / "dark.exr";
  if (!std::filesystem::exists(path)) return std::nullopt;
  Image dark = readImage(path, ImageTransfer::Linear);
  if (dark.width != camera.width || dark.height != camera.height)
    throw InputError(path.string() + ": dark frame is " + std::to_string(dark.width) + "x" +
                     std::to_string(dark.height) + " but camera " + std::to_string(camera.id) + " is " +
                     std::to_string(camera.width) + "x" + std::to_string(camera.height));
  return dark;
}

LightStack loadLightStack(const Capture& capture, const Camera& camera, const std::vector<int>& lightIds,
                          const Image* dark) {
  LightStack stack;
  stack.lightIds = lightIds;
  const float scale = float(capture.rig.images.scale);
  for (size_t k = 0; k < lightIds.size(); ++k) {
    Image image = capture.loadImage(camera.id, lightIds[k]);
    if (k == 0) stack.quantisationStep = quantisationStep(image, capture.rig.images.scale);
    if (dark)
      for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] -= scale * dark->pixels[i];
    stack.planes.push_back(luminancePlane(image));
    const Plane& plane = stack.planes.back();
    if (k == 0) {
      stack.brightest = plane;
    } else {
      for (size_t i = 0; i < plane.values.size(); ++i)
        stack.brightest.values[i] = std::max(stack.brightest.values[i], plane.values[i]);
    }
  }
  return stack;
}

}  // namespace dome::recon
