// BTF evaluation cost against a GGX evaluation (the renderer's budget: a BTF
// lookup at most 3x a GGX evaluation). Every material is timed on the same
// query sets of bench_queries.h (random, render, vertices), in the same
// binary and run: BM_Evaluate/<queries>/<material> one material after the
// other, BM_DecodeRatio/<queries>/<material> each against GGX interleaved,
// batch by batch (the ratio that holds on a shared machine). On the
// vertices set a BTF decodes a vertex's two lookups together
// (BtfMaterial::evaluatePair, as the integrator's evaluatePdfSample does),
// GGX evaluates each. tests/bench/btf/decode_ratio.py runs this binary and
// prints each BTF material's time over the GGX time on the same query set,
// both ways.
#include "bench_queries.h"
#include "dome/btf/analytic_brdf.h"
#include "dome/btf/btf_eval.h"
#include "dome/btf/synthetic.h"
#include "dome/datasets/random.h"

#ifdef DOME_BTF_BENCH_WITH_RENDER
#include "dome/btf/btf_material.h"
#include "dome/btf/lpca_evaluator.h"
#include "dome/render/materials.h"

#include <sys/mman.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#endif

#include <benchmark/benchmark.h>

#include <cmath>

using namespace dome::btf;
using namespace dome::btf::bench;

namespace {

// Times f(i) for i = 0, 1, 2, ... (the caller wraps i into its query set).
template <typename F>
void loop(benchmark::State& state, F&& f) {
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(f(i++));
}

const Btf& smallBtf() {  // 16 x 16 texels, 151 x 151 directions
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
  static const auto l = directions(1024, 1), v = directions(1024, 2);
  loop(state, [&](size_t i) { return evaluateAnalytic(m, l[i & 1023], v[i & 1023]); });
}
BENCHMARK(BM_GgxEvaluate);

void BM_BtfEvaluateRaw(benchmark::State& state) {
  BtfEvaluator eval(smallBtf());
  static const auto l = directions(1024, 1), v = directions(1024, 2);
  dome::Rng rng(3);
  std::vector<Eigen::Vector2f> uv;
  for (int i = 0; i < 1024; ++i) uv.push_back({rng.uniformFloat(), rng.uniformFloat()});
  loop(state, [&](size_t i) { return eval.evaluate(uv[i & 1023], l[i & 1023], v[i & 1023]); });
}
BENCHMARK(BM_BtfEvaluateRaw);

void BM_BtfDirectionLookup(benchmark::State& state) {
  HemisphereTriangulation tri(bonnLayout().directions);
  static const auto l = directions(1024, 1);
  loop(state, [&](size_t i) { return tri.weights(l[i & 1023]); });
  state.counters["covered_cells"] = tri.coveredCellFraction();
}
BENCHMARK(BM_BtfDirectionLookup);

#ifdef DOME_BTF_BENCH_WITH_RENDER
using MaterialMaker = std::function<std::shared_ptr<const render::Material>()>;

void BM_Evaluate(benchmark::State& state, const MaterialMaker& make, const QuerySet& (*set)()) {
  const std::shared_ptr<const render::Material> m = make();
  const QuerySet& q = set();
  const size_t n = q.size();
  loop(state, [&](size_t i) {
    const Query& query = q[i % n];
    return m->evaluate(query.sp, query.wo, query.wi);
  });
  state.counters["queries"] = double(n);
}

// The ratio itself, measured interleaved: GGX and the material take turns on
// the same batches of 256 queries (the order alternating per batch), each
// batch timed on its own. On a shared machine a neighbour that slows the CPU
// for longer than a batch (tens of microseconds) slows both sides of that
// batch's ratio, where BM_Evaluate's rows, timed one after the other over
// seconds, can each catch a different neighbour. Counters: ratio_to_ggx, the
// median of the per-batch ratios, with its quartiles, and the medians of the
// per-query times (the time column is that of one pair of batches).
template <typename Item, typename Material, typename Reference>
void decodeRatio(benchmark::State& state, const std::vector<Item>& q, Material&& material, Reference&& reference) {
  const size_t n = q.size(), batch = 256;
  using Clock = std::chrono::steady_clock;
  auto timeBatch = [&](auto&& decode, size_t first) {
    const auto start = Clock::now();
    for (size_t i = first; i < first + batch; ++i) benchmark::DoNotOptimize(decode(q[i % n]));
    return std::chrono::duration<double, std::nano>(Clock::now() - start).count() / double(batch);
  };
  std::vector<double> ratio, materialNs, ggxNs;
  size_t first = 0;
  for (auto _ : state) {
    double g, m;
    if (ratio.size() % 2 == 0) {
      g = timeBatch(reference, first);
      m = timeBatch(material, first);
    } else {
      m = timeBatch(material, first);
      g = timeBatch(reference, first);
    }
    ratio.push_back(m / g), materialNs.push_back(m), ggxNs.push_back(g);
    first = (first + batch) % n;
  }
  auto quantile = [](std::vector<double> v, double p) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, size_t(p * double(v.size())))];
  };
  state.counters["ratio_to_ggx"] = quantile(ratio, 0.5);
  state.counters["ratio_q25"] = quantile(ratio, 0.25);
  state.counters["ratio_q75"] = quantile(ratio, 0.75);
  state.counters["material_ns"] = quantile(materialNs, 0.5);
  state.counters["ggx_ns"] = quantile(ggxNs, 0.5);
  state.counters["batches"] = double(ratio.size());
}

