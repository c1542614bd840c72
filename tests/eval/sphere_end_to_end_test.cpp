// End to end on the synthetic sphere with a flat Lambert material: capture
// (all 151 x 151 pairs), visual hull, atlas and BTF measurement, completion,
// then a render of hull + BTF from a camera that is not in the rig under a
// point light that is not a flash, against the ground truth rendered by the
// same renderer from groundtruth/. Every stage runs as its own process
// through `dome`, exactly as from the shell.
#include <gtest/gtest.h>

#include "dome/datasets/image.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/ray_caster.h"
#include "dome/render/scene.h"
#include "support/temp_dir.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void run(const std::string& arguments, const fs::path& log) {
  std::string command = std::string(DOME_EXE) + " " + arguments + " -q >> " + log.string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command << "\n(see " << log << ")";
}

Eigen::Vector3d onSphere(double thetaDeg, double phiDeg, double distance, const Eigen::Vector3d& centre) {
  double t = thetaDeg * M_PI / 180, p = phiDeg * M_PI / 180;
  return centre + distance * Eigen::Vector3d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
}

json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

double luminance(const dome::Image& image, int x, int y) {
  const float* p = image.at(x, y);
  return (double(p[0]) + p[1] + p[2]) / 3;
}

}  // namespace

TEST(EndToEnd, LambertSphereNovelViewAndLightMatchesGroundTruth) {
  dome::test::TempDir dir;
  fs::path log = dir / "log.txt";
  {
    std::ofstream material(dir / "lambert.json");
    material << R"({"kind": "plain", "plain_albedo": [0.6, 0.5, 0.4], "plain_specular": 0.0})";
  }
  std::string d = dir.path().string() + "/";
  // An 80 mm sphere resting on the holder, the whole Bonn dome at 96 x 72.
  run("eval synth -o " + d + "capture --object sphere --size 0.08 --material plain --material-json " + d +
          "lambert.json --flat --rings 10 --width 96 --height 72",
      log);
  run("recon hull " + d + "capture --resolution 96 --smooth 10 --faces 3000 --out " + d + "hull.ply", log);
  run("btf fit " + d + "capture " + d + "hull.ply -o " + d + "measured.btf --uv-mesh " + d + "hull_uv.ply --atlas 64 --rings 10",
      log);
  // Lambert reflectance in a frame tilted by a small angle is linear in the
  // tilt (rho / pi times the true normal dotted with the light), so one
  // cluster with three components spans every texel's ABRDF.
  run("btf complete " + d + "measured.btf " + d + "completed.btf --method lpca -k 1 -c 3", log);
  run("btf compress " + d + "completed.btf " + d + "lpca.btf --codec lpca -k 1 -c 3", log);

  // A camera between the rig's rings and azimuths, a light that is no flash.
  const Eigen::Vector3d centre(0, 0, 0.04);
  json camera{{"eye", vec(onSphere(50, 17, 0.4, centre))}, {"target", vec(centre)}, {"up", {0, 0, 1}},
              {"fovY", 15.0}, {"width", 128}, {"height", 96}};
  json light{{"type", "point"}, {"position", vec(onSphere(33, -64, 0.5, centre))}, {"intensity", {0.5, 0.5, 0.5}}};
  auto writeScene = [&](const std::string& name, const std::string& mesh, const json& material, const std::string& horizon) {
    json scene{{"meshes", json::array({{{"file", d + mesh}, {"material", material}, {"horizon", horizon}}})},
               {"lights", json::array({light})},
               {"camera", camera},
               {"render", {{"spp", 16}, {"maxDepth", 1}, {"seed", 1}}}};
    std::ofstream(dir / (name + ".json")) << scene.dump(2);
  };
  // The hull is a low-poly stand-in for a smooth surface: its shading normals decide the horizon.
  writeScene("recon", "hull_uv.ply", {{"type", "btf"}, {"file", d + "lpca.btf"}}, "shading");
  writeScene("truth", "capture/groundtruth/surface.ply",
             {{"type", "groundtruth"}, {"file", d + "capture/groundtruth/material.json"}}, "geometric");
  run("render " + d + "recon.json -o " + d + "recon.exr", log);
  run("render " + d + "truth.json -o " + d + "truth.exr", log);

  dome::Image recon = dome::readImage(dir / "recon.exr"), truth = dome::readImage(dir / "truth.exr");
  ASSERT_EQ(recon.width, truth.width);
  ASSERT_EQ(recon.height, truth.height);
  // The object's pixels: camera rays that hit the true sphere.
  auto eye = onSphere(50, 17, 0.4, centre);
  dome::Camera cam = dome::render::makeLookAtCamera(eye, centre, Eigen::Vector3d::UnitZ(), 15.0, 128, 96);
  dome::RayCaster caster(dome::readMesh(dir / "capture" / "groundtruth" / "surface.ply"));
  double sumTruth = 0, sumRecon = 0, sumError = 0, litTruth = 0, litError = 0, peak = 0;
  std::vector<uint8_t> object(size_t(cam.width * cam.height), 0);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      dome::Ray r = dome::worldRayFromPixel(cam, {double(x), double(y)});
      object[size_t(y * cam.width + x)] = caster.intersect(r.origin.cast<float>(), r.direction.cast<float>()).valid();
      peak = std::max(peak, luminance(truth, x, y));
    }
  auto isObject = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < cam.width && y < cam.height && object[size_t(y * cam.width + x)];
  };
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      if (!isObject(x, y)) continue;
      double t = luminance(truth, x, y), r = luminance(recon, x, y);
      sumTruth += t, sumRecon += r, sumError += std::abs(r - t);
      // The lit interior: two pixels from the silhouette (where a hull and a
      // sphere must differ by up to a capture pixel), and lit to at least 15%
      // of the brightest pixel (the terminator's last degrees need light
      // directions beyond the dome's lowest ring, 75 degrees, in texel frames).
      bool interior = true;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) interior = interior && isObject(x + dx, y + dy);
      if (interior && t > 0.15 * peak) litTruth += t, litError += std::abs(r - t);
    }
  ASSERT_GT(sumTruth, 0);
  double meanRatio = sumRecon / sumTruth, relativeL1 = sumError / sumTruth, litRelativeL1 = litError / litTruth;
  RecordProperty("mean_ratio", std::to_string(meanRatio));
  RecordProperty("relative_l1", std::to_string(relativeL1));
  RecordProperty("lit_interior_relative_l1", std::to_string(litRelativeL1));
  std::printf("mean ratio %.4f, relative L1 %.4f (object), %.4f (lit interior)\n", meanRatio, relativeL1, litRelativeL1);
  // The issue's bound: the reconstruction's radiance over the object within 2% of the truth.
  EXPECT_NEAR(meanRatio, 1.0, 0.02);
  // Per pixel, the lumps a 96 x 72 capture leaves on the hull (a capture
  // pixel is 1.2 mm on the sphere) tilt texel frames by a few degrees; the
  // BTF measured in those frames absorbs most of it, the direction
  // interpolation between the dome's 151 directions (up to 15 degrees apart)
  // the rest: measured 2.8% on the lit interior, 9% over the whole object
  // with its silhouette and terminator.
  EXPECT_LT(litRelativeL1, 0.04);
  EXPECT_LT(relativeL1, 0.12);
}
