#include "dome/btf/lpca_evaluator.h"

#include "dome/btf/btf_eval.h"
#include "dome/btf/codec.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <vector>

using namespace dome::btf;

namespace {
struct Fixture {
  Btf btf;
  CompressedBtf compressed;
  LpcaCompressed lpca;
  Btf decoded;
};
const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture f;
    SyntheticBtfSpec spec;
    spec.width = 6, spec.height = 5;
    spec.lights = spec.views = bonnLayout(4);
    f.btf = syntheticBtf(spec);
    f.compressed = makeCodec("lpca", {{"clusters", 3}, {"components", 4}, {"max_iterations", 8}})->encode(f.btf);
    f.lpca = lpcaFromCompressed(f.compressed);
    f.decoded = decodeCompressed(f.compressed);
    return f;
  }();
  return f;
}
// 8 x 7 texels, lights over 4 Bonn rings and views over 3 (separate
// triangulation tables), and its LPCA of 3 clusters.
SyntheticBtfSpec twoLayoutSpec() {
  SyntheticBtfSpec spec;
  spec.width = 8, spec.height = 7;
  spec.lights = bonnLayout(4);
  spec.views = bonnLayout(3);
  return spec;
}
CompressedBtf twoLayoutLpca(int components) {
  return makeCodec("lpca", {{"clusters", 3}, {"components", components}, {"max_iterations", 4}})
      ->encode(syntheticBtf(twoLayoutSpec()));
}
Eigen::Vector3f randomDirection(dome::Rng& rng) {
  float z = 0.05f + 0.95f * rng.uniformFloat(), phi = 6.2831853f * rng.uniformFloat(), r = std::sqrt(1 - z * z);
  return {r * std::cos(phi), r * std::sin(phi), z};
}
}  // namespace

// At the sample directions the decode is the codec's own decode (float rows).
TEST(LpcaEvaluator, EntriesAreTheDecodedRows) {
  const Fixture& f = fixture();
  LpcaEvaluator eval(f.compressed, LpcaEvaluator::Storage::Float);
  EXPECT_EQ(eval.clusters(), 3);
  EXPECT_EQ(eval.components(), 4);
  RowMatrixXf rows = decodeLpca(f.lpca.model, f.lpca.assignment, f.lpca.coefficients);
  const size_t nl = f.btf.lightCount();
  for (size_t t = 0; t < f.btf.texelCount(); ++t)
    for (size_t v = 0; v < f.btf.viewCount(); v += 3)
      for (size_t l = 0; l < nl; ++l) {
        Eigen::Vector3f e = eval.entry(t, v, l);
        Eigen::Vector3f at = eval.evaluateTexel(t, f.btf.lights.directions[l], f.btf.views.directions[v]);
        for (int ch = 0; ch < 3; ++ch) {
          float want = rows(Eigen::Index(t), Eigen::Index(3 * (v * nl + l)) + ch);
          ASSERT_NEAR(e[ch], want, 1e-5f * (1 + std::abs(want)));
          ASSERT_NEAR(at[ch], want, 1e-4f * (1 + std::abs(want)));
        }
      }
}

// Anywhere else it is BtfEvaluator on the decoded BTF (which stores halves).
TEST(LpcaEvaluator, InterpolatesAsTheRawEvaluator) {
  const Fixture& f = fixture();
  LpcaEvaluator eval(f.lpca.model, f.lpca.assignment, f.lpca.coefficients, f.btf.width, f.btf.height, f.btf.lights,
                     f.btf.views, LpcaEvaluator::Storage::Float);
  BtfEvaluator raw(f.decoded, false);
  dome::Rng rng(9);
  double maxValue = 0, maxDiff = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector2f uv(rng.uniformFloat() * 1.1f - 0.05f, rng.uniformFloat() * 1.1f - 0.05f);
    Eigen::Vector3f l = randomDirection(rng), v = randomDirection(rng);
    Eigen::Vector3f a = eval.evaluate(uv, l, v), b = raw.evaluate(uv, l, v);
    maxValue = std::max(maxValue, double(b.cwiseAbs().maxCoeff()));
    maxDiff = std::max(maxDiff, double((a - b).cwiseAbs().maxCoeff()) / (1e-3 + b.cwiseAbs().maxCoeff()));
  }
  EXPECT_GT(maxValue, 0.0);
  EXPECT_LT(maxDiff, 2e-3);  // half rounding of the decoded values
}

