// BTF evaluation cost against an analytic GGX evaluation (the renderer's
// budget: a BTF lookup at most 3x a GGX evaluation). Raw: 3 x 3 direction
// samples, bilinear over 4 texels, half floats. LPCA: the same 36 entries
// decoded from cluster mean + C coefficients.
#include "dome/btf/analytic_brdf.h"
#include "dome/btf/btf_eval.h"
#include "dome/btf/lpca.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/random.h"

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

}  // namespace

BENCHMARK_MAIN();