void BM_DecodeRatio(benchmark::State& state, const MaterialMaker& make, const QuerySet& (*set)()) {
  const std::shared_ptr<const render::Material> material = make(), reference = ggx();
  decodeRatio(
      state, set(), [&](const Query& x) { return material->evaluate(x.sp, x.wo, x.wi); },
      [&](const Query& x) { return reference->evaluate(x.sp, x.wo, x.wi); });
}

// A path vertex's lookups as the integrator makes them (evaluatePdfSample):
// the BTF decodes a pair together, GGX evaluates each direction. Both called
// on their concrete (final) type, so neither pays a virtual call.
render::RGB decodeVertex(const BtfMaterial& m, const VertexQuery& v) {
  if (v.count == 1) return m.evaluate(v.sp, v.wo, v.wi[0]);
  const std::array<render::RGB, 2> f = m.evaluatePair(v.sp, v.wo, v.wi[0], v.wi[1]);
  return f[0] + f[1];
}
render::RGB decodeVertex(const render::ConductorMaterial& m, const VertexQuery& v) {
  render::RGB f = m.evaluate(v.sp, v.wo, v.wi[0]);
  if (v.count == 2) f += m.evaluate(v.sp, v.wo, v.wi[1]);
  return f;
}

template <typename M>
const M& as(const std::shared_ptr<const render::Material>& m) {
  const M* concrete = dynamic_cast<const M*>(m.get());
  if (!concrete) throw std::logic_error("btf_eval_bench: a vertex benchmark's material has the wrong type");
  return *concrete;
}

double lookupsPerVertex(const VertexSet& v) {
  double lookups = 0;
  for (const VertexQuery& x : v) lookups += x.count;
  return lookups / double(v.size());
}

template <typename M>
void BM_EvaluateVertices(benchmark::State& state, const MaterialMaker& make) {
  const std::shared_ptr<const render::Material> made = make();
  const M& m = as<M>(made);
  const VertexSet& v = renderVertices();
  loop(state, [&](size_t i) { return decodeVertex(m, v[i % v.size()]); });
  state.counters["vertices"] = double(v.size());
  state.counters["lookups_per_vertex"] = lookupsPerVertex(v);
}

