#include "dome/btf/texel_footprint.h"

#include "dome/datasets/error.h"
#include "dome/datasets/ray_caster.h"

#include <cmath>

namespace dome::btf {

RigFootprint rigFootprint(const TriangleMesh& hull, const Rig& rig) {
  const size_t n = hull.triangleCount();
  RigFootprint out;
  if (n == 0) throw InputError("texel size from the rig: the hull has no triangles");
  if (rig.cameras.empty()) throw InputError("texel size from the rig: the rig has no cameras");
  const RayCaster caster(hull);
  // Per face its area, summed footprint and camera count; summed in face
  // order afterwards, so the result does not depend on the thread count.
  std::vector<double> area(n, 0), footprint(n, 0);
  std::vector<int> cameras(n, 0);
#pragma omp parallel for schedule(dynamic, 256)
  for (long long f = 0; f < (long long)n; ++f) {
    const Eigen::Vector3i& t = hull.triangles[size_t(f)];
    const Eigen::Vector3d a = hull.positions[t[0]].cast<double>(), b = hull.positions[t[1]].cast<double>(),
                          c = hull.positions[t[2]].cast<double>();
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    area[f] = 0.5 * cross.norm();
    if (!(area[f] > 0)) continue;
    const Eigen::Vector3d centroid = (a + b + c) / 3.0, normal = cross.normalized();
    const Eigen::Vector3f origin = centroid.cast<float>();
    const float eps = rayEpsilon(origin);
    for (const Camera& camera : rig.cameras) {
      const Eigen::Vector3d local = cameraFromWorld(camera, centroid);
      if (!(local.z() > 0)) continue;
      const Eigen::Vector2d pixel = pixelFromCamera(camera, local);
      if (!(pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() <= camera.width - 0.5 && pixel.y() <= camera.height - 0.5))
        continue;
      const Eigen::Vector3d toCamera = camera.center() - centroid;
      const double distance = toCamera.norm();
      if (!(normal.dot(toCamera) > 0)) continue;
      if (caster.occluded(origin, (toCamera / distance).cast<float>(), eps, float(distance) - eps)) continue;
      footprint[f] += local.z() / std::sqrt(camera.K(0, 0) * camera.K(1, 1));
      ++cameras[f];
    }
  }
  double weighted = 0, cameraSum = 0;
  for (size_t f = 0; f < n; ++f) {
    out.totalArea += area[f];
    if (cameras[f] == 0) continue;
    ++out.seenFaces;
    out.seenArea += area[f];
    weighted += area[f] * footprint[f] / cameras[f];
    cameraSum += area[f] * cameras[f];
  }
  if (out.seenFaces == 0) throw InputError("texel size from the rig: no face of the hull is seen by any camera");
  out.texelSize = weighted / out.seenArea;
  out.meanCamerasPerFace = cameraSum / out.seenArea;
  return out;
}

}  // namespace dome::btf
