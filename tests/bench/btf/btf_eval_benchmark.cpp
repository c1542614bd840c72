// BTF evaluation cost against an analytic GGX evaluation (the renderer's
// budget: a BTF lookup at most 3x a GGX evaluation). Raw: 3 x 3 direction
// samples, bilinear over 4 texels, half floats. LPCA: the same 36 entries
// decoded from cluster mean + C coefficients.
#include "dome/btf/analytic_brdf.h"
#include "dome/btf/btf_eval.h"
#include "dome/btf/lpca.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/random.h"

#ifdef DOME_BTF_BENCH_WITH_RENDER
#include "dome/btf/btf_material.h"
#include "dome/btf/codec.h"
#include "dome/render/materials.h"
#endif

#include <benchmark/benchmark.h>

using namespace dome::btf;

namespace {

std::vector<Eigen::Vector3f> directions(int n, uint64_t seed) {
  dome::Rng rng(seed);
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < n; ++i) {
    float z = 0.1f + 0.9f * rng.uniformFloat(), phi = 6.2831853f * rng.uniformFloat(), r = std::sqrt(1 - z * z);
    out.push_back({r * std::cos(phi), r * std::sin(phi), z});
  }
  return out;
}

const Btf& benchBtf() {
  static const Btf btf = [] {
    SyntheticBtfSpec spec;
    spec.width = spec.height = 16;
    return syntheticBtf(spec);
  }();
  return btf;
}

void BM_GgxEvaluate(benchmark::State& state) {
  AnalyticMaterial m;
  m.ks = Eigen::Vector3f::Constant(0.3f);
  auto l = directions(1024, 1), v = directions(1024, 2);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(evaluateAnalytic(m, l[i & 1023], v[i & 1023]));
    ++i;
  }
}
BENCHMARK(BM_GgxEvaluate);

void BM_BtfEvaluateRaw(benchmark::State& state) {
  BtfEvaluator eval(benchBtf());
  auto l = directions(1024, 1), v = directions(1024, 2);
  dome::Rng rng(3);
  std::vector<Eigen::Vector2f> uv;
  for (int i = 0; i < 1024; ++i) uv.push_back({rng.uniformFloat(), rng.uniformFloat()});
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(eval.evaluate(uv[i & 1023], l[i & 1023], v[i & 1023]));
    ++i;
  }
}
BENCHMARK(BM_BtfEvaluateRaw);

void BM_BtfDirectionLookup(benchmark::State& state) {
  HemisphereTriangulation tri(bonnLayout().directions);
  auto l = directions(1024, 1);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tri.weights(l[i & 1023]));
    ++i;
  }
}
BENCHMARK(BM_BtfDirectionLookup);

void BM_LpcaDecodeEntries(benchmark::State& state) {
  // 36 entries (3 x 3 directions x 4 texels) of RGB from K = 16, C = 8.
  const Btf& btf = benchBtf();
  LpcaOptions options;
  options.clusters = 16;
  options.components = 8;
  options.maxIterations = 3;
  static const LpcaResult fit = fitLpca(texelMatrix(btf), options);
  dome::Rng rng(4);
  std::vector<int> entries;
  for (int i = 0; i < 36 * 64; ++i) entries.push_back(int(rng.uniformInt(uint32_t(btf.entriesPerTexel()))));
  size_t i = 0;
  for (auto _ : state) {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (int k = 0; k < 36; ++k) {
      size_t t = (i * 4 + size_t(k % 4)) % btf.texelCount();
      int c = fit.assignment[t];
      Eigen::Index e = 3 * entries[(i * 36 + size_t(k)) % entries.size()];
      const Eigen::MatrixXf& b = fit.model.bases[size_t(c)];
      for (int ch = 0; ch < 3; ++ch) sum[ch] += fit.model.means(c, e + ch) + b.row(e + ch).dot(fit.coefficients.row(Eigen::Index(t)));
    }
    benchmark::DoNotOptimize(sum);
    ++i;
  }
}
BENCHMARK(BM_LpcaDecodeEntries);

#ifdef DOME_BTF_BENCH_WITH_RENDER
// The renderer's budget: a BtfMaterial evaluation decoded from the LPCA form
// (K = 16, C = 8, Bonn 151 x 151 directions, 3 x 3 direction interpolation,
// bilinear over texels) against the renderer's GGX conductor evaluation.
// Queries at random uv and directions (the BTF's tables do not stay in cache).
struct Queries {
  std::vector<dome::render::ShadingPoint> sp;
  std::vector<Eigen::Vector3f> wo, wi;
};
const Queries& queries() {
  static const Queries q = [] {
    Queries q;
    q.wi = directions(4096, 1);
    q.wo = directions(4096, 2);
    dome::Rng rng(5);
    for (int i = 0; i < 4096; ++i) {
      dome::render::ShadingPoint sp;
      sp.uv = {rng.uniformFloat(), rng.uniformFloat()};
      q.sp.push_back(sp);
    }
    return q;
  }();
  return q;
}

void BM_RenderGgxEvaluate(benchmark::State& state) {
  dome::render::ConductorMaterial m(dome::render::GgxDistribution(0.2f, 0.3f),
                                    dome::render::ConductorFresnel::fromIor({0.2f, 0.9f, 1.1f}, {3.9f, 2.4f, 2.1f}));
  const Queries& q = queries();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.evaluate(q.sp[i & 4095], q.wo[i & 4095], q.wi[i & 4095]));
    ++i;
  }
}
BENCHMARK(BM_RenderGgxEvaluate);

