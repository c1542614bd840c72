#include "dome/btf/rig_layout.h"

#include "dome/datasets/error.h"

#include <algorithm>
#include <cmath>

namespace dome::btf {
namespace {

constexpr float kDegrees = float(180.0 / M_PI);

float angleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kDegrees;
}

float polarDeg(const Eigen::Vector3f& d) { return std::acos(std::clamp(d.z(), -1.f, 1.f)) * kDegrees; }

float median(std::vector<float> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Fill candidates on rings of spacing s down to `lowestDeg`, those where the
// rig leaves the hemisphere uncovered: farther than `gapDeg` from every rig
// direction and lower than the rig's lowest one, or farther than twice the
// gap (a hole inside the rig's extent, wider than its own holes).
std::vector<Eigen::Vector3f> fillDirections(const std::vector<Eigen::Vector3f>& rig, float s, float gapDeg,
                                            float lowestDeg) {
  float rigLowest = 0;
  for (const Eigen::Vector3f& r : rig) rigLowest = std::max(rigLowest, polarDeg(r));
  std::vector<Eigen::Vector3f> fill;
  int rings = std::max(1, int(std::lround(lowestDeg / s)));
  for (int j = 0; j <= rings; ++j) {
    float theta = lowestDeg * float(j) / float(rings) / kDegrees;
    int count = j == 0 ? 1 : std::max(1, int(std::lround(2 * M_PI * std::sin(theta) / (s / kDegrees))));
    float offset = (j % 2) ? 0.5f : 0.f;  // stagger alternate rings
    for (int k = 0; k < count; ++k) {
      float phi = 2.f * float(M_PI) * (float(k) + offset) / float(count);
      Eigen::Vector3f d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      float nearest = 180.f;
      for (const Eigen::Vector3f& r : rig) nearest = std::min(nearest, angleDeg(d, r));
      if ((nearest > gapDeg && polarDeg(d) > rigLowest) || nearest > 2 * gapDeg) fill.push_back(d);
    }
  }
  return fill;
}

std::vector<Eigen::Vector3f> aboveHorizon(std::vector<Eigen::Vector3f> dirs) {
  dirs.erase(std::remove_if(dirs.begin(), dirs.end(), [](const Eigen::Vector3f& d) { return !(d.z() > 1e-6f); }),
             dirs.end());
  return dirs;
}

}  // namespace

std::vector<Eigen::Vector3f> rigCameraDirections(const Rig& rig, const Eigen::Vector3d& centre) {
  std::vector<Eigen::Vector3f> out;
  for (const Camera& c : rig.cameras) out.push_back((c.center() - centre).normalized().cast<float>());
  return aboveHorizon(std::move(out));
}

std::vector<Eigen::Vector3f> rigLightDirections(const Rig& rig, const Eigen::Vector3d& centre) {
  std::vector<Eigen::Vector3f> out;
  for (const Light& l : rig.lights)
    out.push_back(l.type == Light::Type::Point ? Eigen::Vector3f((l.position - centre).normalized().cast<float>())
                                               : l.direction.normalized().cast<float>());
  return aboveHorizon(std::move(out));
}

std::vector<float> nearestNeighbourAngles(const std::vector<Eigen::Vector3f>& directions) {
  std::vector<float> out(directions.size(), 180.f);
  for (size_t i = 0; i < directions.size(); ++i)
    for (size_t j = 0; j < directions.size(); ++j)
      if (i != j) out[i] = std::min(out[i], angleDeg(directions[i], directions[j]));
  return out;
}

DirectionLayout coveringLayout(const std::vector<Eigen::Vector3f>& rigDirections, float spacingDeg, float gapDeg,
                               const RigLayoutOptions& options, const std::string& name) {
  DirectionLayout layout;
  layout.name = name;
  layout.directions = rigDirections;
  float lowest = options.lowestDeg;
  for (const Eigen::Vector3f& d : rigDirections) lowest = std::max(lowest, polarDeg(d));
  lowest = std::min(lowest, 89.f);
  const size_t room = options.maxDirections > rigDirections.size() ? options.maxDirections - rigDirections.size() : 0;
  float s = std::max(spacingDeg, 0.5f);
  for (int attempt = 0; attempt < 200; ++attempt, s *= 1.1f) {
    std::vector<Eigen::Vector3f> fill = fillDirections(rigDirections, s, gapDeg, lowest);
    if (fill.size() <= room) {
      layout.directions.insert(layout.directions.end(), fill.begin(), fill.end());
      return layout;
    }
  }
  return layout;  // no fill fits the budget: the rig's own directions only
}

RigLayout rigLayout(const Rig& rig, const Eigen::Vector3d& centre, const RigLayoutOptions& options) {
  std::vector<Eigen::Vector3f> cameras = rigCameraDirections(rig, centre), lights = rigLightDirections(rig, centre);
  if (cameras.empty() || lights.empty())
    throw InputError("rig \"" + rig.name + "\": no " + std::string(cameras.empty() ? "camera" : "light") +
                     " above the object's horizon, so no common " + (cameras.empty() ? "view" : "light") +
                     " directions can be derived from it");
  std::vector<float> nnCameras = nearestNeighbourAngles(cameras), nnLights = nearestNeighbourAngles(lights);
  std::vector<float> all = nnCameras;
  all.insert(all.end(), nnLights.begin(), nnLights.end());
  // A rig of one camera (or light) has no neighbour: take a Bonn-like 15 degrees.
  all.erase(std::remove(all.begin(), all.end(), 180.f), all.end());
  RigLayout out;
  out.spacingDeg = all.empty() ? 15.f : median(all);
  float largest = all.empty() ? 15.f : *std::max_element(all.begin(), all.end());
  out.maxGapDeg = 1.25f * largest;
  out.views = coveringLayout(cameras, out.spacingDeg, out.maxGapDeg, options, "rig-views");
  out.lights = coveringLayout(lights, out.spacingDeg, out.maxGapDeg, options, "rig-lights");
  out.rigViews = cameras.size();
  out.rigLights = lights.size();
  return out;
}

}  // namespace dome::btf
