#include "dome/eval/observability.h"

#include "dome/datasets/camera.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"

#include <nlohmann/json.hpp>

namespace dome::eval {

bool seenByCamera(const Camera& camera, const RayCaster& occluders, const Eigen::Vector3d& point,
                  const Eigen::Vector3d& normal) {
  const Eigen::Vector3d centre = camera.center();
  if (normal.dot(centre - point) <= 0) return false;
  std::optional<Eigen::Vector2d> pixel = projectToPixel(camera, point);
  if (!pixel) return false;
  if (pixel->x() < -0.5 || pixel->y() < -0.5 || pixel->x() > camera.width - 0.5 || pixel->y() > camera.height - 0.5)
    return false;
  const Eigen::Vector3f p = point.cast<float>();
  const Eigen::Vector3f origin = p + rayEpsilon(p) * normal.cast<float>();
  const Eigen::Vector3f toCamera = centre.cast<float>() - origin;
  const float distance = toCamera.norm();
  return !occluders.occluded(origin, toCamera / distance, 0.f, distance);
}

std::vector<uint8_t> observedByRig(const Rig& rig, const RayCaster& occluders,
                                   const std::vector<Eigen::Vector3d>& points,
                                   const std::vector<Eigen::Vector3d>& normals, ProgressBar* progress) {
  std::vector<uint8_t> seen(points.size(), 0);
#pragma omp parallel for schedule(dynamic, 256)
  for (long long i = 0; i < (long long)points.size(); ++i) {
    for (const Camera& camera : rig.cameras) {
      if (seenByCamera(camera, occluders, points[size_t(i)], normals[size_t(i)])) {
        seen[size_t(i)] = 1;
        break;
      }
    }
    advance(progress);
  }
  return seen;
}

std::vector<uint8_t> observedVertices(const TriangleMesh& mesh, const Rig& rig) {
  std::vector<Eigen::Vector3d> points, normals;
  for (const Eigen::Vector3f& p : mesh.positions) points.push_back(p.cast<double>());
  for (const Eigen::Vector3f& n : computeVertexNormals(mesh)) normals.push_back(n.cast<double>().normalized());
  RayCaster occluders(mesh);
  return observedByRig(rig, occluders, points, normals);
}

Rig readRigFile(const std::filesystem::path& path) {
  std::filesystem::path file = std::filesystem::is_directory(path) ? path / "rig.json" : path;
  nlohmann::json json = readJsonFile(file);
  return rigFromJson(json, file.string());
}

}  // namespace dome::eval