const std::shared_ptr<const CompressedBtf>& benchLpca151() {
  static const std::shared_ptr<const CompressedBtf> c = [] {
    SyntheticBtfSpec spec;
    spec.width = spec.height = 32;
    return std::make_shared<const CompressedBtf>(
        makeCodec("lpca", {{"clusters", 16}, {"components", 8}, {"max_iterations", 5}})->encode(syntheticBtf(spec)));
  }();
  return c;
}

void BM_BtfMaterialEvaluateLpca(benchmark::State& state) {
  BtfMaterialOptions o;
  o.sampling = BtfSampling::Cosine;  // tables are not used by evaluate
  BtfMaterial m(benchLpca151(), o);
  const Queries& q = queries();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.evaluate(q.sp[i & 4095], q.wo[i & 4095], q.wi[i & 4095]));
    ++i;
  }
}
BENCHMARK(BM_BtfMaterialEvaluateLpca);

// The same decode with a layout whose model fits in L2 (4 Bonn rings, 27 x 27
// directions: 0.7 MB of half blocks): the compute and lookup cost without the
// memory latency of the 151 x 151 model (23 MB).
void BM_BtfMaterialEvaluateLpcaCached(benchmark::State& state) {
  static const std::shared_ptr<const CompressedBtf> c = [] {
    SyntheticBtfSpec spec;
    spec.width = spec.height = 32;
    spec.lights = spec.views = bonnLayout(4);
    return std::make_shared<const CompressedBtf>(
        makeCodec("lpca", {{"clusters", 16}, {"components", 8}, {"max_iterations", 5}})->encode(syntheticBtf(spec)));
  }();
  BtfMaterialOptions o;
  o.sampling = BtfSampling::Cosine;
  BtfMaterial m(c, o);
  const Queries& q = queries();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.evaluate(q.sp[i & 4095], q.wo[i & 4095], q.wi[i & 4095]));
    ++i;
  }
}
BENCHMARK(BM_BtfMaterialEvaluateLpcaCached);

// As a path tracer queries it: camera rays of neighbouring pixels hit nearby
// uv with nearly the same view, lights come from anywhere (env sampling):
// uv and wo change every 64 queries (within a texel), wi every query.
void BM_BtfMaterialEvaluateLpcaCoherent(benchmark::State& state) {
  BtfMaterialOptions o;
  o.sampling = BtfSampling::Cosine;
  BtfMaterial m(benchLpca151(), o);
  const Queries& q = queries();
  size_t i = 0;
  for (auto _ : state) {
    size_t group = (i >> 6) & 4095;
    dome::render::ShadingPoint sp = q.sp[group];
    sp.uv += Eigen::Vector2f(float(i & 7), float((i >> 3) & 7)) * (1.f / 512);
    benchmark::DoNotOptimize(m.evaluate(sp, q.wo[group], q.wi[i & 4095]));
    ++i;
  }
}
BENCHMARK(BM_BtfMaterialEvaluateLpcaCoherent);

void BM_RenderGgxEvaluateCoherent(benchmark::State& state) {
  dome::render::ConductorMaterial m(dome::render::GgxDistribution(0.2f, 0.3f),
                                    dome::render::ConductorFresnel::fromIor({0.2f, 0.9f, 1.1f}, {3.9f, 2.4f, 2.1f}));
  const Queries& q = queries();
  size_t i = 0;
  for (auto _ : state) {
    size_t group = (i >> 6) & 4095;
    benchmark::DoNotOptimize(m.evaluate(q.sp[group], q.wo[group], q.wi[i & 4095]));
    ++i;
  }
}
BENCHMARK(BM_RenderGgxEvaluateCoherent);

void BM_BtfMaterialEvaluateRaw(benchmark::State& state) {
  BtfMaterialOptions o;
  o.sampling = BtfSampling::Cosine;
  BtfMaterial m(std::make_shared<const Btf>(benchBtf()), o);
  const Queries& q = queries();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.evaluate(q.sp[i & 4095], q.wo[i & 4095], q.wi[i & 4095]));
    ++i;
  }
}
BENCHMARK(BM_BtfMaterialEvaluateRaw);

// Sampling cost (data-driven tables vs cosine), per sample() call.
void BM_BtfMaterialSample(benchmark::State& state) {
  BtfMaterialOptions o;
  o.sampling = state.range(0) ? BtfSampling::Data : BtfSampling::Cosine;
  BtfMaterial m(benchLpca151(), o);
  const Queries& q = queries();
  dome::Rng rng(6);
  std::vector<Eigen::Vector3f> u;
  for (int i = 0; i < 4096; ++i) u.push_back({rng.uniformFloat(), rng.uniformFloat(), rng.uniformFloat()});
  size_t i = 0;
  for (auto _ : state) {
    const Eigen::Vector3f& r = u[i & 4095];
    benchmark::DoNotOptimize(m.sample(q.sp[i & 4095], q.wo[i & 4095], {r.x(), r.y()}, r.z()));
    ++i;
  }
  state.SetLabel(state.range(0) ? "data" : "cosine");
}
BENCHMARK(BM_BtfMaterialSample)->Arg(0)->Arg(1);
#endif

}  // namespace

BENCHMARK_MAIN();