// Half storage of the model (the renderer's default): the decode of the
// rounded model, within half precision of the float decode.
TEST(LpcaEvaluator, HalfStorageIsWithinHalfPrecision) {
  const Fixture& f = fixture();
  LpcaEvaluator exact(f.compressed, LpcaEvaluator::Storage::Float), half(f.compressed);
  EXPECT_LT(half.memoryBytes(), exact.memoryBytes());
  dome::Rng rng(10);
  double maxValue = 0, maxDiff = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector2f uv(rng.uniformFloat(), rng.uniformFloat());
    Eigen::Vector3f l = randomDirection(rng), v = randomDirection(rng);
    Eigen::Vector3f a = half.evaluate(uv, l, v), b = exact.evaluate(uv, l, v);
    maxValue = std::max(maxValue, double(b.cwiseAbs().maxCoeff()));
    maxDiff = std::max(maxDiff, double((a - b).cwiseAbs().maxCoeff()));
  }
  // Mean and basis terms each rounded to 11 bits, coefficients exact.
  EXPECT_LT(maxDiff, 2e-3 * maxValue);
  for (size_t t = 0; t < f.btf.texelCount(); t += 7)
    EXPECT_NEAR(half.entry(t, 2, 3).x(), exact.entry(t, 2, 3).x(), 2e-3 * maxValue);
}

TEST(LpcaEvaluator, RefusesOtherCodecsAndBadArrays) {
  const Fixture& f = fixture();
  CompressedBtf pca = makeCodec("pca", {{"components", 2}})->encode(f.btf);
  EXPECT_THROW(LpcaEvaluator{pca}, dome::InputError);
  CompressedBtf bad = f.compressed;
  bad.arrays.erase("lpca_coeffs");
  EXPECT_THROW(LpcaEvaluator{bad}, dome::InputError);
}

// The dominant-cluster texel filter (the material's "texel_filter":
// "dominant"; exact is the default): equal to the
// exact bilinear decode where the 4 texels share a cluster and at texel
// centres; elsewhere within its stated bound, (1 - W) times the range of the
// 4 texels' values, W the dominant cluster's share of the bilinear weight.
TEST(LpcaEvaluator, DominantClusterFilterIsWithinItsBound) {
  const Fixture& f = fixture();
  LpcaEvaluator eval(f.compressed, LpcaEvaluator::Storage::Float);
  const int w = f.btf.width, h = f.btf.height;
  dome::Rng rng(12);
  int mixed = 0, shared = 0;
  double worstRatio = 0, meanDiff = 0, meanValue = 0;
  for (int i = 0; i < 4000; ++i) {
    Eigen::Vector2f uv(rng.uniformFloat(), rng.uniformFloat());
    if (i < 30) uv = {(float(i % w) + 0.5f) / float(w), (float(i / w % h) + 0.5f) / float(h)};  // texel centres
    Eigen::Vector3f l = randomDirection(rng), v = randomDirection(rng);
    Eigen::Vector3f exact = eval.evaluate(uv, l, v, LpcaEvaluator::TexelFilter::Exact);
    Eigen::Vector3f dominant = eval.evaluate(uv, l, v, LpcaEvaluator::TexelFilter::Dominant);
    // The 4 bilinear texels, their weights and exact per-texel values.
    float fx = uv.x() * float(w) - 0.5f, fy = uv.y() * float(h) - 0.5f;
    int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
    float tx = fx - float(x0), ty = fy - float(y0);
    std::map<int, float> share;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
    for (int k = 0; k < 4; ++k) {
      int dx = k & 1, dy = k >> 1;
      float wk = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty);
      if (wk == 0) continue;
      size_t t = size_t(std::clamp(y0 + dy, 0, h - 1) * w + std::clamp(x0 + dx, 0, w - 1));
      share[eval.cluster(t)] += wk;
      Eigen::Vector3f value = eval.evaluateTexel(t, l, v);
      lo = lo.cwiseMin(value), hi = hi.cwiseMax(value);
    }
    float best = 0;
    for (const auto& [cluster, s] : share) best = std::max(best, s);
    const float tolerance = 1e-5f * (1 + exact.cwiseAbs().maxCoeff());
    if (share.size() == 1) {
      ++shared;
      ASSERT_LT((dominant - exact).cwiseAbs().maxCoeff(), tolerance) << i;
      continue;
    }
    ++mixed;
    for (int ch = 0; ch < 3; ++ch) {
      float bound = (1 - best) * (hi[ch] - lo[ch]);
      float diff = std::abs(dominant[ch] - exact[ch]);
      ASSERT_LE(diff, bound + tolerance) << i;
      if (bound > 1e-6f) worstRatio = std::max(worstRatio, double(diff / bound));
      meanDiff += diff, meanValue += std::abs(exact[ch]);
    }
  }
  EXPECT_GT(mixed, 200);  // the bound was exercised
  EXPECT_GT(shared, 200);
  std::printf("dominant filter: %d mixed / %d shared lookups, mixed: mean |diff| / mean |value| %.4f, worst diff / bound %.3f\n",
              mixed, shared, meanDiff / std::max(1e-30, meanValue), worstRatio);
}

