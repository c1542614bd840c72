// The path tracer against independent truth: closed-form and quadrature
// radiance, and bit-identical determinism across thread counts.
#include "dome/datasets/shapes.h"
#include "dome/render/integrator.h"
#include "dome/render/materials.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

namespace dome::render {
namespace {

// Mean over pixels where the camera hit geometry (depth AOV > 0).
double meanOverHits(const Film& f, int channel = 1) {
  double sum = 0;
  int n = 0;
  for (int i = 0; i < f.width * f.height; ++i)
    if (f.depth.pixels[3 * size_t(i)] > 0) sum += f.color.pixels[3 * size_t(i) + channel], ++n;
  return n ? sum / n : 0;
}

TEST(Integrator, WhiteFurnace) {
  // A closed, non-convex mesh (inter-reflections) of albedo-1 Lambert under a
  // constant environment of radiance 1 is invisible: 1 everywhere.
  Scene scene;
  scene.addMesh(makeTorus(1.0, 0.45, 40, 20), std::make_shared<LambertMaterial>(RGB::Ones()), NormalMode::Flat);
  scene.setEnvironment(std::make_shared<ConstantEnvironment>(RGB::Ones()));
  scene.commit();
  Camera cam = makeLookAtCamera({0, -3.2, 2.2}, {0, 0, 0}, {0, 0, 1}, 45, 32, 24);
  RenderSettings s;
  s.samplesPerPixel = 96, s.maxDepth = 64, s.threads = 2;
  Film f = render(scene, cam, s);
  int hits = 0;
  for (int i = 0; i < f.width * f.height; ++i) {
    if (f.depth.pixels[3 * size_t(i)] == 0) continue;
    ++hits;
    for (int c = 0; c < 3; ++c) {
      float v = f.color.pixels[3 * size_t(i) + c], sd = std::sqrt(f.variance.pixels[3 * size_t(i) + c]);
      ASSERT_NEAR(v, 1.f, 5 * sd + 1e-4f) << "pixel " << i;
    }
  }
  EXPECT_GT(hits, 200);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(meanOverHits(f, c), 1.0, 0.005);
}

TEST(Integrator, PbrtInwardSphereWithPointLight) {
  // pbrt-v4's analytic test: inside a Kd = 0.5 sphere of radius 1, a point
  // light of intensity pi at the centre gives radiance L with
  // L = Kd / pi (I / r^2 + pi L), so L = 1 everywhere.
  Scene scene;
  scene.addMesh(makeIcosphere(1.0, 5), std::make_shared<LambertMaterial>(RGB::Constant(0.5f)), NormalMode::Flat);
  Light light;
  light.position = Eigen::Vector3d::Zero();
  light.intensity = Eigen::Vector3d::Constant(M_PI);
  scene.addLight(light);
  scene.commit();
  Camera cam = makeLookAtCamera({0.2, -0.1, 0.1}, {1, 0.5, 0.2}, {0, 0, 1}, 90, 32, 32);
  RenderSettings s;
  s.samplesPerPixel = 32, s.maxDepth = 200, s.threads = 2;
  Film f = render(scene, cam, s);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(meanOverHits(f, c), 1.0, 0.01);
  EXPECT_NEAR(f.albedo.pixels[0], 0.5f, 1e-6f);
}

TEST(Integrator, PbrtInwardSphereWithEmission) {
  // pbrt-v4's analytic test, emission variant: inside a closed sphere with
  // Kd = 0.5 that emits Le = 0.5 everywhere, L = Le + Kd L, so L = 1. No
  // other light; every path bounces until roulette or maxDepth ends it.
  Scene scene;
  auto kd = std::make_shared<LambertMaterial>(RGB::Constant(0.5f));
  scene.addMesh(makeIcosphere(1.0, 5), std::make_shared<EmissiveMaterial>(kd, RGB::Constant(0.5f)), NormalMode::Flat);
  scene.commit();
  Camera cam = makeLookAtCamera({0.2, -0.1, 0.1}, {1, 0.5, 0.2}, {0, 0, 1}, 90, 32, 32);
  RenderSettings s;
  s.samplesPerPixel = 32, s.maxDepth = 200, s.threads = 2;
  Film f = render(scene, cam, s);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(meanOverHits(f, c), 1.0, 0.01);
  // Shorter paths sum the series exactly (every bounce hits the emitter with
  // weight Kd): maxDepth 1 (direct lighting: Le + Kd Le) gives 0.75, 2 gives 0.875.
  s.russianRouletteDepth = 10, s.samplesPerPixel = 2;
  for (int depth : {1, 2}) {
    s.maxDepth = depth;
    Film g = render(scene, cam, s);
    for (int i = 0; i < g.width * g.height; ++i)
      ASSERT_NEAR(g.color.pixels[3 * size_t(i)], 1 - std::pow(0.5f, float(depth + 1)), 1e-6f) << "maxDepth " << depth;
  }
}

// Real spherical harmonics up to order 2 (l <= 2), in the order l = 0, 1 (m = -1, 0, 1), 2 (m = -2..2).
std::array<double, 9> shBasis(const Vec3& d) {
  double x = d.x(), y = d.y(), z = d.z();
  return {0.282095, 0.488603 * y, 0.488603 * z, 0.488603 * x, 1.092548 * x * y, 1.092548 * y * z,
          0.315392 * (3 * z * z - 1), 1.092548 * x * z, 0.546274 * (x * x - y * y)};
}

class ShEnvironment final : public Environment {
 public:
  explicit ShEnvironment(std::array<double, 9> c) : c_(c) {}
  RGB radiance(const Vec3& d) const override {
    auto y = shBasis(d);
    double v = 0;
    for (int i = 0; i < 9; ++i) v += c_[size_t(i)] * y[size_t(i)];
    return RGB::Constant(float(v));
  }
  EnvironmentSample sample(const Vec2& u) const override {
    Vec3 d = sampleUniformSphere(u);
    return {d, radiance(d), uniformSpherePdf()};
  }
  float pdf(const Vec3&) const override { return uniformSpherePdf(); }
  // Ramamoorthi & Hanrahan 2001: convolution with the clamped cosine scales band l by A_l.
  double irradiance(const Vec3& n) const {
    const double a[9] = {M_PI, 2 * M_PI / 3, 2 * M_PI / 3, 2 * M_PI / 3, M_PI / 4, M_PI / 4, M_PI / 4, M_PI / 4, M_PI / 4};
    auto y = shBasis(n);
    double e = 0;
    for (int i = 0; i < 9; ++i) e += a[i] * c_[size_t(i)] * y[size_t(i)];
    return e;
  }

