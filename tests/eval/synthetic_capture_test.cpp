#include "dome/eval/synthetic_capture.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <cmath>

#include "dome/datasets/dome_layout.h"
#include "dome/datasets/shapes.h"
#include "dome/eval/ground_truth_material.h"
#include "dome/render/integrator.h"
#include "support/temp_dir.h"

using namespace dome;
using namespace dome::eval;

namespace {

SynthSpec smallSpec(const std::string& shape, const std::string& material) {
  SynthSpec spec;
  spec.object.shape = shape;
  spec.object.size = 0.08;
  spec.material = makeMesoMaterial(material);
  spec.rings = 3;
  spec.width = 64;
  spec.height = 48;
  spec.halfFloat = false;
  return spec;
}

// Distance from a point to a ray (origin o, unit direction d), and the ray parameter.
double rayDistance(const Eigen::Vector3d& c, const Ray& ray, double* t = nullptr) {
  double s = (c - ray.origin).dot(ray.direction);
  if (t) *t = s;
  return (ray.origin + s * ray.direction - c).norm();
}

}  // namespace

TEST(SyntheticCapture, LambertPlaneMatchesClosedFormRadiance) {
  const double rho = 0.42;
  SynthSpec spec = smallSpec("sample", "plain");
  spec.material.plainAlbedo = Eigen::Vector3d(rho, 0.5 * rho, 0.25 * rho);
  spec.material.plainSpecular = 0;
  spec.pairs = SynthSpec::Pairs::List;
  spec.pairList = {{0, 0}, {3, 3}, {9, 2}, {14, 7}};
  test::TempDir dir;
  writeSyntheticCapture(spec, dir.path());
  Capture capture = readCapture(dir.path());
  const double top = 0.004, half = spec.object.size / 2;
  int checked = 0;
  for (auto [c, l] : spec.pairList) {
    const Camera& camera = capture.rig.camera(c);
    const Light& light = capture.rig.light(l);
    Image image = capture.loadImage(c, l);
    for (int y = 0; y < camera.height; ++y)
      for (int x = 0; x < camera.width; ++x) {
        Ray ray = worldRayFromPixel(camera, {double(x), double(y)});
        double t = (top - ray.origin.z()) / ray.direction.z();
        Eigen::Vector3d p = ray.origin + t * ray.direction;
        if (std::abs(p.x()) > half - 0.002 || std::abs(p.y()) > half - 0.002) continue;  // keep off the edges
        Eigen::Vector3d toLight = light.position - p;
        double r2 = toLight.squaredNorm(), cosTheta = toLight.normalized().z();
        for (int k = 0; k < 3; ++k) {
          double expected = spec.material.plainAlbedo[k] * light.intensity[k] * cosTheta / (M_PI * r2);
          ASSERT_NEAR(image.at(x, y)[k], expected, 1e-4 * expected) << "camera " << c << " light " << l << " pixel " << x << "," << y;
        }
        ++checked;
      }
  }
  EXPECT_GT(checked, 2000);
}

TEST(SyntheticCapture, SphereSilhouettesMatchTheAnalyticProjection) {
  SynthSpec spec = smallSpec("sphere", "plain");
  spec.pairs = SynthSpec::Pairs::Diagonal;
  GroundTruth truth = makeGroundTruth(spec);
  auto scene = makeGroundTruthScene(truth);
  CaptureRenderer renderer(*scene, spec);
  const Eigen::Vector3d centre(0, 0, spec.object.size / 2);
  const double R = spec.object.size / 2;
  int boundary = 0;
  for (const Camera& camera : truth.rig.cameras) {
    const Light* flash = &truth.rig.light(*camera.flash);
    Image image = renderer.renderCamera(camera, {flash})[0];
    double f = camera.K(0, 0);
    for (int y = 0; y < camera.height; ++y)
      for (int x = 0; x < camera.width; ++x) {
        double t;
        double d = rayDistance(centre, worldRayFromPixel(camera, {double(x), double(y)}), &t);
        // One pixel at the sphere's distance, in metres.
        double pixel = t / f;
        bool inside = image.at(x, y)[0] > 0;
        if (d < R - pixel) {
          EXPECT_TRUE(inside) << "camera " << camera.id << " pixel " << x << "," << y;
        }
        if (d > R + pixel) {
          EXPECT_FALSE(inside) << "camera " << camera.id << " pixel " << x << "," << y;
        }
        boundary += std::abs(d - R) <= pixel;
      }
  }
  EXPECT_GT(boundary, 500);
}

