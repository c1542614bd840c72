#include "chi_square.h"
#include "dome/datasets/random.h"
#include "dome/render/environment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace dome::render {
namespace {

TEST(LatLong, FollowsTheCaptureSpec) {
  auto uv = [](Vec3 d) { return latLongFromDirection(d.normalized()); };
  EXPECT_NEAR(uv(Vec3(1, 0, 0)).x(), 0.5f, 1e-6f);   // +x: centre column
  EXPECT_NEAR(uv(Vec3(1, 0, 0)).y(), 0.5f, 1e-6f);
  EXPECT_NEAR(uv(Vec3(0, 1, 0)).x(), 0.25f, 1e-6f);  // u = 0.5 - atan2(y, x) / 2pi
  EXPECT_NEAR(uv(Vec3(0, -1, 0)).x(), 0.75f, 1e-6f);
  EXPECT_NEAR(uv(Vec3(0, 0, 1)).y(), 0.f, 1e-6f);    // +z: top row
  EXPECT_NEAR(uv(Vec3(0.01f, 0, -1)).y(), 1.f, 1e-2f);
  Rng rng(2);
  for (int i = 0; i < 1000; ++i) {
    Vec3 d = sampleUniformSphere(Vec2(rng.uniformFloat(), rng.uniformFloat()));
    EXPECT_LT((directionFromLatLong(latLongFromDirection(d)) - d).norm(), 1e-4f);
  }
}

Image onePixelMap(int w, int h, int px, int py, float bright, float rest) {
  Image im(w, h, rest);
  for (int c = 0; c < 3; ++c) im.at(px, py)[c] = bright;
  return im;
}

TEST(ImageEnvironment, LooksUpAndRotatesAboutZ) {
  ImageEnvironment env(onePixelMap(16, 8, 8, 2, 5, 0), 0, 2, EnvironmentFilter::Nearest);
  // Pixel (8, 2): u in [0.5, 0.5625) -> phi just below 0, v in [0.25, 0.375).
  Vec3 d = directionFromLatLong(Vec2(0.53f, 0.3f));
  EXPECT_FLOAT_EQ(env.radiance(d)[0], 10.f);  // scaled by 2
  EXPECT_FLOAT_EQ(env.radiance(-d)[0], 0.f);
  float a = 0.7f;
  ImageEnvironment rotated(onePixelMap(16, 8, 8, 2, 5, 0), a, 2, EnvironmentFilter::Nearest);
  Vec3 rd(std::cos(a) * d.x() - std::sin(a) * d.y(), std::sin(a) * d.x() + std::cos(a) * d.y(), d.z());
  EXPECT_FLOAT_EQ(rotated.radiance(rd)[0], 10.f);
  EXPECT_FLOAT_EQ(rotated.pdf(rd), env.pdf(d));
  EXPECT_FLOAT_EQ(rotated.radiance(d)[0], 0.f);
  auto s = rotated.sample(Vec2(0.5f, 0.5f));
  EXPECT_FLOAT_EQ(rotated.radiance(s.direction)[0], 10.f);
}

// A density over the sphere integrated (midpoint rule in (cos theta, phi)).
double sphereIntegral(const std::function<double(const Vec3&)>& pdf, int n) {
  double sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      float z = -1 + 2 * (i + 0.5f) / n, phi = 2 * kPi * (j + 0.5f) / (2 * n);
      float r = std::sqrt(std::max(0.f, 1 - z * z));
      sum += pdf(Vec3(r * std::cos(phi), r * std::sin(phi), z));
    }
  return sum * 4 * M_PI / (2.0 * n * n);
}
double sphereIntegral(const Environment& env, int n) {
  return sphereIntegral([&](const Vec3& d) { return double(env.pdf(d)); }, n);
}

test::ChiSquareResult envChiSquare(const Environment& env, int thetaBins, uint64_t seed) {
  test::ChiSquareTest t;
  t.thetaBins = thetaBins, t.phiBins = 2 * thetaBins;
  t.sample = [&](const Vec2& u, float) -> std::optional<Vec3> {
    auto s = env.sample(u);
    if (!(s.pdf > 0)) return std::nullopt;
    return s.direction;
  };
  t.pdf = [&](const Vec3& d) { return double(env.pdf(d)); };
  return t.run(seed);
}

