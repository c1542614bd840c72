// The completion benchmark on a measured BTF: known (present) entries are
// hidden, at random or in the cone shapes occlusion leaves, at several
// fractions, completed by each method, and the completion compared with the
// measured values on exactly the hidden entries (rows: pattern random, cones
// or measured; fraction: of the present entries of the chosen texels). Beside each run, the
// compression reference: the masked LPCA fitted with nothing hidden,
// reconstructing the same entries (what the model class costs when the
// entries are known), so completion error / compression error says what the
// hiding costs beyond the model.
//
// Measured BTFs of sparse rigs have no complete texel; the paper's method
// (which trains on complete texels) is then reported as skipped.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/completion.h"
#include "dome/btf/synthetic.h"

#include <functional>
#include <string>
#include <vector>

namespace dome::btf {

struct CompletionBenchmarkOptions {
  std::vector<CompletionMethod> methods = {CompletionMethod::MaskedLpca, CompletionMethod::MaskedPca,
                                           CompletionMethod::Paper,      CompletionMethod::Nearest,
                                           CompletionMethod::Mean,       CompletionMethod::Zero};
  std::vector<HidePattern> patterns = {HidePattern::Random, HidePattern::Cones};
  std::vector<double> fractions = {0.1, 0.2, 0.4, 0.6, 0.8};
  // Also the shapes a real measurement leaves: each chosen texel loses, on
  // top of its own, the missing entries of one of these masks (one byte per
  // entry; e.g. the incomplete texels of a measured BTF). Empty: not run.
  std::vector<std::vector<uint8_t>> masks;
  double texelFraction = 0.5;  // texels whose entries are hidden (the rest keep theirs)
  size_t maxTexels = 4096;     // a strided sample of the seen texels, when there are more
  CompletionOptions completion;  // K, C, ridge, seed of every model-based method
  uint64_t seed = 1;
};

struct CompletionBenchmarkRow {
  std::string pattern, method;
  double fraction = 0;
  size_t hiddenEntries = 0;
  double rmse = 0, relativeRmse = 0;  // on the hidden entries, against the measured values
  double compressionRmse = 0;         // the reference model's, on the same entries
  double seconds = 0;
  bool skipped = false;
  std::string note;  // why a method was skipped
};

// The seen texels of a BTF (at most `maxTexels`, strided) as a 1-row BTF.
Btf seenTexelSample(const Btf& btf, size_t maxTexels);

// Every (pattern, fraction, method); `row` is called as each finishes.
std::vector<CompletionBenchmarkRow> benchmarkCompletion(
    const Btf& measured, const CompletionBenchmarkOptions& options,
    const std::function<void(const CompletionBenchmarkRow&)>& row = {});

}  // namespace dome::btf