void BM_DecodeRatioVertices(benchmark::State& state, const MaterialMaker& make) {
  const std::shared_ptr<const render::Material> made = make(), reference = ggx();
  const BtfMaterial& m = as<BtfMaterial>(made);
  const render::ConductorMaterial& g = as<render::ConductorMaterial>(reference);
  decodeRatio(
      state, renderVertices(), [&](const VertexQuery& x) { return decodeVertex(m, x); },
      [&](const VertexQuery& x) { return decodeVertex(g, x); });
  state.counters["lookups_per_vertex"] = lookupsPerVertex(renderVertices());
}

// What every LPCA decode pays before it reads a block, on the same queries:
// the light and the view lookup in the 151-direction triangulations and the
// 4 bilinear texels' clusters (no view cache, no blocks, no blend). Its
// ratio to GGX is the floor under any blend of the stored samples.
const LpcaEvaluator& lpca151Evaluator() {
  static const LpcaEvaluator eval(*lpca151());
  return eval;
}

void BM_LookupsOnly(benchmark::State& state, const QuerySet& (*set)()) {
  const LpcaEvaluator& eval = lpca151Evaluator();
  const HemisphereTriangulation &lights = eval.lightTriangulation(), &views = eval.viewTriangulation();
  const QuerySet& q = set();
  const size_t n = q.size();
  const float w = float(eval.width()), h = float(eval.height());
  loop(state, [&](size_t i) {
    const Query& query = q[i % n];
    const DirectionWeights l = lights.lightWeights(query.wi), v = views.weights(query.wo);
    const Eigen::Vector2f uv(query.sp.uv.x(), query.sp.uv.y());
    const Eigen::Vector2f other(std::min(uv.x() + 1 / w, 1.f), std::min(uv.y() + 1 / h, 1.f));
    const int clusters = eval.cluster(eval.texelAt(uv)) + eval.cluster(eval.texelAt({other.x(), uv.y()})) +
                         eval.cluster(eval.texelAt({uv.x(), other.y()})) + eval.cluster(eval.texelAt(other));
    return l.weight[0] * v.weight[1] + float(l.index[2] + v.index[0] + clusters);
  });
  state.counters["queries"] = double(n);
}

// The other half of the exact decode, on the same queries: only the reads
// of the 64-byte blocks that the exact filter reads (per distinct cluster of
// the 4 bilinear texels, the 3 x 3 view and light samples), at the offsets
// the evaluator's layout gives them ([cluster][view][light], lpca_evaluator.h)
// in a buffer of the model's size, allocated the same way (2 MB aligned,
// huge pages advised). The lookups are done beforehand, outside the timing.
// Summed with lpca151_lookups_only it says how far below the 3x budget any
// exact blend of this model can get on this machine.
void BM_BlockReadsOnly(benchmark::State& state, const QuerySet& (*set)()) {
  const LpcaEvaluator& eval = lpca151Evaluator();
  const HemisphereTriangulation &lights = eval.lightTriangulation(), &views = eval.viewTriangulation();
  const size_t lightCount = lights.directionCount(), viewCount = views.directionCount(), lineBytes = 64;
  const size_t bytes = size_t(eval.clusters()) * viewCount * lightCount * lineBytes, align = size_t(2) << 20;
  std::unique_ptr<unsigned char, decltype(&std::free)> buffer(
      static_cast<unsigned char*>(std::aligned_alloc(align, (bytes + align - 1) / align * align)), &std::free);
  madvise(buffer.get(), bytes, MADV_HUGEPAGE);
  for (size_t i = 0; i < bytes; ++i) buffer.get()[i] = static_cast<unsigned char>(i * 37);
  // Per query its lines, as the exact filter finds them: the 4 texels of the
  // bilinear footprint (texel centres at (i + 0.5) / width, clamped at the
  // border), their distinct clusters, 9 blocks each.
  const QuerySet& q = set();
  std::vector<uint32_t> start{0}, line;
  const int w = eval.width(), h = eval.height();
  for (const Query& query : q) {
    const DirectionWeights l = lights.lightWeights(query.wi), v = views.weights(query.wo);
    const float fx = std::clamp(query.sp.uv.x(), 0.f, 1.f) * float(w) - 0.5f;
    const float fy = std::clamp(query.sp.uv.y(), 0.f, 1.f) * float(h) - 0.5f;
    const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
    std::vector<int32_t> clusters;
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const int x = std::clamp(x0 + dx, 0, w - 1), y = std::clamp(y0 + dy, 0, h - 1);
        const int32_t k = eval.cluster(size_t(y) * size_t(w) + size_t(x));
        if (std::find(clusters.begin(), clusters.end(), k) == clusters.end()) clusters.push_back(k);
      }
    for (int32_t k : clusters)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i)
          line.push_back(uint32_t((size_t(k) * viewCount + size_t(v.index[size_t(j)])) * lightCount +
                                  size_t(l.index[size_t(i)])));
    start.push_back(uint32_t(line.size()));
  }
  const size_t n = q.size();
  double lines = 0;
  loop(state, [&](size_t i) {
    const size_t query = i % n;
    uint64_t sum = 0;
    for (uint32_t k = start[query]; k < start[query + 1]; ++k) {
      const unsigned char* block = buffer.get() + size_t(line[k]) * lineBytes;
      uint64_t word[8];
      std::memcpy(word, block, sizeof word);
      for (uint64_t x : word) sum += x;
    }
    return sum;
  });
  for (size_t i = 0; i < n; ++i) lines += double(start[i + 1] - start[i]);
  state.counters["queries"] = double(n);
  state.counters["blocks_per_query"] = lines / double(n);
}

