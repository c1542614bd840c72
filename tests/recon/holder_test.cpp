// The holder plate against independent truth: captures rendered here (ray
// cast, Lambertian shading with shadows, 2 x 2 samples per pixel, 8-bit sRGB
// with dither) of a sphere resting on a grey plate at z = 0, or on nothing;
// the sphere has a band of a third of the plate's albedo, which under a
// flash looks like the plate in places. The true masks are the sphere's.
#include "dome/datasets/random.h"
#include "dome/recon/silhouette.h"
#include "recon/synthetic.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dome::recon {
namespace {

constexpr double kPlateAlbedo = 0.18, kPlateHalf = 0.3;

struct PlateScene {
  TriangleMesh sphere = makeIcosphere(0.06, 4, Eigen::Vector3d(0, 0, 0.06));
  bool plate = true;
  double albedo(const Eigen::Vector3d& p) const { return p.z() > 0.07 && p.z() < 0.09 ? 0.06 : 0.6; }
};

// Every 5th direction of the Bonn dome (its top, its lowest ring and rings
// between), 0.6 m from the sphere, which spans about 55 px.
Rig holderRig() {
  DomeRigSpec spec;
  std::vector<Eigen::Vector3d> all = bonnDomeDirections(10);
  spec.directions.clear();
  for (size_t i = 0; i < all.size(); i += 5) spec.directions.push_back(all[i]);
  spec.radius = 0.6;
  spec.target = Eigen::Vector3d(0, 0, 0.06);
  spec.width = 96;
  spec.height = 72;
  spec.focalPx = 275;
  spec.flashIntensity = Eigen::Vector3d::Constant(0.3);
  Rig rig = buildDomeRig(spec);
  rig.images.pattern = "images/c{camera:03}/l{light:03}.png";
  rig.images.encoding = Encoding::Srgb;
  return rig;
}

double plateRadianceAlong(const PlateScene& scene, const RayCaster& caster, const Ray& ray, const Light& light) {
  Eigen::Vector3f o = ray.origin.cast<float>(), d = ray.direction.cast<float>();
  RayHit hit = caster.intersect(o, d);
  double tPlate = ray.direction.z() < 0 ? -ray.origin.z() / ray.direction.z() : INFINITY;
  Eigen::Vector3d p, n;
  double albedo;
  if (hit.valid() && hit.t < tPlate) {
    p = ray.origin + double(hit.t) * ray.direction;
    n = hit.geometricNormal.cast<double>().normalized();
    if (n.dot(ray.direction) > 0) n = -n;
    albedo = scene.albedo(p);
  } else if (scene.plate && std::isfinite(tPlate)) {
    p = ray.origin + tPlate * ray.direction;
    if (std::abs(p.x()) > kPlateHalf || std::abs(p.y()) > kPlateHalf) return 0;
    n = Eigen::Vector3d::UnitZ();
    albedo = kPlateAlbedo;
  } else {
    return 0;
  }
  Eigen::Vector3d toLight = light.position - p;
  double dist = toLight.norm();
  Eigen::Vector3d w = toLight / dist;
  double cosine = n.dot(w);
  if (cosine <= 0) return 0;
  Eigen::Vector3f from = (p + 1e-5 * n).cast<float>();
  if (caster.occluded(from, w.cast<float>(), 0.f, float(dist))) return 0;
  return albedo / M_PI * light.intensity.x() * cosine / (dist * dist);
}

// 8-bit sRGB with Blender-like dither (a black backdrop gives codes 0 and 1).
Image renderPlateImage(const PlateScene& scene, const RayCaster& caster, const Camera& camera, const Light& light, uint64_t seed) {
  Rng rng(seed);
  Image image(camera.width, camera.height);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      double sum = 0;
      for (int s = 0; s < 4; ++s) {
        Eigen::Vector2d pixel(x - 0.25 + 0.5 * (s % 2), y - 0.25 + 0.5 * (s / 2));
        sum += plateRadianceAlong(scene, caster, worldRayFromPixel(camera, pixel), light);
      }
      double code = std::round(255 * srgbFromLinear(float(sum / 4)) - 1 + 2.5 * rng.uniformDouble());
      float v = linearFromSrgb(float(std::clamp(code, 0.0, 255.0) / 255));
      for (int c = 0; c < 3; ++c) image.at(x, y)[c] = v;
    }
  return image;
}

// Each camera under its own flash and, with `others`, under every light
// within 50 degrees of it.
void writePlateCapture(const std::filesystem::path& folder, const Rig& rig, const PlateScene& scene, bool others) {
  RayCaster caster(scene.sphere);
  writeRig(folder, rig);
  Capture capture{folder, rig};
  std::vector<std::pair<int, int>> pairs;
  for (const Camera& c : rig.cameras)
    for (const Light& l : rig.lights) {
      Eigen::Vector3d a = (c.center() - Eigen::Vector3d(0, 0, 0.06)).normalized();
      Eigen::Vector3d b = (l.position - Eigen::Vector3d(0, 0, 0.06)).normalized();
      if (l.id == *c.flash || (others && a.dot(b) > std::cos(50 * M_PI / 180))) pairs.emplace_back(c.id, l.id);
    }
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < int(pairs.size()); ++k) {
    auto [cam, light] = pairs[k];
    Image image = renderPlateImage(scene, caster, rig.camera(cam), rig.light(light), hashSeed(cam, light));
    std::filesystem::path path = capture.imagePath(cam, light);
    std::filesystem::create_directories(path.parent_path());
    writeImage(path, image, ImageTransfer::Srgb, 8);
  }
}