TEST(SyntheticCapture, BumpCastsItsShadowWhereTheGeometrySays) {
  // A plane with a spherical bump, lit from a low angle.
  const double R = 0.01;
  const Eigen::Vector3d bump(0, 0, 0.004);
  TriangleMesh plane = makePlanarSample(0.08, 0.004, 32);
  TriangleMesh ball = makeIcosphere(R, 6, bump);
  GroundTruth truth;
  truth.surface = mergeMeshes({plane, ball});
  truth.material = makeMesoMaterial("plain");
  auto scene = makeGroundTruthScene(truth);
  SynthSpec spec = smallSpec("sample", "plain");
  spec.width = 160;
  spec.height = 120;
  DomeRigSpec rigSpec;
  rigSpec.directions = {Eigen::Vector3d(0, 0, 1)};
  rigSpec.radius = 0.3;
  rigSpec.width = spec.width;
  rigSpec.height = spec.height;
  rigSpec.focalPx = 280;
  Camera camera = buildDomeRig(rigSpec).cameras[0];
  Light light;
  light.position = Eigen::Vector3d(0.3, 0.1, 0.05);
  light.intensity = Eigen::Vector3d::Ones();
  CaptureRenderer renderer(*scene, spec);
  Image image = renderer.renderCamera(camera, {&light})[0];
  int shadowed = 0, lit = 0;
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      Ray ray = worldRayFromPixel(camera, {double(x), double(y)});
      if (rayDistance(bump, ray) < R + 0.001) continue;  // on (or next to) the bump itself
      double t = (0.004 - ray.origin.z()) / ray.direction.z();
      Eigen::Vector3d p = ray.origin + t * ray.direction;
      if (std::abs(p.x()) > 0.038 || std::abs(p.y()) > 0.038) continue;
      Ray toLight{p, (light.position - p).normalized()};
      double s;
      double d = rayDistance(bump, toLight, &s);
      double pixel = 0.3 / 280;  // metres per pixel on the plane
      if (s <= 0 || std::abs(d - R) < 2 * pixel) continue;  // the shadow's edge, within two pixels
      bool inShadow = d < R;
      EXPECT_EQ(image.at(x, y)[0] == 0.f, inShadow) << "pixel " << x << "," << y;
      (inShadow ? shadowed : lit)++;
    }
  EXPECT_GT(shadowed, 100);
  EXPECT_GT(lit, 1000);
}

TEST(SyntheticCapture, GroundTruthReRendersBitExactly) {
  SynthSpec spec = smallSpec("echinite", "leather");
  spec.object.echinite.latitudeSegments = 24;
  spec.object.echinite.longitudeSegments = 48;
  spec.material.scale = 6;  // coarse grain keeps the test mesh small
  spec.pairs = SynthSpec::Pairs::List;
  spec.pairList = {{1, 1}, {4, 9}};
  test::TempDir dir;
  writeSyntheticCapture(spec, dir.path());
  Capture capture = readCapture(dir.path());
  GroundTruth truth = readGroundTruth(dir.path());
  auto scene = makeGroundTruthScene(truth);
  for (auto [c, l] : spec.pairList) {
    const Camera& camera = capture.rig.camera(c);
    const Light& light = capture.rig.light(l);
    Image stored = capture.loadImage(c, l);
    // Through the renderer's own API: camera ray, intersection, direct lighting
    // with the ground-truth material (no caching).
    int lit = 0;
    for (int y = 0; y < camera.height; ++y)
      for (int x = 0; x < camera.width; ++x) {
        Ray ray = worldRayFromPixel(camera, captureSamplePosition(x, y, 0, 1, spec.seed, c));
        render::Vec3 d = ray.direction.cast<float>();
        auto hit = scene->intersect(ray.origin.cast<float>(), d);
        render::RGB L = hit ? render::directLighting(*scene, *hit, -d, light) : render::RGB::Zero();
        for (int k = 0; k < 3; ++k) ASSERT_EQ(stored.at(x, y)[k], L[k]) << "pixel " << x << "," << y;
        lit += L[0] > 0;
      }
    EXPECT_GT(lit, 100);
  }
}