// The SIMD paths (picked at run time) give the portable loop's values up
// to float rounding order: for C <= 8 (one 64-byte block) evaluate()'s
// one-pass AVX2 decode and evaluateTexel()'s blend kernel, for C = 12 (two
// 8-wide segments per channel) the general AVX-512 / AVX2 kernels; with
// different light and view layouts (separate triangulation tables) and
// both texel filters.
TEST(LpcaEvaluator, SimdKernelEqualsPortableLoop) {
  using Kernel = LpcaEvaluator::Kernel;
  using Filter = LpcaEvaluator::TexelFilter;
  for (int components : {4, 8, 12}) {
    const SyntheticBtfSpec spec = twoLayoutSpec();
    const CompressedBtf c = twoLayoutLpca(components);
    LpcaEvaluator portable(c, LpcaEvaluator::Storage::Half, Kernel::Portable);
    EXPECT_STREQ(portable.kernelName(), "portable");
    for (Kernel kernel : {Kernel::Best, Kernel::Avx2}) {
      LpcaEvaluator simd(c, LpcaEvaluator::Storage::Half, kernel);
      dome::Rng rng(31);
      double worst = 0, peak = 0;
      for (int i = 0; i < 2000; ++i) {
        Eigen::Vector2f uv(rng.uniformFloat(), rng.uniformFloat());
        Eigen::Vector3f l = randomDirection(rng), v = randomDirection(rng);
        for (Filter filter : {Filter::Exact, Filter::Dominant}) {
          Eigen::Vector3f a = simd.evaluate(uv, l, v, filter), b = portable.evaluate(uv, l, v, filter);
          peak = std::max(peak, double(b.cwiseAbs().maxCoeff()));
          worst = std::max(worst, double((a - b).cwiseAbs().maxCoeff()));
        }
        const size_t t = simd.texelAt(uv);
        Eigen::Vector3f a = simd.evaluateTexel(t, l, v), b = portable.evaluateTexel(t, l, v);
        worst = std::max(worst, double((a - b).cwiseAbs().maxCoeff()));
      }
      // Directions the one-pass decode hands to the triangulation's own
      // lookup or clamps: below and on the horizon, the normal, sample
      // directions, an unnormalised one and the zero vector; the atlas border.
      const std::vector<Eigen::Vector3f> special = {
          {0.6f, 0.8f, -0.3f}, {1, 0, 0}, {0, 0, 1}, spec.lights.directions[5], spec.views.directions[7],
          {2.0f, -1.0f, 0.5f}, {0, 0, 0}, Eigen::Vector3f(0.999f, 0.01f, 0.02f).normalized()};
      for (const Eigen::Vector3f& l : special)
        for (const Eigen::Vector3f& v : special)
          for (const Eigen::Vector2f& uv : {Eigen::Vector2f(0.3f, 0.6f), Eigen::Vector2f(0, 1), Eigen::Vector2f(1.2f, -0.1f)})
            for (Filter filter : {Filter::Exact, Filter::Dominant}) {
              Eigen::Vector3f a = simd.evaluate(uv, l, v, filter), b = portable.evaluate(uv, l, v, filter);
              ASSERT_TRUE(a.allFinite()) << l.transpose() << " / " << v.transpose();
              worst = std::max(worst, double((a - b).cwiseAbs().maxCoeff()));
            }
      EXPECT_GT(peak, 0.0);
      EXPECT_LT(worst, 1e-5 * (1 + peak)) << components << " components, kernel " << simd.kernelName();
      std::printf("C = %d: kernel %s, worst difference to the portable loop %.2e (peak %.3f)\n", components,
                  simd.kernelName(), worst, peak);
    }
  }
}