struct PlateAgreement {
  size_t missing = 0, extra = 0, truePixels = 0, farExtra = 0;
};

// Wrong pixels against the true masks; `farExtra`: extra pixels more than
// 3 px from every true pixel (the plate's 2 px beside the object stay).
PlateAgreement plateAgreement(const Silhouettes& sil, const std::vector<Mask>& truth, const Rig& rig) {
  PlateAgreement a;
  for (size_t v = 0; v < sil.cameras.size(); ++v) {
    const Mask& t = truth[size_t(rig.cameraIndex(sil.cameras[v].id))];
    const Mask& m = sil.masks[v];
    for (int y = 0; y < m.height; ++y)
      for (int x = 0; x < m.width; ++x) {
        a.truePixels += t.at(x, y);
        if (t.at(x, y) && !m.at(x, y)) ++a.missing;
        if (!t.at(x, y) && m.at(x, y)) {
          ++a.extra;
          bool near = false;
          for (int dy = -3; dy <= 3; ++dy)
            for (int dx = -3; dx <= 3; ++dx) {
              int xx = x + dx, yy = y + dy;
              near |= xx >= 0 && yy >= 0 && xx < m.width && yy < m.height && t.at(xx, yy);
            }
          a.farExtra += !near;
        }
      }
  }
  return a;
}

class Holder : public ::testing::Test {
 protected:
  void SetUp() override {
    rig_ = holderRig();
    truth_ = test::renderMasks(scene_.sphere, rig_);
  }
  Silhouettes run(bool plate, bool others, SilhouetteSourceOptions options = {}) {
    PlateScene scene = scene_;
    scene.plate = plate;
    writePlateCapture(dir_.path(), rig_, scene, others);
    return silhouettesFromCapture(readCapture(dir_.path()), options);
  }
  test::TempDir dir_;
  PlateScene scene_;
  Rig rig_;
  std::vector<Mask> truth_;
};

// The stated accuracy with the plate left out: at most 0.5% of the true
// pixels missing, and every extra pixel within 3 px of the object (the 2 px
// of plate kept beside it, and the rim a filter partly covers; 0.1% allowed
// for the plate's far edge mixed with the backdrop).
void expectAgrees(const PlateAgreement& a, const char* name) {
  std::printf("%s: %zu true pixels, %zu missing, %zu extra (%zu more than 3 px away)\n", name, a.truePixels,
              a.missing, a.extra, a.farExtra);
  EXPECT_LE(double(a.missing), 0.005 * double(a.truePixels)) << name;
  EXPECT_LE(double(a.farExtra), 0.001 * double(a.truePixels)) << name;
}

TEST_F(Holder, PlateIsFoundAndLeftOutUnderTheOwnFlashes) {
  Silhouettes sil = run(true, false);
  ASSERT_TRUE(sil.holder.present);
  EXPECT_NEAR(sil.holder.ratio, kPlateAlbedo / M_PI, 0.03 * kPlateAlbedo / M_PI);
  EXPECT_EQ(sil.cameras.size(), rig_.cameras.size());
  expectAgrees(plateAgreement(sil, truth_, rig_), "diagonal on the plate");
  // The top camera sees the plate to every side of its frame: no backdrop of
  // its own, so it takes the capture's noise.
  ASSERT_EQ(sil.thresholds.front().cameraId, 0);
  EXPECT_TRUE(sil.thresholds.front().pooledNoise);
  EXPECT_GT(sil.thresholds.front().holderPixels, size_t(96 * 72 / 2));
}

TEST_F(Holder, PlateIsLeftOutUnderSeveralLights) {
  Silhouettes sil = run(true, true);
  ASSERT_TRUE(sil.holder.present);
  EXPECT_NEAR(sil.holder.ratio, kPlateAlbedo / M_PI, 0.03 * kPlateAlbedo / M_PI);
  for (const CameraThreshold& t : sil.thresholds) EXPECT_GT(t.lights, 1) << "camera " << t.cameraId;
  expectAgrees(plateAgreement(sil, truth_, rig_), "several lights on the plate");
}

TEST_F(Holder, NoPlateOnABlackBackdrop) {
  Silhouettes sil = run(false, false);
  EXPECT_FALSE(sil.holder.present);
  expectAgrees(plateAgreement(sil, truth_, rig_), "black backdrop");
  for (const CameraThreshold& t : sil.thresholds) EXPECT_FALSE(t.pooledNoise) << "camera " << t.cameraId;
}

TEST_F(Holder, PlateKeptWhenTurnedOff) {
  SilhouetteSourceOptions options;
  options.holder.mode = HolderMode::Off;
  options.skipDegenerate = true;
  Silhouettes sil = run(true, false, options);
  EXPECT_FALSE(sil.holder.present);
  // The plate fills the top cameras' frames: degenerate, and skipped.
  EXPECT_FALSE(sil.skipped.empty());
}

}  // namespace
}  // namespace dome::recon
