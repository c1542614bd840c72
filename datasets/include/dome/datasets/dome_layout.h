// Direction layouts of a camera dome: the 151-direction Bonn layout of the
// capture spec (10 rings), its first N rings, and a rig builder that places
// cameras with co-located flashes on a sphere around a target.
#pragma once
#include "dome/datasets/capture.h"

#include <Eigen/Core>
#include <vector>

namespace dome {

struct DomeRing {
  double thetaDeg;     // polar angle from +z
  int count;           // directions in the ring
  double phiOffsetDeg; // azimuth of the first direction
};

// The spec's table, ring by ring.
const std::vector<DomeRing>& bonnDomeRings();

// Unit directions (z up), ids in spec order: ring by ring, azimuth increasing.
// rings = 10 gives the 151 directions; fewer gives the first N rings.
std::vector<Eigen::Vector3d> bonnDomeDirections(int rings = 10);
std::vector<Eigen::Vector3d> domeDirections(const std::vector<DomeRing>& rings);

struct DomeRigSpec {
  std::vector<Eigen::Vector3d> directions = bonnDomeDirections();
  double radius = 1.0;                          // metres from target to each camera centre
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  int width = 640, height = 480;
  double focalPx = 1200.0;                      // fx = fy; principal point at the image centre
  double flashOffset = 0.0;                     // metres, along the image's up direction
  Eigen::Vector3d flashIntensity = Eigen::Vector3d::Ones();  // W/sr
  std::string name = "dome";
};

// Camera i looks at the target from target + radius * directions[i]; its
// flash is light i. The image's up is world +z (world +y for a camera on the axis).
Rig buildDomeRig(const DomeRigSpec& spec);

}  // namespace dome