// A vertex's two lookups decoded together are the two evaluate() calls, bit
// for bit, on every filter and kernel (the one-pass pair decode where the
// CPU has it), at random queries and the directions the one-pass decode
// hands to the triangulation's own lookup.
TEST(LpcaEvaluator, PairEqualsTwoEvaluations) {
  using Kernel = LpcaEvaluator::Kernel;
  using Texels = LpcaEvaluator::TexelFilter;
  using Directions = LpcaEvaluator::DirectionFilter;
  for (int components : {4, 8, 12}) {
    const SyntheticBtfSpec spec = twoLayoutSpec();
    const CompressedBtf c = twoLayoutLpca(components);
    for (Kernel kernel : {Kernel::Best, Kernel::Portable}) {
      LpcaEvaluator eval(c, LpcaEvaluator::Storage::Half, kernel);
      std::vector<Eigen::Vector3f> lights = {{0.6f, 0.8f, -0.3f}, {1, 0, 0}, {0, 0, 1}, spec.lights.directions[5],
                                             {2.0f, -1.0f, 0.5f}, {0, 0, 0}};
      dome::Rng rng(47);
      for (int i = 0; i < 300; ++i) lights.push_back(randomDirection(rng));
      int compared = 0;
      for (size_t i = 0; i + 1 < lights.size(); ++i) {
        const Eigen::Vector2f uv(rng.uniformFloat() * 1.2f - 0.1f, rng.uniformFloat());
        const Eigen::Vector3f view = i % 7 == 0 ? spec.views.directions[3] : randomDirection(rng);
        const float u = rng.uniformFloat();
        for (Texels t : {Texels::Exact, Texels::Dominant, Texels::Stochastic})
          for (Directions d : {Directions::Interpolate, Directions::Stochastic}) {
            const LpcaEvaluator::Filter f{t, d};
            const std::array<Eigen::Vector3f, 2> pair = eval.evaluatePair(uv, lights[i], lights[i + 1], view, f, u);
            const Eigen::Vector3f first = eval.evaluate(uv, lights[i], view, f, u),
                                  second = eval.evaluate(uv, lights[i + 1], view, f, u);
            ASSERT_EQ(pair[0], first) << eval.kernelName() << ", light " << lights[i].transpose();
            ASSERT_EQ(pair[1], second) << eval.kernelName() << ", light " << lights[i + 1].transpose();
            ++compared;
          }
      }
      EXPECT_EQ(compared, int(lights.size() - 1) * 6);
      std::printf("C = %d: kernel %s, %d pairs bit-identical to two evaluate() calls\n", components,
                  eval.kernelName(), compared);
    }
  }
}

