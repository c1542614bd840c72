#include "dome/btf/analytic_brdf.h"
#include "dome/btf/btf_eval.h"
#include "dome/btf/hemisphere.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/random.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <array>
#include <cmath>

using namespace dome::btf;

namespace {

float smooth(const Eigen::Vector3f& w) { return 0.3f + w.x() * 0.5f + w.y() * w.z() + 0.2f * w.z() * w.z(); }

float interpolate(const HemisphereTriangulation& tri, const DirectionLayout& layout, const Eigen::Vector3f& w) {
  DirectionWeights dw = tri.weights(w);
  float sum = 0;
  for (int k = 0; k < 3; ++k) sum += dw.weight[size_t(k)] * smooth(layout.directions[size_t(dw.index[size_t(k)])]);
  return sum;
}

Eigen::Vector3f randomDirection(dome::Rng& rng, float maxTheta) {
  float cosMax = std::cos(maxTheta);
  float z = cosMax + (1 - cosMax) * rng.uniformFloat(), phi = 6.2831853f * rng.uniformFloat();
  float r = std::sqrt(std::max(0.0f, 1 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

// The brute-force reference for the lookups: every face of `tri` tried in
// double precision, for w clamped onto the horizon and normalised; the face
// whose smallest barycentric coordinate is largest (the first on ties), its
// coordinates in `coords` and w as used in `w`.
struct BruteForceHit {
  std::array<int, 3> face{};
  Eigen::Vector3d coords = Eigen::Vector3d::Zero();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
};
struct BruteForceFaces {
  BruteForceFaces(const HemisphereTriangulation& triangulation, const DirectionLayout& layout)
      : tri(triangulation), closure(int(layout.size())) {
    for (const auto& d : layout.directions) vertices.push_back(d.cast<double>().normalized());
    vertices.push_back(Eigen::Vector3d(0, 0, -1));  // the closure vertex
  }
  BruteForceHit find(const Eigen::Vector3f& wf) const {
    BruteForceHit hit;
    hit.w = wf.cast<double>();
    hit.w.z() = std::max(0.0, hit.w.z());
    hit.w.normalize();
    double best = -1e300;
    for (const auto& f : tri.triangles()) {
      Eigen::Matrix3d m;
      for (int k = 0; k < 3; ++k) m.col(k) = vertices[size_t(f[size_t(k)])];
      Eigen::Vector3d c = m.colPivHouseholderQr().solve(hit.w);
      if (c.minCoeff() <= best) continue;
      best = c.minCoeff();
      hit.face = f, hit.coords = c;
    }
    return hit;
  }
  const HemisphereTriangulation& tri;
  const int closure;                      // the closure vertex's index
  std::vector<Eigen::Vector3d> vertices;  // the layout's directions, then the closure vertex
};

}  // namespace

TEST(Hemisphere, ParabolicCoordinatesInvert) {
  Eigen::Vector3f w = Eigen::Vector3f(0.3f, -0.4f, 0.8f).normalized();
  EXPECT_LT((directionFromParabolic(parabolicFromDirection(w)) - w).norm(), 1e-6f);
  EXPECT_NEAR(parabolicFromDirection(Eigen::Vector3f(1, 0, 0)).norm(), 1.0f, 1e-6f);  // horizon -> unit circle
}

TEST(Hemisphere, ExactAtSampleDirections) {
  for (int rings : {3, 7, 10}) {
    DirectionLayout layout = bonnLayout(rings);
    HemisphereTriangulation tri(layout.directions);
    EXPECT_EQ(tri.directionCount(), layout.size());
    for (size_t i = 0; i < layout.size(); ++i) {
      DirectionWeights w = tri.weights(layout.directions[i]);
      float best = 0;
      int index = -1;
      for (int k = 0; k < 3; ++k)
        if (w.weight[size_t(k)] > best) best = w.weight[size_t(k)], index = w.index[size_t(k)];
      EXPECT_EQ(index, int(i));
      EXPECT_NEAR(best, 1.0f, 1e-6f);
      EXPECT_NEAR(interpolate(tri, layout, layout.directions[i]), smooth(layout.directions[i]), 1e-6f);
    }
  }
}

TEST(Hemisphere, WeightsArePartitionOfUnity) {
  DirectionLayout layout = bonnLayout(10);
  HemisphereTriangulation tri(layout.directions);
  dome::Rng rng(3);
  for (int i = 0; i < 2000; ++i) {
    DirectionWeights w = tri.weights(randomDirection(rng, 1.5707f));
    float sum = 0;
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(w.weight[size_t(k)], 0.0f);
      sum += w.weight[size_t(k)];
      EXPECT_LT(w.index[size_t(k)], int(layout.size()));
    }
    EXPECT_NEAR(sum, 1.0f, 1e-5f);
  }
}

TEST(Hemisphere, InterpolationIsContinuous) {
  // Nearby directions (1e-4 rad) give nearby values everywhere, including
  // across triangle edges and in the closure band down to the horizon.
  for (int rings : {7, 10}) {
    DirectionLayout layout = bonnLayout(rings);
    HemisphereTriangulation tri(layout.directions);
    dome::Rng rng(5);
    float worst = 0;
    for (int i = 0; i < 20000; ++i) {
      Eigen::Vector3f a = randomDirection(rng, 1.5707f);
      Eigen::Vector3f b = (a + 1e-4f * randomDirection(rng, 3.14159f)).normalized();
      worst = std::max(worst, std::abs(interpolate(tri, layout, a) - interpolate(tri, layout, b)));
    }
    EXPECT_LT(worst, 5e-3f) << rings;  // a jump would show as O(0.1)
  }
}

// The cell table finds the face without a walk: the weights equal those of a
// brute-force search over every face (cone coordinates solved from scratch),
// for random directions, directions on edges (midpoints of two samples) and
// near the horizon, on layouts of 4, 7 and 10 rings.
TEST(Hemisphere, CellTableEqualsBruteForce) {
  for (int rings : {4, 7, 10}) {
    DirectionLayout layout = bonnLayout(rings);
    HemisphereTriangulation tri(layout.directions);
    BruteForceFaces faces(tri, layout);
    // The value of a smooth function interpolated with the brute-force face.
    auto reference = [&](Eigen::Vector3f wf) {
      BruteForceHit hit = faces.find(wf);
      double sum = 0, v = 0;
      for (int k = 0; k < 3; ++k)
        if (hit.face[size_t(k)] != faces.closure) {
          double ck = std::max(0.0, hit.coords[k]);
          sum += ck;
          v += ck * smooth(layout.directions[size_t(hit.face[size_t(k)])]);
        }
      return float(v / sum);
    };
    dome::Rng rng(21);
    std::vector<Eigen::Vector3f> queries;
    for (int i = 0; i < 3000; ++i) queries.push_back(randomDirection(rng, 1.5707f));
    for (int i = 0; i < 500; ++i) {
      size_t a = rng.uniformInt(uint32_t(layout.size())), b = rng.uniformInt(uint32_t(layout.size()));
      queries.push_back((layout.directions[a] + layout.directions[b]).normalized());  // often on an edge
      queries.push_back(Eigen::Vector3f(queries.back().x(), queries.back().y(), 1e-4f * rng.uniformFloat()).normalized());
    }
    float worst = 0;
    for (const auto& q : queries) worst = std::max(worst, std::abs(interpolate(tri, layout, q) - reference(q)));
    EXPECT_LT(worst, 1e-5f) << rings;
    // Most cells need no inside test (measured 10 rings, 64 x 64: see README).
    EXPECT_GT(tri.coveredCellFraction(), 0.3) << rings;
    std::printf("%d rings: %.1f%% of the cells covered by one face\n", rings, 100 * tri.coveredCellFraction());
  }
}

// Light weights against a brute-force reference (every face tried, double
// precision) on a layout with a ring within 3 degrees of the horizon, whose
// samples are blended as stored (no 1 / cos): the lookup's per-face encoding
// of that case, of the closure vertex and of the plain samples.
TEST(Hemisphere, LightWeightsEqualBruteForceWithHorizonRing) {
  DirectionLayout layout = bonnLayout(4);
  for (int i = 0; i < 12; ++i) {
    const float theta = 88.0f * 3.14159265f / 180, phi = 6.2831853f * (float(i) + 0.3f) / 12;
    layout.directions.push_back({std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)});
  }
  HemisphereTriangulation tri(layout.directions);
  BruteForceFaces faces(tri, layout);
  auto reference = [&](const Eigen::Vector3f& wf) {
    BruteForceHit hit = faces.find(wf);
    double sum = 0, value = 0;
    for (int k = 0; k < 3; ++k)
      if (hit.face[size_t(k)] != faces.closure) sum += std::max(0.0, hit.coords[k]);
    for (int k = 0; k < 3; ++k) {
      if (hit.face[size_t(k)] == faces.closure) continue;
      const double z = faces.vertices[size_t(hit.face[size_t(k)])].z();
      const double weight = std::max(0.0, hit.coords[k]) / sum * (z > 0.05 ? hit.w.z() / z : 1.0);
      value += weight * smooth(layout.directions[size_t(hit.face[size_t(k)])]);
    }
    return float(value);
  };
  auto interpolateLight = [&](const Eigen::Vector3f& w) {
    DirectionWeights dw = tri.lightWeights(w);
    float sum = 0;
    for (int k = 0; k < 3; ++k) sum += dw.weight[size_t(k)] * smooth(layout.directions[size_t(dw.index[size_t(k)])]);
    return sum;
  };
  dome::Rng rng(23);
  float worst = 0;
  for (int i = 0; i < 4000; ++i) {
    Eigen::Vector3f w = i < 1000 ? randomDirection(rng, 1.5707f) : randomDirection(rng, 1.5707f) * 3.0f;  // not unit
    if (i % 4 == 0) w.z() = 0.06f * rng.uniformFloat() * w.norm();  // near the horizon
    worst = std::max(worst, std::abs(interpolateLight(w) - reference(w)));
  }
  EXPECT_LT(worst, 1e-5f);
  EXPECT_GE(tri.firstFaceFraction(), tri.coveredCellFraction());
}

TEST(Hemisphere, BelowHorizonClampsOntoIt) {
  DirectionLayout layout = bonnLayout(10);
  HemisphereTriangulation tri(layout.directions);
  Eigen::Vector3f below = Eigen::Vector3f(0.6f, 0.7f, -0.2f).normalized();
  Eigen::Vector3f horizon = Eigen::Vector3f(0.6f, 0.7f, 0).normalized();
  EXPECT_NEAR(interpolate(tri, layout, below), interpolate(tri, layout, horizon), 1e-6f);
}

// Light weights interpolate f_r = rho / cos(theta_l): a Lambert surface
// (rho = cos theta_l at every sample) is exact at any light direction, also
// between the last ring and the horizon, where it falls to zero; plain
// weights are short of it between samples (cos is concave) and stay at the
// last ring's value towards the horizon.
TEST(Hemisphere, LightWeightsMakeLambertExactDownToTheHorizon) {
  for (int rings : {4, 7, 10}) {
    DirectionLayout layout = bonnLayout(rings);
    HemisphereTriangulation tri(layout.directions);
    auto lambert = [&](const DirectionWeights& w) {
      float sum = 0;
      for (int k = 0; k < 3; ++k) sum += w.weight[size_t(k)] * layout.directions[size_t(w.index[size_t(k)])].z();
      return sum;
    };
    dome::Rng rng(17);
    float worstLight = 0, worstPlain = 0;
    for (int i = 0; i < 5000; ++i) {
      Eigen::Vector3f w = randomDirection(rng, 1.5707f);
      worstLight = std::max(worstLight, std::abs(lambert(tri.lightWeights(w)) - w.z()));
      worstPlain = std::max(worstPlain, std::abs(lambert(tri.weights(w)) - w.z()));
    }
    EXPECT_LT(worstLight, 1e-5f) << rings;
    EXPECT_GT(worstPlain, 0.05f) << rings;  // what it mends: the constant band below the last ring
    EXPECT_NEAR(lambert(tri.lightWeights(Eigen::Vector3f(0.6f, 0.8f, 0))), 0.0f, 1e-6f);
    for (size_t i = 0; i < layout.size(); ++i)  // exact at the samples, as the plain weights
      EXPECT_NEAR(lambert(tri.lightWeights(layout.directions[i])), layout.directions[i].z(), 1e-6f);
  }
}

TEST(Hemisphere, LightWeightsAreContinuous) {
  DirectionLayout layout = bonnLayout(10);
  HemisphereTriangulation tri(layout.directions);
  auto value = [&](const Eigen::Vector3f& w) {
    DirectionWeights dw = tri.lightWeights(w);
    float sum = 0;
    for (int k = 0; k < 3; ++k) sum += dw.weight[size_t(k)] * smooth(layout.directions[size_t(dw.index[size_t(k)])]);
    return sum;
  };
  dome::Rng rng(19);
  float worst = 0;
  for (int i = 0; i < 20000; ++i) {
    Eigen::Vector3f a = randomDirection(rng, 1.5707f);
    Eigen::Vector3f b = (a + 1e-4f * randomDirection(rng, 3.14159f)).normalized();
    worst = std::max(worst, std::abs(value(a) - value(b)));
  }
  EXPECT_LT(worst, 5e-3f);
}

TEST(Hemisphere, RejectsBadLayouts) {
  std::vector<Eigen::Vector3f> cap = {Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(0.1f, 0, 1).normalized(),
                                      Eigen::Vector3f(0, 0.1f, 1).normalized()};
  EXPECT_THROW(HemisphereTriangulation{cap}, std::invalid_argument);  // does not surround the normal
  auto twice = bonnLayout(3).directions;
  twice.push_back(twice[4]);
  EXPECT_THROW(HemisphereTriangulation{twice}, std::invalid_argument);
}

// Stated error: an isotropic GGX lobe (alpha 0.5) plus Lambert, sampled at the
// 151 Bonn directions and interpolated (3 x 3 samples) at random unsampled
// directions with theta < 65 degrees: relative RMSE under 3% (measured 1.2%).
TEST(BtfEvaluator, ReproducesSmoothGgxAtUnsampledDirections) {
  AnalyticMaterial m;
  m.kd = Eigen::Vector3f(0.5f, 0.4f, 0.3f);
  m.ks = Eigen::Vector3f(0.3f, 0.3f, 0.3f);
  m.alphaX = m.alphaY = 0.5f;
  Btf btf = analyticBtf(1, 1, bonnLayout(), bonnLayout(), [&](size_t) { return m; });
  BtfEvaluator eval(btf);
  dome::Rng rng(11);
  double err = 0, ref = 0;
  for (int i = 0; i < 4000; ++i) {
    Eigen::Vector3f l = randomDirection(rng, 65 * float(M_PI) / 180), v = randomDirection(rng, 65 * float(M_PI) / 180);
    Eigen::Vector3f truth = evaluateAnalytic(m, l, v), got = eval.evaluate({0.5f, 0.5f}, l, v);
    err += (got - truth).squaredNorm();
    ref += truth.squaredNorm();
  }
  double relative = std::sqrt(err / ref);
  EXPECT_LT(relative, 0.03) << relative;
  std::printf("GGX alpha 0.5 interpolation: relative RMSE %.4f\n", relative);
}

TEST(BtfEvaluator, BilinearOverTexelsAndMipLevels) {
  DirectionLayout layout = bonnLayout(2);
  Btf btf = analyticBtf(4, 4, layout, layout, [](size_t t) {
    AnalyticMaterial m;
    m.kd = Eigen::Vector3f::Constant(0.1f * float(t % 4) + 0.4f * float(t / 4));  // linear in x and y
    m.ks.setZero();
    return m;
  });
  BtfEvaluator eval(btf);
  EXPECT_EQ(eval.levelCount(), 3);
  const Eigen::Vector3f l = layout.directions[0], v = layout.directions[3];
  auto texel = [&](float x, float y) { return (0.1f * x + 0.4f * y) * float(M_1_PI) * l.z(); };
  // Texel centres are exact; between them the value is linear (the field is linear).
  EXPECT_NEAR(eval.evaluate({0.125f, 0.125f}, l, v).x(), texel(0, 0), 1e-3f);
  EXPECT_NEAR(eval.evaluate({0.5f, 0.375f}, l, v).x(), texel(1.5f, 1), 1e-3f);
  EXPECT_NEAR(eval.evaluateTexel(6, l, v).x(), texel(2, 1), 1e-3f);
  // A footprint covering the atlas reads the coarsest level: the mean.
  EXPECT_NEAR(eval.evaluate({0.3f, 0.8f}, l, v, 1.0f).x(), texel(1.5f, 1.5f), 2e-3f);
}
