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
  // An 80 mm sphere resting on the holder, the whole Bonn dome at 144 x 108
  // (a capture pixel is 0.8 mm on the sphere, a render pixel 0.8 mm too).
  run("eval synth -o " + d + "capture --object sphere --size 0.08 --material plain --material-json " + d +
          "lambert.json --flat --rings 10 --width 144 --height 108",
      log);
  run("recon hull " + d + "capture --resolution 144 --smooth 10 --faces 3000 --out " + d + "hull.ply", log);
  run("btf fit " + d + "capture " + d + "hull.ply -o " + d + "measured.btf --uv-mesh " + d + "hull_uv.ply --atlas 64 --rings 10",
      log);
  // Lambert reflectance in a frame tilted by a small angle is linear in the
  // tilt (rho / pi times the true normal dotted with the light), so one
  // cluster with three components spans every texel's ABRDF.
  run("btf complete " + d + "measured.btf " + d + "completed.btf --method lpca -k 1 -c 3", log);
  // Compression on its defaults, as a user runs it. Three components are not
  // enough here: the measured entries carry what is not linear in the tilt
  // (the clamp at the texel's horizon, the hull's lumps, grazing pixels that
  // mix in the backdrop), and one cluster of three renders this view 1.6%
  // off where the uncompressed BTF is 1.1% off (lit interior).
  run("btf compress " + d + "completed.btf " + d + "lpca.btf --codec lpca", log);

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
  double objectTruth = 0, objectRecon = 0, objectError = 0;
  double interiorTruth = 0, interiorRecon = 0, interiorError = 0, litTruth = 0, litError = 0, peak = 0;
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
      objectTruth += t, objectRecon += r, objectError += std::abs(r - t);
      // The interior: two pixels from the silhouette. There the hull and the
      // sphere must differ: the silhouettes are thresholds of capture pixels
      // the sphere covers partly, so the hull's outline is off by up to a
      // capture pixel (0.8 mm, one render pixel) and its normals turn away.
      bool interior = true;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) interior = interior && isObject(x + dx, y + dy);
      if (!interior) continue;
      interiorTruth += t, interiorRecon += r, interiorError += std::abs(r - t);
      if (t > 0.15 * peak) litTruth += t, litError += std::abs(r - t);
    }
  ASSERT_GT(interiorTruth, 0);
  double objectRatio = objectRecon / objectTruth, objectL1 = objectError / objectTruth;
  double interiorRatio = interiorRecon / interiorTruth, interiorL1 = interiorError / interiorTruth;
  double litL1 = litError / litTruth;
  RecordProperty("object_mean_ratio", std::to_string(objectRatio));
  RecordProperty("object_relative_l1", std::to_string(objectL1));
  RecordProperty("interior_mean_ratio", std::to_string(interiorRatio));
  RecordProperty("interior_relative_l1", std::to_string(interiorL1));
  RecordProperty("lit_interior_relative_l1", std::to_string(litL1));
  std::printf("object: mean ratio %.4f, relative L1 %.4f; interior: mean ratio %.4f, relative L1 %.4f (lit %.4f)\n",
              objectRatio, objectL1, interiorRatio, interiorL1, litL1);
  // The issue's bound, per pixel: over the object's interior the mean
  // absolute error is within 2% of the truth (measured 1.42%; the lit part
  // 1.17%), and so is the mean (measured 1.1% low: the hull's lumps, which
  // the BTF measured in their frames mostly absorbs, and the interpolation
  // between the dome's directions, up to 15 degrees apart).
  EXPECT_LT(interiorL1, 0.02);
  EXPECT_NEAR(interiorRatio, 1.0, 0.02);
  // With the silhouette band, where the outline is off by up to a pixel and
  // the hull's rim falls just inside the sphere's (thresholded partly
  // covered capture pixels): measured relative L1 3.2%, mean 2.7% low.
  EXPECT_LT(objectL1, 0.06);
  EXPECT_NEAR(objectRatio, 1.0, 0.05);
}
