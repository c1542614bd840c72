// The benchmark scene: 151 Bonn-dome views of 1024 x 768 looking at a blob
// (a union of spheres), with exact analytic masks (ray-sphere tests per pixel).
#pragma once
#include "dome/datasets/dome_layout.h"
#include "dome/recon/silhouette.h"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

namespace dome::bench {

struct BenchScene {
  Rig rig;
  std::vector<recon::Mask> masks;
};

inline const std::vector<std::pair<Eigen::Vector3d, double>>& blobBalls() {
  static const std::vector<std::pair<Eigen::Vector3d, double>> balls = {
      {{0.0, 0.0, 0.12}, 0.10}, {{0.07, 0.02, 0.08}, 0.06}, {{-0.05, 0.06, 0.15}, 0.05},
      {{0.02, -0.07, 0.05}, 0.05}, {{-0.06, -0.03, 0.2}, 0.04}};
  return balls;
}

// The masks take ~10 CPU s to make; with DOME_RECON_BENCH_CACHE set to a
// folder they are kept there (raw bytes) and read back by later runs.
inline BenchScene makeBenchScene(int width = 1024, int height = 768) {
  BenchScene scene;
  DomeRigSpec spec;
  spec.width = width;
  spec.height = height;
  spec.focalPx = 1920.0 * width / 1024;
  spec.target = Eigen::Vector3d(0, 0, 0.12);
  scene.rig = buildDomeRig(spec);
  scene.masks.resize(scene.rig.cameras.size());
  std::string cache;
  if (const char* dir = std::getenv("DOME_RECON_BENCH_CACHE"))
    cache = std::string(dir) + "/blob_" + std::to_string(width) + "x" + std::to_string(height) + ".masks";
  if (!cache.empty())
    if (std::FILE* f = std::fopen(cache.c_str(), "rb")) {
      bool ok = true;
      for (size_t i = 0; i < scene.masks.size() && ok; ++i) {
        scene.masks[i] = recon::Mask(width, height);
        ok = std::fread(scene.masks[i].pixels.data(), 1, scene.masks[i].pixels.size(), f) == scene.masks[i].pixels.size();
      }
      std::fclose(f);
      if (ok) return scene;
    }
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < int(scene.rig.cameras.size()); ++i) {
    const Camera& c = scene.rig.cameras[i];
    recon::Mask m(c.width, c.height);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        Ray ray = worldRayFromPixel(c, Eigen::Vector2d(x, y));
        for (const auto& [centre, radius] : blobBalls()) {
          Eigen::Vector3d oc = ray.origin - centre;
          double b = oc.dot(ray.direction), disc = b * b - (oc.squaredNorm() - radius * radius);
          if (disc >= 0 && -b + std::sqrt(disc) > 0) {
            m.at(x, y) = 1;
            break;
          }
        }
      }
    scene.masks[i] = std::move(m);
  }
  if (!cache.empty())
    if (std::FILE* f = std::fopen(cache.c_str(), "wb")) {
      for (const recon::Mask& m : scene.masks) std::fwrite(m.pixels.data(), 1, m.pixels.size(), f);
      std::fclose(f);
    }
  return scene;
}

}  // namespace dome::bench
