#include "dome/btf/completion_benchmark.h"

#include "dome/btf/lpca_stream.h"
#include "dome/btf/masked_lpca.h"
#include "dome/datasets/error.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace dome::btf {

Btf seenTexelSample(const Btf& btf, size_t maxTexels) {
  const size_t e = btf.entriesPerTexel(), d = btf.dimension();
  std::vector<size_t> seen;
  for (size_t t = 0; t < btf.texelCount(); ++t)
    if (btf.missing.empty() ||
        std::any_of(btf.missing.begin() + long(t * e), btf.missing.begin() + long((t + 1) * e), [](uint8_t m) { return m == 0; }))
      seen.push_back(t);
  std::vector<size_t> pick;
  for (size_t i : strideSample(seen.size(), maxTexels)) pick.push_back(seen[i]);
  Btf out = makeBtf(int(pick.size()), 1, btf.lights, btf.views);
  out.missing.assign(pick.size() * e, 0);
  for (size_t i = 0; i < pick.size(); ++i) {
    std::copy(btf.values.begin() + long(pick[i] * d), btf.values.begin() + long((pick[i] + 1) * d),
              out.values.begin() + long(i * d));
    if (!btf.missing.empty())
      std::copy(btf.missing.begin() + long(pick[i] * e), btf.missing.begin() + long((pick[i] + 1) * e),
                out.missing.begin() + long(i * e));
  }
  return out;
}

std::vector<CompletionBenchmarkRow> benchmarkCompletion(const Btf& measured, const CompletionBenchmarkOptions& options,
                                                        const std::function<void(const CompletionBenchmarkRow&)>& onRow) {
  const Btf truth = seenTexelSample(measured, options.maxTexels);
  const size_t e = truth.entriesPerTexel(), d = truth.dimension(), n = truth.texelCount();
  if (n == 0) throw InputError("completion benchmark: the BTF has no seen texel");

  // The compression reference: the masked LPCA of the sample with nothing
  // hidden, and each texel's reconstruction from all its present entries.
  std::vector<float> reference(n * d);
  {
    RowMatrixXf rows = texelMatrix(truth);
    std::vector<uint8_t> present(n * e);
    for (size_t i = 0; i < present.size(); ++i) present[i] = truth.missing[i] ? 0 : 1;
    MaskedLpcaOptions m;
    m.clusters = options.completion.lpca.clusters;
    m.components = options.completion.lpca.components;
    m.iterations = options.completion.maskedIterations;
    m.localRounds = options.completion.localRounds;
    m.ridge = options.completion.ridge;
    m.seed = options.completion.lpca.seed;
    const RowMatrixXf original = rows;
    MaskedLpcaResult fit = fitMaskedLpca(rows, present, truth.views, truth.lights, m);
#pragma omp parallel for schedule(dynamic, 8)
    for (long t = 0; t < long(n); ++t) {
      std::vector<uint8_t> p(present.begin() + long(size_t(t) * e), present.begin() + long(size_t(t + 1) * e));
      reconstructVector(fit.model, p, options.completion.ridge, original.row(t).data(), &reference[size_t(t) * d]);
    }
  }

  // (pattern, fraction) runs: the sweeps, then the measured masks once.
  struct Run {
    std::string pattern;
    double fraction;
    Btf hidden;
  };
  std::vector<Run> runs;
  for (HidePattern pattern : options.patterns)
    for (double fraction : options.fractions) {
      Run run{pattern == HidePattern::Random ? "random" : "cones", fraction, truth};
      hideEntries(run.hidden, pattern, fraction, options.texelFraction, options.seed);
      runs.push_back(std::move(run));
    }
  if (!options.masks.empty()) {
    Run run{"measured", 0, truth};
    hideByMasks(run.hidden, options.masks, options.texelFraction, options.seed);
    size_t present = 0, hiddenNow = 0;
    for (size_t t = 0; t < n; ++t) {
      bool chosen = false;
      for (size_t i = t * e; i < (t + 1) * e; ++i) chosen |= run.hidden.missing[i] && !truth.missing[i];
      if (!chosen) continue;
      for (size_t i = t * e; i < (t + 1) * e; ++i) present += !truth.missing[i], hiddenNow += run.hidden.missing[i] && !truth.missing[i];
    }
    run.fraction = double(hiddenNow) / double(std::max<size_t>(1, present));
    runs.push_back(std::move(run));
  }

  std::vector<CompletionBenchmarkRow> rows;
  for (const Run& run : runs) {
      const Btf& hidden = run.hidden;
      std::vector<size_t> newlyHidden;  // entries present in the truth and hidden now
      for (size_t i = 0; i < n * e; ++i)
        if (hidden.missing[i] && !truth.missing[i]) newlyHidden.push_back(i);
      for (CompletionMethod method : options.methods) {
        CompletionBenchmarkRow row;
        row.pattern = run.pattern;
        row.fraction = run.fraction;
        row.method = completionMethodName(method);
        row.hiddenEntries = newlyHidden.size();
        Btf completed = hidden;
        CompletionOptions o = options.completion;
        o.method = method;
        auto start = std::chrono::steady_clock::now();
        try {
          completeBtf(completed, o);
        } catch (const InputError& error) {
          row.skipped = true;
          row.note = error.what();
        }
        row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (!row.skipped) {
          double sum = 0, ref = 0, compression = 0;
          for (size_t i : newlyHidden)
            for (size_t c = 0; c < 3; ++c) {
              const double t = halfToFloat(truth.values[3 * i + c]);
              const double x = halfToFloat(completed.values[3 * i + c]);
              const double r = reference[(i / e) * d + 3 * (i % e) + c];
              sum += (x - t) * (x - t), ref += t * t, compression += (r - t) * (r - t);
            }
          const double values = double(3 * std::max<size_t>(1, newlyHidden.size()));
          row.rmse = std::sqrt(sum / values);
          row.relativeRmse = std::sqrt(sum / std::max(1e-30, ref));
          row.compressionRmse = std::sqrt(compression / values);
        }
        rows.push_back(row);
        if (onRow) onRow(row);
      }
    }
  return rows;
}

}  // namespace dome::btf
