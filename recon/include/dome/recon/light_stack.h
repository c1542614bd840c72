// A camera's images under several of the dome's lights, as luminance planes:
// what its silhouette is found in. Each visible point of the object is lit by
// the camera's own flash and by the lights beside it; the brightest of them
// shows it best (dark far parts, grazing rims), while a black backdrop stays
// black under every light. A capture of the diagonal alone gives one light.
#pragma once
#include "dome/datasets/capture.h"
#include "dome/recon/silhouette_threshold.h"

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <vector>

namespace dome::recon {

struct LightStackOptions {
  int maxLights = 16;        // per camera, its own flash included; 1: the own flash only; 0: no limit
  double coneDegrees = 60;   // lights further than this from the camera, seen from the rig's centre, are not used
};

// The point nearest to every camera's optical axis in the least-squares
// sense (where a dome's cameras look); the mean camera centre when the axes
// are (nearly) parallel.
Eigen::Vector3d rigCentre(const Rig& rig);

// The lights whose images a camera's silhouette combines: its own flash
// first, then the other lights with an image of this camera within the cone
// around the camera's direction from `centre`, nearest first, at most
// maxLights in all. Empty when the camera has no image under its own flash.
std::vector<int> silhouetteLights(const Capture& capture, const Camera& camera, const Eigen::Vector3d& centre,
                                  const LightStackOptions& options);

// Dark frames as dome-acquire names them (acquire/README.md): DIR/c<id:03>.exr
// for one camera, else DIR/dark.exr for all; linear values before the
// capture's scale. Nothing when neither exists; InputError when one exists
// with another size than the camera's.
std::optional<Image> loadDarkFrame(const std::filesystem::path& folder, const Camera& camera);

struct LightStack {
  std::vector<int> lightIds;
  std::vector<Plane> planes;  // luminance under each light, dark frame subtracted
  Plane brightest;            // per pixel, the maximum over the lights
  double quantisationStep = 0;  // of the own-flash image, before the dark frame (quantisationStep())
};

// `dark`: the camera's dark frame or null; subtracted from every image after
// the capture's scale is applied to it too.
LightStack loadLightStack(const Capture& capture, const Camera& camera, const std::vector<int>& lightIds,
                          const Image* dark);

}  // namespace dome::recon