// Sampling cost (data-driven tables vs cosine), per sample() call.
void BM_BtfMaterialSample(benchmark::State& state) {
  BtfMaterialOptions o;
  o.sampling = state.range(0) ? BtfSampling::Data : BtfSampling::Cosine;
  BtfMaterial m(lpca151(), o);
  const QuerySet& q = randomQueries();
  dome::Rng rng(6);
  std::vector<Eigen::Vector3f> u;
  for (int i = 0; i < 4096; ++i) u.push_back({rng.uniformFloat(), rng.uniformFloat(), rng.uniformFloat()});
  loop(state, [&](size_t i) {
    const Eigen::Vector3f& r = u[i & 4095];
    return m.sample(q[i & 4095].sp, q[i & 4095].wo, {r.x(), r.y()}, r.z());
  });
  state.SetLabel(state.range(0) ? "data" : "cosine");
}
BENCHMARK(BM_BtfMaterialSample)->Arg(0)->Arg(1);

// Not a timing: what the dominant-cluster texel filter changes on each query
// set (LPCA 151, half storage): relative RMS difference to the exact
// bilinear decode, and the share of queries whose 4 texels span clusters.
void BM_DominantFilterError(benchmark::State& state, const QuerySet& (*set)()) {
  const QuerySet& q = set();
  LpcaEvaluator eval(*lpca151());
  double diff = 0, ref = 0;
  size_t mixed = 0;
  for (const Query& query : q) {
    Eigen::Vector3f exact = eval.evaluate(query.sp.uv, query.wi, query.wo, LpcaEvaluator::TexelFilter::Exact);
    Eigen::Vector3f dominant = eval.evaluate(query.sp.uv, query.wi, query.wo, LpcaEvaluator::TexelFilter::Dominant);
    diff += double((dominant - exact).squaredNorm());
    ref += double(exact.squaredNorm());
    mixed += dominant != exact;
  }
  for (auto _ : state) benchmark::DoNotOptimize(diff);
  state.counters["relative_rms_difference"] = std::sqrt(diff / std::max(1e-30, ref));
  state.counters["differing_share"] = double(mixed) / double(q.size());
}
BENCHMARK_CAPTURE(BM_DominantFilterError, random, randomQueries)->Iterations(1);
BENCHMARK_CAPTURE(BM_DominantFilterError, render, renderQueries)->Iterations(1);