TEST(ConstantEnvironment, SamplingChiSquare) {
  ConstantEnvironment env(RGB::Ones());
  auto r = envChiSquare(env, 16, 31);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(ImageEnvironment, OneBrightPixelChiSquare) {
  // A 32x16 map: one pixel 1000x the others. Histogram cells align with the
  // map's pixels, where pdf sin(theta) is constant, so the quadrature is exact.
  for (auto filter : {EnvironmentFilter::Nearest, EnvironmentFilter::Bilinear}) {
    ImageEnvironment env(onePixelMap(32, 16, 9, 5, 1000, 1), 0, 1, filter);
    EXPECT_NEAR(sphereIntegral(env, 512), 1.0, 1e-2);
    auto r = envChiSquare(env, 16, 32 + int(filter));
    EXPECT_TRUE(r.passed) << r.message;
    // Most samples land on the bright pixel.
    auto s = env.sample(Vec2(0.37f, 0.61f));
    EXPECT_GT(s.radiance[0], 100.f);
  }
  // With nothing else lit, nothing else is ever drawn.
  ImageEnvironment only(onePixelMap(32, 16, 20, 12, 7, 0), 0, 1, EnvironmentFilter::Nearest);
  Rng rng(3);
  for (int i = 0; i < 2000; ++i) EXPECT_EQ(only.sample(Vec2(rng.uniformFloat(), rng.uniformFloat())).radiance[0], 7.f);
}

TEST(ImageEnvironment, RealHdrChiSquare) {
  auto env = ImageEnvironment::load(std::string(DOME_TEST_HDR_DIR) + "/sunset.exr", 0, 1, EnvironmentFilter::Bilinear);
  EXPECT_NEAR(sphereIntegral(*env, 1024), 1.0, 1e-2);
  // Cells of 16x16 map pixels; expected counts summed exactly over pixels
  // (pdf x 2 pi^2 sin(theta) is constant on a pixel).
  const Image& im = env->image();
  const int cw = 64, ch = 32, n = 400000;
  std::vector<double> observed(size_t(cw) * ch, 0), expected(observed.size(), 0);
  Rng rng(77);
  for (int i = 0; i < n; ++i) {
    auto s = env->sample(Vec2(rng.uniformFloat(), rng.uniformFloat()));
    ASSERT_GT(s.pdf, 0);
    ASSERT_NEAR(s.pdf, env->pdf(s.direction), 1e-3f * s.pdf);
    Vec2 uv = latLongFromDirection(s.direction);
    observed[size_t(std::min(ch - 1, int(uv.y() * ch))) * cw + std::min(cw - 1, int(uv.x() * cw))] += 1;
  }
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      Vec2 uv((x + 0.5f) / im.width, (y + 0.5f) / im.height);
      double p = env->pdf(directionFromLatLong(uv)) * 2 * M_PI * M_PI * std::sin(M_PI * uv.y());
      expected[size_t(y * ch / im.height) * cw + size_t(x * cw / im.width)] += p * n / (double(im.width) * im.height);
    }
  auto r = test::chiSquareFromCounts(observed, expected, n, 0.01, test::kChiSquareTestCount);
  EXPECT_TRUE(r.passed) << r.message;
}

// sampleForSurface against pdfForSurface: cells of map pixels (the density
// x sin(theta) is constant on a pixel, so expected counts are exact sums).
test::ChiSquareResult surfaceChiSquare(const ImageEnvironment& env, const Vec3& n, int cw, int ch, int count,
                                       uint64_t seed) {
  const Image& im = env.image();
  std::vector<double> observed(size_t(cw) * ch, 0), expected(observed.size(), 0);
  Rng rng(seed);
  for (int i = 0; i < count; ++i) {
    auto s = env.sampleForSurface(Vec2(rng.uniformFloat(), rng.uniformFloat()), n);
    if (!(s.pdf > 0)) continue;  // lost samples count as missing mass
    EXPECT_NEAR(s.pdf, env.pdfForSurface(s.direction, n), 1e-3f * s.pdf);
    Vec2 uv = latLongFromDirection(s.direction);
    observed[size_t(std::min(ch - 1, int(uv.y() * ch))) * cw + std::min(cw - 1, int(uv.x() * cw))] += 1;
  }
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      Vec2 uv((x + 0.5f) / im.width, (y + 0.5f) / im.height);
      double p = env.pdfForSurface(directionFromLatLong(uv), n) * 2 * M_PI * M_PI * std::sin(M_PI * uv.y());
      expected[size_t(y * ch / im.height) * cw + size_t(x * cw / im.width)] += p * count / (double(im.width) * im.height);
    }
  return test::chiSquareFromCounts(observed, expected, count, 0.01, test::kChiSquareTestCount);
}