// The stochastic filters draw one texel (by its bilinear weight) and / or one
// (view, light) sample (by its interpolation weight) from u: their
// expectation over u is the exact blend. The value is a step function of u
// with at most 36 steps (4 texels x 3 views x 3 lights), so its midpoint
// mean over N strata differs from the integral by at most 36 times its range
// over N: the test's bound, checked at random queries, texel centres, the
// atlas border, sample directions and grazing ones.
TEST(LpcaEvaluator, StochasticFiltersAreUnbiased) {
  using Filter = LpcaEvaluator::Filter;
  using T = LpcaEvaluator::TexelFilter;
  using D = LpcaEvaluator::DirectionFilter;
  const Fixture& f = fixture();
  LpcaEvaluator eval(f.compressed);  // half storage, the fastest kernel: as the renderer
  const Filter filters[] = {{T::Stochastic, D::Interpolate}, {T::Exact, D::Stochastic}, {T::Stochastic, D::Stochastic}};
  dome::Rng rng(41);
  const int strata = 8192;
  int distinctSeen = 0;
  for (int i = 0; i < 24; ++i) {
    Eigen::Vector2f uv(rng.uniformFloat(), rng.uniformFloat());
    Eigen::Vector3f l = randomDirection(rng), v = randomDirection(rng);
    if (i == 0) uv = {0.5f / float(f.btf.width), 0.5f / float(f.btf.height)};  // a texel centre
    if (i == 1) uv = {0.0f, 0.999f};                                          // the border (clamped texels)
    if (i == 2) l = f.btf.lights.directions[3], v = f.btf.views.directions[5];  // sample directions
    if (i == 3) l = Eigen::Vector3f(0.999f, 0.0f, 0.02f).normalized();         // grazing light
    const Eigen::Vector3f exact = eval.evaluate(uv, l, v);
    for (const Filter& filter : filters) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
      std::map<std::array<float, 3>, int> distinct;
      for (int s = 0; s < strata; ++s) {
        const Eigen::Vector3f x = eval.evaluate(uv, l, v, filter, (float(s) + 0.5f) / float(strata));
        sum += x.cast<double>();
        lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
        distinct[{x[0], x[1], x[2]}]++;
      }
      ASSERT_LE(distinct.size(), 36u);
      distinctSeen = std::max(distinctSeen, int(distinct.size()));
      const Eigen::Vector3d mean = sum / double(strata);
      for (int ch = 0; ch < 3; ++ch) {
        const double bound = 36.0 * double(hi[ch] - lo[ch]) / strata + 2e-4 * (1 + std::abs(exact[ch]));
        ASSERT_NEAR(mean[ch], double(exact[ch]), bound)
            << "query " << i << " texels " << int(filter.texels) << " directions " << int(filter.directions);
      }
    }
  }
  EXPECT_GT(distinctSeen, 9);  // the draws did pick among several texels and samples
}

// A drawn sample is a stored entry: at a texel centre, with light and view at
// sample directions, every draw returns that entry; and the SIMD kernels'
// one-block path gives the portable loop's values.
TEST(LpcaEvaluator, StochasticDrawAtSamplesIsTheEntry) {
  using Filter = LpcaEvaluator::Filter;
  using T = LpcaEvaluator::TexelFilter;
  using D = LpcaEvaluator::DirectionFilter;
  const Fixture& f = fixture();
  LpcaEvaluator simd(f.compressed), portable(f.compressed, LpcaEvaluator::Storage::Half, LpcaEvaluator::Kernel::Portable);
  const int w = f.btf.width;
  for (size_t t : {size_t(0), size_t(7), size_t(13)})
    for (size_t v : {size_t(0), size_t(4)})
      for (size_t l : {size_t(1), size_t(6)}) {
        Eigen::Vector2f uv((float(t % size_t(w)) + 0.5f) / float(w), (float(t / size_t(w)) + 0.5f) / float(f.btf.height));
        const Eigen::Vector3f want = simd.entry(t, v, l);
        // (Not u = 0: rounding leaves other samples weights of ~1e-7, which
        // a draw at the very end of the range may pick.)
        for (float u : {0.01f, 0.3f, 0.7f, 0.99f}) {
          Eigen::Vector3f got = simd.evaluate(uv, f.btf.lights.directions[l], f.btf.views.directions[v],
                                              Filter{T::Stochastic, D::Stochastic}, u);
          EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-4f * (1 + want.cwiseAbs().maxCoeff())) << t << " " << v << " " << l;
        }
      }
  dome::Rng rng(43);
  double worst = 0, peak = 0;
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector2f uv(rng.uniformFloat(), rng.uniformFloat());
    Eigen::Vector3f l = randomDirection(rng), v = randomDirection(rng);
    const float u = rng.uniformFloat();
    for (Filter filter : {Filter{T::Exact, D::Stochastic}, Filter{T::Stochastic, D::Stochastic}, Filter{T::Stochastic, D::Interpolate}}) {
      Eigen::Vector3f a = simd.evaluate(uv, l, v, filter, u), b = portable.evaluate(uv, l, v, filter, u);
      peak = std::max(peak, double(b.cwiseAbs().maxCoeff()));
      worst = std::max(worst, double((a - b).cwiseAbs().maxCoeff()));
    }
  }
  EXPECT_GT(peak, 0.0);
  EXPECT_LT(worst, 1e-5 * (1 + peak)) << simd.kernelName();
}