// BM_Evaluate/<queries>/<material>: every material on every query set;
// BM_DecodeRatio/<queries>/<material>: every material but GGX against GGX.
const bool registered = [] {
  using F = LpcaEvaluator::TexelFilter;
  using D = LpcaEvaluator::DirectionFilter;
  const std::vector<std::pair<std::string, MaterialMaker>> materials = {
      {"ggx", ggx},
      {"lpca151_dominant", [] { return lpcaMaterial(lpca151(), F::Dominant); }},
      {"lpca151_exact", [] { return lpcaMaterial(lpca151(), F::Exact); }},
      // The unbiased stochastic filters (lpca_evaluator.h): one texel drawn
      // (9 blocks), and one texel and one (view, light) sample (1 block).
      {"lpca151_stochastic_texel", [] { return lpcaMaterial(lpca151(), F::Stochastic); }},
      {"lpca151_stochastic", [] { return lpcaMaterial(lpca151(), F::Stochastic, D::Stochastic); }},
      // The same material and model size at 128 x 128 texels, as a measured
      // BTF has them: fewer clusters per bilinear footprint (bench_queries.h).
      {"lpca151_128_exact", [] { return lpcaMaterial(lpca151Atlas128(), F::Exact); }},
      {"lpca151_128_dominant", [] { return lpcaMaterial(lpca151Atlas128(), F::Dominant); }},
      // A model that fits in L2 (4 Bonn rings, 27 x 27 directions, 0.7 MB):
      // the compute and lookup cost without the memory latency.
      {"lpca27_exact", [] { static const auto c = lpcaBtf(4); return lpcaMaterial(c, F::Exact); }},
      {"lpca27_dominant", [] { static const auto c = lpcaBtf(4); return lpcaMaterial(c, F::Dominant); }},
      {"lpca27_stochastic", [] { static const auto c = lpcaBtf(4); return lpcaMaterial(c, F::Stochastic, D::Stochastic); }},
      {"raw151", [] {
         BtfMaterialOptions o;
         o.sampling = BtfSampling::Cosine;
         return std::make_shared<const BtfMaterial>(std::make_shared<const Btf>(smallBtf()), o);
       }},
  };
  const std::vector<std::pair<std::string, const QuerySet& (*)()>> sets = {{"random", randomQueries},
                                                                          {"render", renderQueries}};
  for (const auto& [setName, set] : sets) {
    benchmark::RegisterBenchmark(("BM_Evaluate/" + setName + "/lpca151_lookups_only").c_str(), BM_LookupsOnly, set);
    benchmark::RegisterBenchmark(("BM_Evaluate/" + setName + "/lpca151_block_reads_only").c_str(), BM_BlockReadsOnly,
                                 set);
  }
  for (const auto& [name, make] : materials) {
    // Built once (the benchmark function runs several times per benchmark).
    auto cache = std::make_shared<std::shared_ptr<const render::Material>>();
    MaterialMaker once = [cache, make = make] {
      if (!*cache) *cache = make();
      return *cache;
    };
    for (const auto& [setName, set] : sets) {
      benchmark::RegisterBenchmark(("BM_Evaluate/" + setName + "/" + name).c_str(), BM_Evaluate, once, set);
      if (name != "ggx")
        benchmark::RegisterBenchmark(("BM_DecodeRatio/" + setName + "/" + name).c_str(), BM_DecodeRatio, once, set);
    }
    if (name == "ggx") {
      benchmark::RegisterBenchmark("BM_Evaluate/vertices/ggx", BM_EvaluateVertices<render::ConductorMaterial>, once);
    } else {
      benchmark::RegisterBenchmark(("BM_Evaluate/vertices/" + name).c_str(), BM_EvaluateVertices<BtfMaterial>, once);
      benchmark::RegisterBenchmark(("BM_DecodeRatio/vertices/" + name).c_str(), BM_DecodeRatioVertices, once);
    }
  }
  return true;
}();
#endif

}  // namespace

BENCHMARK_MAIN();