TEST(ImageEnvironment, SurfaceSamplingChiSquareAndCoverage) {
  auto env = ImageEnvironment::load(std::string(DOME_TEST_HDR_DIR) + "/sunset.exr", 0, 1, EnvironmentFilter::Bilinear);
  const Vec3 normals[3] = {Vec3(0, 0, 1), Vec3(0.6f, -0.8f, 0).normalized(), Vec3(0.3f, 0.2f, -0.9f).normalized()};
  for (int i = 0; i < 3; ++i) {
    const Vec3& n = normals[i];
    EXPECT_NEAR(sphereIntegral([&](const Vec3& d) { return env->pdfForSurface(d, n); }, 1024), 1.0, 1e-2);
    auto r = surfaceChiSquare(*env, n, 64, 32, 200000, 91 + uint64_t(i));
    EXPECT_TRUE(r.passed) << "normal " << i << ": " << r.message;
  }
  // Coverage: wherever the cosine is positive and the plain density is, so
  // is the surface density (any normal, not only bin centres), and most of
  // the samples land above the horizon.
  Rng rng(5);
  for (int t = 0; t < 200; ++t) {
    Vec3 n = sampleUniformSphere(Vec2(rng.uniformFloat(), rng.uniformFloat()));
    int above = 0, abovePlain = 0;
    for (int j = 0; j < 400; ++j) {
      Vec3 d = sampleUniformSphere(Vec2(rng.uniformFloat(), rng.uniformFloat()));
      if (n.dot(d) > 1e-3f && env->pdf(d) > 0) {
        ASSERT_GT(env->pdfForSurface(d, n), 0.f) << "normal " << t;
      }
      Vec2 u(rng.uniformFloat(), rng.uniformFloat());
      auto s = env->sampleForSurface(u, n);
      above += s.pdf > 0 && s.direction.dot(n) > 0;
      abovePlain += env->sample(u).direction.dot(n) > 0;
    }
    EXPECT_GT(above, 240) << "normal " << t;  // 60%
    EXPECT_GE(above, abovePlain - 20) << "normal " << t;
  }
}

TEST(ImageEnvironment, SurfaceSamplingOfOneBrightPixel) {
  // Rotated (by whole pixels, so the histogram's cells stay pixels): the
  // bins live in the map's frame, normals come in world space.
  ImageEnvironment env(onePixelMap(64, 32, 9, 5, 1000, 1), 2 * kPi * 5 / 64, 1, EnvironmentFilter::Bilinear);
  Vec3 n = Vec3(1, 0.3f, 0.2f).normalized();
  EXPECT_NEAR(sphereIntegral([&](const Vec3& d) { return env.pdfForSurface(d, n); }, 512), 1.0, 1e-2);
  auto r = surfaceChiSquare(env, n, 64, 32, 200000, 17);
  EXPECT_TRUE(r.passed) << r.message;
}

TEST(Sky, HasASunWhereAsked) {
  SkyParameters p;
  p.sunElevationDegrees = 30, p.sunAzimuthDegrees = 60, p.width = 256;
  auto env = makeSkyEnvironment(p);
  float el = 30 * kPi / 180, az = 60 * kPi / 180;
  Vec3 sun(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  EXPECT_GT(env->radiance(sun)[0], 1000.f);
  EXPECT_LT(env->radiance(-sun)[0], 1.f);
  EXPECT_GT(env->radiance(Vec3(0, 0, 1))[2], env->radiance(Vec3(0, 0, 1))[0]);  // blue zenith
  // Importance sampling favours the sun: uniform sampling would put 0.25% of
  // the samples within 0.1 rad of it.
  int nearSun = 0;
  Rng rng(1);
  for (int i = 0; i < 1000; ++i)
    nearSun += env->sample(Vec2(rng.uniformFloat(), rng.uniformFloat())).direction.dot(sun) > std::cos(0.1f);
  EXPECT_GT(nearSun, 250);
}

}  // namespace
}  // namespace dome::render
