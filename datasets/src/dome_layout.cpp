#include "dome/datasets/dome_layout.h"

#include <cmath>
#include <stdexcept>

namespace dome {

const std::vector<DomeRing>& bonnDomeRings() {
  static const std::vector<DomeRing> rings = {
      {0.0, 1, 0.0},   {11.0, 6, 15.0}, {23.5, 12, 0.0}, {30.0, 12, 15.0}, {37.5, 12, 0.0},
      {45.0, 18, 0.0}, {52.5, 18, 7.5}, {60.0, 24, 0.0}, {67.5, 24, 7.5},  {75.0, 24, 0.0},
  };
  return rings;
}

std::vector<Eigen::Vector3d> domeDirections(const std::vector<DomeRing>& rings) {
  std::vector<Eigen::Vector3d> directions;
  for (const DomeRing& ring : rings) {
    double theta = ring.thetaDeg * M_PI / 180.0;
    for (int i = 0; i < ring.count; ++i) {
      double phi = (ring.phiOffsetDeg + 360.0 * i / ring.count) * M_PI / 180.0;
      directions.emplace_back(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
    }
  }
  return directions;
}

std::vector<Eigen::Vector3d> bonnDomeDirections(int rings) {
  const auto& all = bonnDomeRings();
  if (rings < 1 || rings > int(all.size()))
    throw std::invalid_argument("the Bonn dome has 1 to 10 rings, not " + std::to_string(rings));
  return domeDirections(std::vector<DomeRing>(all.begin(), all.begin() + rings));
}

Rig buildDomeRig(const DomeRigSpec& spec) {
  Rig rig;
  rig.name = spec.name;
  for (size_t i = 0; i < spec.directions.size(); ++i) {
    Eigen::Vector3d direction = spec.directions[i].normalized();
    Eigen::Vector3d eye = spec.target + spec.radius * direction;
    Camera camera;
    camera.id = int(i);
    camera.width = spec.width;
    camera.height = spec.height;
    camera.K << spec.focalPx, 0, (spec.width - 1) / 2.0, 0, spec.focalPx, (spec.height - 1) / 2.0, 0, 0, 1;
    camera.R = lookAtRotation(eye, spec.target, Eigen::Vector3d::UnitZ());
    camera.t = -camera.R * eye;
    camera.flash = int(i);
    rig.cameras.push_back(camera);

    Light flash;
    flash.id = int(i);
    flash.type = Light::Type::Point;
    // The image's up is -y_cam; the flash sits above the lens by flashOffset.
    Eigen::Vector3d up = -camera.R.row(1).transpose();
    flash.position = eye + spec.flashOffset * up;
    flash.intensity = spec.flashIntensity;
    rig.lights.push_back(flash);
  }
  return rig;
}

}  // namespace dome