TEST(SyntheticCapture, EveryLightMatchesTheRendererBitExactly) {
  // The capture shades all lights of a point at once, in vector lanes; each
  // value must be the renderer's directLighting for that light, bit for bit:
  // isotropic and anisotropic GGX, a smooth coat, point lights all around
  // (many behind the surface) and a directional light, and the renderer's
  // shading-normal horizon (render::Horizon::Shading) as well.
  const std::pair<const char*, bool> cases[] = {{"leather", false}, {"fabric", false}, {"plain", false}, {"leather", true}};
  for (auto [name, shadingHorizon] : cases) {
    SynthSpec spec = smallSpec("echinite", name);
    spec.object.echinite.latitudeSegments = 24;
    spec.object.echinite.longitudeSegments = 48;
    spec.material.scale = 6;
    spec.material.plainSpecular = 0.05;
    spec.material.plainAlpha = 1e-4;  // effectively smooth: the diffuse term alone reaches delta lights
    GroundTruth truth = makeGroundTruth(spec);
    auto scene = makeGroundTruthScene(truth);
    if (shadingHorizon) scene->setHorizon(0, render::Horizon::Shading);
    std::vector<Light> extra(2);
    extra[0].type = Light::Type::Directional;
    extra[0].direction = Eigen::Vector3d(0.3, -0.5, 0.8);  // not unit: normalised as the renderer does
    extra[0].irradiance = Eigen::Vector3d(1, 2, 3);
    extra[1].position = Eigen::Vector3d(0.01, 0.0, 0.2);  // close above the object
    std::vector<const Light*> lights;
    for (const Light& l : truth.rig.lights) lights.push_back(&l);
    for (const Light& l : extra) lights.push_back(&l);
    const Camera& camera = truth.rig.cameras[7];
    CaptureRenderer renderer(*scene, spec);
    std::vector<Image> images = renderer.renderCamera(camera, lights);
    ASSERT_EQ(images.size(), lights.size());
    int lit = 0;
    for (int y = 0; y < camera.height; ++y)
      for (int x = 0; x < camera.width; ++x) {
        Ray ray = worldRayFromPixel(camera, captureSamplePosition(x, y, 0, 1, spec.seed, camera.id));
        render::Vec3 d = ray.direction.cast<float>();
        auto hit = scene->intersect(ray.origin.cast<float>(), d);
        for (size_t l = 0; l < lights.size(); ++l) {
          render::RGB L = hit ? render::directLighting(*scene, *hit, -d, *lights[l]) : render::RGB::Zero();
          for (int k = 0; k < 3; ++k)
            ASSERT_EQ(images[l].at(x, y)[k], L[k]) << name << " light " << l << " pixel " << x << "," << y;
          lit += L[0] > 0;
        }
      }
    EXPECT_GT(lit, 2000) << name;
    // Buffers reused from another camera are overwritten everywhere.
    std::vector<Image> fresh = renderer.renderCamera(truth.rig.cameras[0], lights);
    renderer.renderCamera(truth.rig.cameras[0], lights, images);
    for (size_t l = 0; l < lights.size(); ++l) EXPECT_EQ(images[l].pixels, fresh[l].pixels) << name << " light " << l;
  }
}

TEST(SyntheticCapture, InterreflectionAndAntialiasingAreDeterministic) {
  SynthSpec spec = smallSpec("torus", "fabric");
  spec.material.scale = 8;
  spec.samplesPerPixel = 4;
  spec.interreflection = true;
  GroundTruth truth = makeGroundTruth(spec);
  auto scene = makeGroundTruthScene(truth);
  const Camera& camera = truth.rig.cameras[5];
  std::vector<const Light*> lights = {&truth.rig.lights[0], &truth.rig.lights[5], &truth.rig.lights[11]};
  CaptureRenderer a(*scene, spec);
  std::vector<Image> first = a.renderCamera(camera, lights);
  std::vector<Image> again = a.renderCamera(camera, lights);
  SynthSpec direct = spec;
  direct.interreflection = false;
  CaptureRenderer b(*scene, direct);
  std::vector<Image> noBounce = b.renderCamera(camera, lights);
  double gain = 0;
  for (size_t l = 0; l < lights.size(); ++l) {
    EXPECT_EQ(first[l].pixels, again[l].pixels);
    for (size_t i = 0; i < first[l].pixels.size(); ++i) {
      // The bounce only adds light (the torus sees itself through its hole).
      EXPECT_GE(first[l].pixels[i], noBounce[l].pixels[i]);
      gain += first[l].pixels[i] - noBounce[l].pixels[i];
    }
  }
  EXPECT_GT(gain, 0);
}

TEST(SyntheticCapture, CaptureFolderIsCompleteAndValid) {
  SynthSpec spec = smallSpec("sphere", "wood");
  spec.material.scale = 6;  // coarse pores keep the test mesh small
  spec.pairs = SynthSpec::Pairs::Diagonal;
  spec.sensor.quantisation = SensorModel::Quantisation::Srgb8;
  spec.sensor.exposure = 4;
  spec.sensor.noise = true;
  test::TempDir dir;
  SynthResult result = writeSyntheticCapture(spec, dir.path());
  EXPECT_EQ(result.images, 19u);  // the first three rings: 1 + 6 + 12 cameras
  Capture capture = readCapture(dir.path());
  EXPECT_EQ(capture.rig.images.encoding, Encoding::Srgb);
  EXPECT_DOUBLE_EQ(capture.rig.images.scale, 0.25);
  for (const Camera& c : capture.rig.cameras) {
    EXPECT_TRUE(capture.hasImage(c.id, *c.flash));
    EXPECT_FALSE(capture.hasImage(c.id, (*c.flash + 1) % 19));
  }
  for (const char* f : {"base.ply", "surface.ply", "material.json", "generator.json"})
    EXPECT_TRUE(std::filesystem::exists(dir.path() / "groundtruth" / f)) << f;
  GroundTruth truth = readGroundTruth(dir.path());
  EXPECT_EQ(truth.material.kind, MesoMaterial::Kind::Wood);
  EXPECT_EQ(truth.parameters["pairs"], "diagonal");
}
