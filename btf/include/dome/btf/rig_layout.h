// Common directions of a measured BTF derived from the rig itself, so a
// sparse or non-Bonn dome measures on its own sampling.
//
// The views are the rig's camera directions and the lights its light
// directions, as seen from the object's centre (directional lights: their
// direction), read as local directions of a texel that faces +z. A texel that
// faces elsewhere sees the rig turned, so the layout must cover the whole
// hemisphere up to the rig's lowest direction or 75 degrees (the Bonn dome's
// lowest ring), whichever is lower in the sky: where the rig leaves it
// uncovered (farther than the gap from every rig direction and below the
// rig's lowest one, as around a dome whose cameras sit in a cap at the
// zenith; or farther than twice the gap anywhere), fill directions on rings
// are added, at the rig's spacing or, when that would exceed
// `maxDirections`, the coarser spacing that fits.
//
// Spacing: the median over the rig's directions of the angle to the nearest
// other one. Gap: 1.25 x the largest such angle, the distance from a common
// direction to its nearest measured one beyond which the entry is uncovered
// (MeasurementOptions::maxGapDeg). For the 151 Bonn directions: spacing
// 9.4 degrees, gap 13.75, and no fill (every point of the dome is within 8.7
// degrees of a direction), so the layout is the Bonn layout itself.
#pragma once
#include "dome/btf/btf.h"
#include "dome/datasets/capture.h"

#include <Eigen/Core>
#include <vector>

namespace dome::btf {

struct RigLayoutOptions {
  size_t maxDirections = 151;  // per layout (views, lights), fill included; never fewer than the rig's own
  float lowestDeg = 75.f;      // cover the hemisphere at least down to this polar angle
};

struct RigLayout {
  DirectionLayout views, lights;  // named "rig-views" / "rig-lights"
  size_t rigViews = 0, rigLights = 0;  // how many of each are the rig's own (the rest are fill)
  float spacingDeg = 0;                // median nearest-neighbour angle (cameras and lights)
  float maxGapDeg = 0;                 // 1.25 x the largest nearest-neighbour angle
};

// Directions from `centre` to the rig's cameras (or lights), unit, above the
// horizon only (z > 0); directional lights give their direction.
std::vector<Eigen::Vector3f> rigCameraDirections(const Rig& rig, const Eigen::Vector3d& centre);
std::vector<Eigen::Vector3f> rigLightDirections(const Rig& rig, const Eigen::Vector3d& centre);

// Per direction, the angle (degrees) to its nearest other direction.
std::vector<float> nearestNeighbourAngles(const std::vector<Eigen::Vector3f>& directions);

// The rig's directions, then fill directions where the rig leaves the
// hemisphere uncovered (above): rings at spacing s (polar angles 0, s, 2s, ... down to the lowest
// polar angle to cover; round(2 pi sin(theta) / s) per ring), s the smallest
// multiple of 1.1^k x spacingDeg that keeps the total within maxDirections.
DirectionLayout coveringLayout(const std::vector<Eigen::Vector3f>& rigDirections, float spacingDeg, float gapDeg,
                               const RigLayoutOptions& options, const std::string& name);

// Views and lights of a rig seen from `centre`; InputError naming the rig
// when it has no camera or no light above the object's horizon.
RigLayout rigLayout(const Rig& rig, const Eigen::Vector3d& centre, const RigLayoutOptions& options = {});

}  // namespace dome::btf
