// Test fixtures: dome rigs and flash images of analytic shapes rendered with
// the ray caster (the eval stage's generator is written separately, so the
// recon tests make their own diagonal images).
#pragma once
#include "dome/datasets/capture.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/image.h"
#include "dome/datasets/ray_caster.h"
#include "dome/datasets/shapes.h"
#include "dome/recon/carve.h"
#include "dome/recon/silhouette.h"

#include <algorithm>
#include <filesystem>
#include <vector>

namespace dome::test {

// A dome of the first `rings` Bonn rings around a target at height `targetZ`.
inline Rig smallDomeRig(int rings, int width, int height, double focalPx, double radius = 1.0, double targetZ = 0.1) {
  DomeRigSpec spec;
  spec.directions = bonnDomeDirections(rings);
  spec.width = width;
  spec.height = height;
  spec.focalPx = focalPx;
  spec.radius = radius;
  spec.target = Eigen::Vector3d(0, 0, targetZ);
  return buildDomeRig(spec);
}

// The camera's own flash image: |cos| shading of the first hit plus a little
// ambient, black where the ray misses (no backdrop), averaged over a
// `samples` x `samples` grid in each pixel as a sensor integrates its area
// (so rim pixels are partly lit).
inline Image renderFlashImage(const RayCaster& caster, const Camera& camera, int samples = 3) {
  Image image(camera.width, camera.height);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      float sum = 0;
      for (int sy = 0; sy < samples; ++sy)
        for (int sx = 0; sx < samples; ++sx) {
          Eigen::Vector2d pixel(x - 0.5 + (sx + 0.5) / samples, y - 0.5 + (sy + 0.5) / samples);
          Ray ray = worldRayFromPixel(camera, pixel);
          Eigen::Vector3f d = ray.direction.cast<float>();
          RayHit hit = caster.intersect(ray.origin.cast<float>(), d);
          if (hit.valid()) sum += 0.05f + 0.9f * std::abs(hit.geometricNormal.normalized().dot(d));
        }
      float shade = sum / float(samples * samples);
      float* p = image.at(x, y);
      p[0] = 0.8f * shade, p[1] = 0.7f * shade, p[2] = 0.6f * shade;
    }
  return image;
}

// The lens's point spread, as a 3 x 3 box: light of the rim spills one pixel
// outward, as in a real camera (so a low threshold gives a silhouette that
// contains the object's projection, which the visual hull relies on).
inline Image blur3x3(const Image& in) {
  Image out(in.width, in.height);
  for (int y = 0; y < in.height; ++y)
    for (int x = 0; x < in.width; ++x)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int xx = std::clamp(x + dx, 0, in.width - 1), yy = std::clamp(y + dy, 0, in.height - 1);
          for (int c = 0; c < 3; ++c) out.at(x, y)[c] += in.at(xx, yy)[c] / 9.f;
        }
  return out;
}

// The exact silhouette of a mesh: the pixel centre's ray hits it.
inline recon::Mask renderMask(const RayCaster& caster, const Camera& camera) {
  recon::Mask mask(camera.width, camera.height);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      Ray ray = worldRayFromPixel(camera, Eigen::Vector2d(x, y));
      mask.at(x, y) = caster.intersect(ray.origin.cast<float>(), ray.direction.cast<float>()).valid();
    }
  return mask;
}

inline std::vector<recon::Mask> renderMasks(const TriangleMesh& mesh, const Rig& rig) {
  RayCaster caster(mesh);
  std::vector<recon::Mask> masks(rig.cameras.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < int(rig.cameras.size()); ++i) masks[i] = renderMask(caster, rig.cameras[i]);
  return masks;
}

// A capture folder holding only the diagonal (each camera under its own flash).
inline void writeFlashCapture(const std::filesystem::path& folder, const Rig& rig, const TriangleMesh& mesh,
                              int samples = 3) {
  RayCaster caster(mesh);
  writeRig(folder, rig);
  std::vector<Image> images(rig.cameras.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < int(rig.cameras.size()); ++i) images[i] = blur3x3(renderFlashImage(caster, rig.cameras[i], samples));
  Capture capture{folder, rig};
  for (size_t i = 0; i < rig.cameras.size(); ++i) {
    std::filesystem::path path = capture.imagePath(rig.cameras[i].id, *rig.cameras[i].flash);
    std::filesystem::create_directories(path.parent_path());
    writeExr(path, images[i]);
  }
}

// Voxels whose occupancy differs between two carvings of one grid.
inline size_t differingVoxels(const recon::Occupancy& a, const recon::Occupancy& b) {
  size_t n = 0;
  for (size_t i = 0; i < a.inside.size(); ++i) n += a.inside[i] != b.inside[i];
  return n;
}

}  // namespace dome::test