 private:
  std::array<double, 9> c_;
};

// Render a diffuse sphere with an almost point-sampling filter and compare
// with expected(n) at each pixel whose centre and corners all hit the sphere.
struct SphereErrors {
  double meanRelative = 0;     // mean over pixels of (render - truth) / truth: bias
  double meanAbsRelative = 0;  // includes the noise
  double rmsZ = 0;             // RMS of (render - truth) / sigma, sigma from the variance AOV: <= 1 if unbiased
                               // (below 1 with stratified samples, whose sample variance overestimates the error)
  int pixels = 0;
};
SphereErrors sphereErrors(const Scene& scene, const Camera& cam, const RenderSettings& s,
                          const std::function<double(const Vec3&)>& expected) {
  Film f = render(scene, cam, s);
  SphereErrors r;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      bool inside = true;
      Vec3 normal;
      for (auto [dx, dy] : {std::pair{0.0, 0.0}, {-0.5, -0.5}, {0.5, -0.5}, {-0.5, 0.5}, {0.5, 0.5}}) {
        Ray ray = worldRayFromPixel(cam, Eigen::Vector2d(x + dx, y + dy));
        auto hit = scene.intersect(ray.origin.cast<float>(), ray.direction.cast<float>());
        if (!hit) { inside = false; break; }
        if (dx == 0 && dy == 0) {
          faceForward(*hit, -ray.direction.cast<float>());
          normal = hit->shading.z;
        }
      }
      if (!inside) continue;
      double e = expected(normal), v = f.color.at(x, y)[1];
      r.meanRelative += (v - e) / e;
      r.meanAbsRelative += std::abs(v - e) / e;
      double z = (v - e) / std::sqrt(std::max(1e-20, double(f.variance.at(x, y)[1])));
      r.rmsZ += z * z;
      ++r.pixels;
    }
  int n = std::max(1, r.pixels);
  r.meanRelative /= n, r.meanAbsRelative /= n, r.rmsZ = std::sqrt(r.rmsZ / n);
  std::printf("    %d pixels: mean relative error %.5f, mean |relative error| %.4f, rms z %.3f\n", r.pixels,
              r.meanRelative, r.meanAbsRelative, r.rmsZ);
  return r;
}

TEST(Integrator, DiffuseSphereUnderSphericalHarmonicsEnvironment) {
  auto env = std::make_shared<ShEnvironment>(std::array<double, 9>{3.0, 0.3, 0.5, -0.2, 0.25, -0.3, 0.2, 0.15, -0.25});
  const float albedo = 0.7f;
  Scene scene;
  scene.addMesh(makeIcosphere(1.0, 5), std::make_shared<LambertMaterial>(RGB::Constant(albedo)), NormalMode::Smooth);
  scene.setEnvironment(env);
  scene.commit();
  Camera cam = makeLookAtCamera({0.5, -4, 1}, {0, 0, 0}, {0, 0, 1}, 32, 24, 24);
  RenderSettings s;
  s.samplesPerPixel = 256, s.maxDepth = 4, s.filter = PixelFilter::Box, s.filterRadius = 0.01f, s.threads = 2;
  auto e = sphereErrors(scene, cam, s, [&](const Vec3& n) { return albedo / M_PI * env->irradiance(n); });
  EXPECT_GT(e.pixels, 150);
  EXPECT_LT(std::abs(e.meanRelative), 0.01);
  EXPECT_LT(e.meanAbsRelative, 0.01);  // every pixel, noise included
  EXPECT_LT(e.rmsZ, 1.3);              // each pixel within its own noise of the truth
}

TEST(Integrator, DiffuseSphereUnderRealHdrMatchesQuadrature) {
  auto env = ImageEnvironment::load(std::string(DOME_TEST_HDR_DIR) + "/forest.exr", 0.4f, 1, EnvironmentFilter::Nearest);
  const float albedo = 0.8f;
  Scene scene;
  scene.addMesh(makeIcosphere(1.0, 5), std::make_shared<LambertMaterial>(RGB::Constant(albedo)), NormalMode::Smooth);
  scene.setEnvironment(env);
  scene.commit();
  // Dense quadrature of the map: every pixel (rotated as the environment is) as a solid-angle cell.
  const Image& im = env->image();
  std::vector<Vec3> dirs;
  std::vector<float> weights;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      Vec2 uv((x + 0.5f) / im.width, (y + 0.5f) / im.height);
      Vec3 d = directionFromLatLong(uv);
      Vec3 w(std::cos(0.4f) * d.x() - std::sin(0.4f) * d.y(), std::sin(0.4f) * d.x() + std::cos(0.4f) * d.y(), d.z());
      float solidAngle = 2 * kPi * kPi / (im.width * im.height) * std::sin(kPi * uv.y());
      dirs.push_back(w);
      weights.push_back(im.at(x, y)[1] * solidAngle);
    }
  auto irradiance = [&](const Vec3& n) {
    double e = 0;
    for (size_t i = 0; i < dirs.size(); ++i) e += weights[i] * std::max(0.f, n.dot(dirs[i]));
    return e;
  };
  // Per pixel: the mean over the sphere's pixels of |render - quadrature| /
  // quadrature (noise included) within 1%, and the mean signed error (bias) too.
  Camera cam = makeLookAtCamera({-4, 0.5, 1.2}, {0, 0, 0}, {0, 0, 1}, 32, 20, 20);
  RenderSettings s;
  s.samplesPerPixel = 1024, s.maxDepth = 4, s.filter = PixelFilter::Box, s.filterRadius = 0.01f, s.threads = 2;
  auto e = sphereErrors(scene, cam, s, [&](const Vec3& n) { return albedo / M_PI * irradiance(n); });
  EXPECT_GT(e.pixels, 100);
  EXPECT_LT(std::abs(e.meanRelative), 0.01);
  EXPECT_LT(e.meanAbsRelative, 0.01);
  EXPECT_LT(e.rmsZ, 1.3);
}

TEST(Integrator, DeterministicAcrossThreadCounts) {
  Scene scene;
  PlasticLobes l;
  l.diffuse = RGB(0.6f, 0.3f, 0.2f);
  scene.addMesh(makeTorus(1.0, 0.4, 32, 16), std::make_shared<RoughPlasticMaterial>(l), NormalMode::Smooth);
  scene.addMesh(makeBox({-2, -2, -0.6}, {2, 2, -0.4}), std::make_shared<LambertMaterial>(RGB::Constant(0.5f)));
  scene.setEnvironment(makeSkyEnvironment(SkyParameters{}));
  scene.commit();
  Camera cam = makeLookAtCamera({0, -3.5, 2}, {0, 0, 0}, {0, 0, 1}, 45, 24, 16);
  RenderSettings s;
  s.samplesPerPixel = 6, s.seed = 9, s.threads = 1;
  Film a = render(scene, cam, s);
  s.threads = 2;
  Film b = render(scene, cam, s);
  ASSERT_EQ(a.color.pixels.size(), b.color.pixels.size());
  EXPECT_EQ(0, std::memcmp(a.color.pixels.data(), b.color.pixels.data(), a.color.pixels.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(a.variance.pixels.data(), b.variance.pixels.data(), a.variance.pixels.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(a.normal.pixels.data(), b.normal.pixels.data(), a.normal.pixels.size() * sizeof(float)));
  s.seed = 10;
  Film c = render(scene, cam, s);
  EXPECT_NE(0, std::memcmp(a.color.pixels.data(), c.color.pixels.data(), a.color.pixels.size() * sizeof(float)));
}

TEST(DirectLighting, PointLightOnLambertPlaneAndShadow) {
  Scene scene;
  scene.addMesh(makeBox({-5, -5, -1}, {5, 5, 0}), std::make_shared<LambertMaterial>(RGB::Constant(0.6f)));
  scene.addMesh(makeBox({0.9, -0.1, 0.9}, {1.1, 0.1, 1.1}), std::make_shared<LambertMaterial>(RGB::Constant(0.6f)));
  scene.commit();
  Light light;
  light.position = {0.3, 0, 2};
  light.intensity = {4, 4, 4};
  auto hit = scene.intersect(Vec3(0, 0, 3), Vec3(0, 0, -1));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->position.z(), 0, 1e-6);
  double d2 = 0.09 + 4, cosine = 2 / std::sqrt(d2);
  EXPECT_NEAR(directLighting(scene, *hit, Vec3(0, 0, 1), light)[0], 0.6 / M_PI * 4 * cosine / d2, 1e-5);
  // The little box at (1, 0, 1) shadows the point (1.7, 0, 0) from the light.
  auto shadowed = scene.intersect(Vec3(1.7f, 0, 3), Vec3(0, 0, -1));
  ASSERT_TRUE(shadowed);
  EXPECT_EQ(directLighting(scene, *shadowed, Vec3(0, 0, 1), light)[0], 0.f);
  // A directional light: radiance = albedo / pi * E * cos.
  Light sun;
  sun.type = Light::Type::Directional;
  sun.direction = Eigen::Vector3d(-1, 0, 1).normalized();
  sun.irradiance = {2, 2, 2};
  EXPECT_NEAR(directLighting(scene, *hit, Vec3(0, 0, 1), sun)[0], 0.6 / M_PI * 2 * std::sqrt(0.5), 1e-5);
}

}  // namespace
}  // namespace dome::render
