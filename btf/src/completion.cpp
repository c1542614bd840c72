#include "dome/btf/completion.h"

#include "dome/btf/linalg.h"
#include "dome/btf/btf_file.h"
#include "dome/btf/lpca_stream.h"
#include "dome/btf/masked_lpca.h"
#include "dome/datasets/progress.h"
#include "dome/datasets/error.h"

#include <Eigen/Dense>

#include <algorithm>
#include <optional>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace dome::btf {

CompletionMethod completionMethodFromName(const std::string& name) {
  if (name == "masked-lpca") return CompletionMethod::MaskedLpca;
  if (name == "masked-pca") return CompletionMethod::MaskedPca;
  if (name == "paper" || name == "lpca") return CompletionMethod::Paper;
  if (name == "zero") return CompletionMethod::Zero;
  if (name == "mean") return CompletionMethod::Mean;
  if (name == "nearest") return CompletionMethod::Nearest;
  throw InputError("unknown completion method '" + name + "' (masked-lpca, masked-pca, paper, zero, mean, nearest)");
}

const char* completionMethodName(CompletionMethod method) {
  switch (method) {
    case CompletionMethod::MaskedLpca: return "masked-lpca";
    case CompletionMethod::MaskedPca: return "masked-pca";
    case CompletionMethod::Paper: return "paper";
    case CompletionMethod::Zero: return "zero";
    case CompletionMethod::Mean: return "mean";
    case CompletionMethod::Nearest: return "nearest";
  }
  return "?";
}

UnseenFill unseenFillFromName(const std::string& name) {
  if (name == "mean") return UnseenFill::Mean;
  if (name == "zero") return UnseenFill::Zero;
  throw InputError("unknown unseen-texel fill '" + name + "' (mean, zero)");
}

Eigen::MatrixXd dataRidgeWeights(const LpcaResult& fit, const RowMatrixXf& training) {
  const LpcaModel& m = fit.model;
  int k = m.clusters(), c = m.components();
  Eigen::MatrixXd coeffSq = Eigen::MatrixXd::Zero(k, c);
  Eigen::VectorXd residualSq = Eigen::VectorXd::Zero(k), members = Eigen::VectorXd::Zero(k);
  for (Eigen::Index i = 0; i < training.rows(); ++i) {
    int j = fit.assignment[size_t(i)];
    Eigen::VectorXf centred = training.row(i).transpose() - m.means.row(j).transpose();
    Eigen::VectorXf coeff = m.bases[size_t(j)].transpose() * centred;
    residualSq[j] += double((centred - m.bases[size_t(j)] * coeff).squaredNorm());
    coeffSq.row(j) += coeff.cast<double>().array().square().matrix().transpose();
    members[j] += 1;
  }
  // Floors keep the system solvable: a cluster with no spread along a
  // component (fewer members than components) pins that coefficient at 0.
  Eigen::MatrixXd weights(k, c);
  for (int j = 0; j < k; ++j) {
    double n = std::max(1.0, members[j]);
    double sigma2 = std::max(1e-12, residualSq[j] / (n * double(m.dimension())));
    for (int q = 0; q < c; ++q) weights(j, q) = sigma2 / std::max(1e-30, coeffSq(j, q) / n);
  }
  return weights;
}


CompletionModel::CompletionModel(const LpcaModel& model) : model_(model) {
  for (const Eigen::MatrixXf& b : model.bases) rowMajor_.emplace_back(b);
}

int CompletionModel::reconstruct(const float* vector, const std::vector<uint8_t>& present, double ridge,
                                 const Eigen::MatrixXd* ridgeWeights, float* full) const {
  const int c = model_.components();
  int best = 0;
  double bestResidual = INFINITY;
  Eigen::VectorXf z(c), bestZ = Eigen::VectorXf::Zero(c);
  for (int k = 0; k < model_.clusters(); ++k) {
    const Eigen::VectorXf mean = model_.means.row(k).transpose();
    Eigen::VectorXd diagonal;
    if (ridgeWeights) diagonal = ridgeWeights->row(k).transpose();
    const double residual = maskedLeastSquares(vector, present.data(), present.size(), mean.data(),
                                               rowMajor_[size_t(k)].data(), c, ridge, z.data(),
                                               ridgeWeights ? diagonal.data() : nullptr);
    if (residual < bestResidual) bestResidual = residual, best = k, bestZ = z;
  }
  Eigen::Map<Eigen::VectorXf>(full, model_.dimension()) =
      model_.means.row(best).transpose() + model_.bases[size_t(best)] * bestZ;
  return best;
}

int CompletionModel::complete(float* vector, const std::vector<uint8_t>& present, double ridge,
                              const Eigen::MatrixXd* ridgeWeights) const {
  thread_local std::vector<float> full;
  full.resize(size_t(model_.dimension()));
  const int best = reconstruct(vector, present, ridge, ridgeWeights, full.data());
  for (size_t e = 0; e < present.size(); ++e)
    if (!present[e])
      for (int c = 0; c < 3; ++c) vector[3 * e + size_t(c)] = full[3 * e + size_t(c)];
  return best;
}

int completeVector(const LpcaModel& model, const std::vector<uint8_t>& present, double ridge, float* vector) {
  return CompletionModel(model).complete(vector, present, ridge);
}

int completeVector(const LpcaModel& model, const std::vector<uint8_t>& present, const Eigen::MatrixXd& ridgeWeights,
                   float* vector) {
  return CompletionModel(model).complete(vector, present, 0, &ridgeWeights);
}

int reconstructVector(const LpcaModel& model, const std::vector<uint8_t>& present, double ridge, const float* vector,
                      float* reconstruction) {
  return CompletionModel(model).reconstruct(vector, present, ridge, nullptr, reconstruction);
}

namespace {

float angleBetween(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Per direction, all directions of the layout by increasing angle.
std::vector<std::vector<std::pair<float, int>>> neighbourOrder(const DirectionLayout& layout) {
  std::vector<std::vector<std::pair<float, int>>> out(layout.size());
  for (size_t i = 0; i < layout.size(); ++i) {
    for (size_t j = 0; j < layout.size(); ++j)
      out[i].push_back({angleBetween(layout.directions[i], layout.directions[j]), int(j)});
    std::sort(out[i].begin(), out[i].end());
  }
  return out;
}

void fillMean(float* vector, const std::vector<uint8_t>& present) {
  double sum[3] = {0, 0, 0};
  size_t n = 0;
  for (size_t e = 0; e < present.size(); ++e)
    if (present[e]) {
      for (int c = 0; c < 3; ++c) sum[c] += vector[3 * e + size_t(c)];
      ++n;
    }
  for (size_t e = 0; e < present.size(); ++e)
    if (!present[e])
      for (int c = 0; c < 3; ++c) vector[3 * e + size_t(c)] = n ? float(sum[c] / double(n)) : 0.0f;
}

// The present entry nearest in (angle of view)^2 + (angle of light)^2. The
// distance separates: first, per view v' and light l, the nearest present
// light of v' (its sorted neighbour list, first present one); then per
// missing (v, l) the view v' minimising angle(v, v')^2 + that light's
// angle^2, walking v's sorted list until angle(v, v')^2 alone reaches the
// best. Ties go to the nearer-ranked view, then the nearer-ranked light:
// the order a best-first walk over the two sorted lists would give.
void fillNearest(float* vector, const std::vector<uint8_t>& present, size_t lights,
                 const std::vector<std::vector<std::pair<float, int>>>& lightOrder,
                 const std::vector<std::vector<std::pair<float, int>>>& viewOrder) {
  const size_t views = present.size() / lights;
  // nearestLight[v' * L + l]: (squared angle, light index) of l's nearest present light in view v', or (inf, -1).
  std::vector<std::pair<float, int>> nearestLight(present.size(), {INFINITY, -1});
  for (size_t v = 0; v < views; ++v) {
    const uint8_t* row = present.data() + v * lights;
    if (std::none_of(row, row + lights, [](uint8_t p) { return p != 0; })) continue;
    for (size_t l = 0; l < lights; ++l)
      for (const auto& [angle, j] : lightOrder[l])
        if (row[j]) {
          nearestLight[v * lights + l] = {angle * angle, j};
          break;
        }
  }
  std::vector<float> source(vector, vector + 3 * present.size());
  for (size_t e = 0; e < present.size(); ++e) {
    if (present[e]) continue;
    size_t v = e / lights, l = e % lights;
    float best = INFINITY;
    size_t bestEntry = SIZE_MAX;
    for (const auto& [angle, w] : viewOrder[v]) {
      float a2 = angle * angle;
      if (a2 > best) break;  // every later view is at least this far
      const auto& [lightDistance, j] = nearestLight[size_t(w) * lights + l];
      if (j >= 0 && a2 + lightDistance < best) best = a2 + lightDistance, bestEntry = size_t(w) * lights + size_t(j);
    }
    for (int c = 0; c < 3; ++c) vector[3 * e + size_t(c)] = bestEntry == SIZE_MAX ? 0.0f : source[3 * bestEntry + size_t(c)];
  }
}

}  // namespace

namespace {

// Where completion reads texels from and writes them to: a Btf in memory or
// a pair of files.
struct TexelStore {
  size_t texels = 0;
  DirectionLayout lights, views;
  std::function<Btf(size_t first, size_t count)> read;                // values and mask of a range
  std::function<void(size_t first, size_t count, uint8_t* mask)> readMissing;
  std::function<void(size_t first, const Btf& chunk)> write;         // completed range, in order
};

bool isModelMethod(CompletionMethod m) {
  return m == CompletionMethod::MaskedLpca || m == CompletionMethod::MaskedPca || m == CompletionMethod::Paper;
}

// Rows of the given texels, with their present masks (1 present).
void gatherRows(const TexelStore& store, const std::vector<size_t>& texels, RowMatrixXf& rows,
                std::vector<uint8_t>& present) {
  const size_t e = store.lights.size() * store.views.size();
  rows.resize(Eigen::Index(texels.size()), Eigen::Index(3 * e));
  present.assign(texels.size() * e, 1);
  // Consecutive texels are read as one range.
  for (size_t i = 0; i < texels.size();) {
    size_t j = i + 1;
    while (j < texels.size() && texels[j] == texels[j - 1] + 1 && j - i < 256) ++j;
    Btf part = store.read(texels[i], j - i);
    for (size_t k = i; k < j; ++k) {
      rows.row(Eigen::Index(k)) = texelMatrix(part, k - i, 1).row(0);
      if (!part.missing.empty())
        for (size_t x = 0; x < e; ++x) present[k * e + x] = part.missing[(k - i) * e + x] ? 0 : 1;
    }
    i = j;
  }
}

// Strided sample of at most `cap` of `from` (all when fewer).
std::vector<size_t> sampleOf(const std::vector<size_t>& from, size_t cap) {
  std::vector<size_t> out;
  for (size_t i : strideSample(from.size(), cap)) out.push_back(from[i]);
  return out;
}

struct Completer {
  const CompletionOptions& options;
  size_t entries, lights;
  int minPresent;
  std::optional<CompletionModel> model, global;  // global: masked methods' PCA for texels with too few entries
  Eigen::MatrixXd dataWeights;      // paper with ridgeFromData
  std::vector<std::vector<std::pair<float, int>>> lightOrder, viewOrder;  // nearest

  // Complete one seen, incomplete texel in place; true when it had too few entries.
  bool complete(float* row, const std::vector<uint8_t>& present) const {
    const size_t count = size_t(std::count(present.begin(), present.end(), uint8_t(1)));
    switch (options.method) {
      case CompletionMethod::Zero:
        for (size_t e = 0; e < entries; ++e)
          if (!present[e])
            for (int c = 0; c < 3; ++c) row[3 * e + size_t(c)] = 0;
        return false;
      case CompletionMethod::Mean: fillMean(row, present); return false;
      case CompletionMethod::Nearest: fillNearest(row, present, lights, lightOrder, viewOrder); return false;
      case CompletionMethod::Paper:
        if (count < size_t(minPresent)) return fillMean(row, present), true;
        model->complete(row, present, options.ridge, options.ridgeFromData ? &dataWeights : nullptr);
        return false;
      case CompletionMethod::MaskedLpca:
      case CompletionMethod::MaskedPca:
        if (count < size_t(minPresent)) return global->complete(row, present, options.ridge), true;
        model->complete(row, present, options.ridge);
        return false;
    }
    return false;
  }
};

CompletionReport completeStore(const TexelStore& store, const CompletionOptions& options) {
  auto start = std::chrono::steady_clock::now();
  CompletionReport report;
  const size_t e = store.lights.size() * store.views.size(), d = 3 * e, n = store.texels;
  // Pass 1, masks only: which texels are complete, incomplete, never seen.
  std::vector<size_t> completeList, seenList;
  std::vector<uint8_t> kind(n, 0);  // 0 complete, 1 incomplete, 2 unseen
  {
    const size_t chunk = std::max<size_t>(1, (size_t(64) << 20) / std::max<size_t>(1, e));
    std::vector<uint8_t> mask;
    for (size_t first = 0; first < n; first += chunk) {
      const size_t count = std::min(chunk, n - first);
      mask.resize(count * e);
      store.readMissing(first, count, mask.data());
      for (size_t t = 0; t < count; ++t) {
        const uint8_t* m = &mask[t * e];
        const size_t missing = size_t(std::count_if(m, m + e, [](uint8_t x) { return x != 0; }));
        report.filledEntries += missing;
        kind[first + t] = missing == 0 ? 0 : missing == e ? 2 : 1;
        if (missing == 0) completeList.push_back(first + t);
        if (missing < e) seenList.push_back(first + t);
        if (missing == e) report.unseenTexels.push_back(first + t);
      }
    }
  }
  report.completeTexels = completeList.size();
  report.incompleteTexels = n - completeList.size();
  const int k = options.lpca.clusters, c = options.lpca.components;
  Completer completer{options, e, store.lights.size(), options.minPresent > 0 ? options.minPresent : c + 1, {}, {}, {}, {}, {}};

  // Before the long work: can the method run, does its sample fit?
  const bool masked = options.method == CompletionMethod::MaskedLpca || options.method == CompletionMethod::MaskedPca;
  if (options.method == CompletionMethod::Paper && report.incompleteTexels > report.unseenTexels.size() &&
      completeList.size() < size_t(k))
    throw InputError("the paper's completion fits LPCA on complete texels and needs at least " + std::to_string(k) +
                     " (-k); the BTF has " + std::to_string(completeList.size()) +
                     ": use --method masked-lpca, which fits on the present entries of every texel");
  if (masked && report.incompleteTexels > report.unseenTexels.size() && seenList.size() < size_t(c + 1))
    throw InputError("masked completion needs at least " + std::to_string(c + 1) + " seen texels (-c + 1); the BTF has " +
                     std::to_string(seenList.size()));
  size_t cap = options.sampleTexels;
  if (options.memoryBytes > 0) {
    const size_t perRow = d * sizeof(float) * (masked ? 2 : 1) + e;  // the rows (and the local fit's copy) and masks
    const size_t fit = options.memoryBytes / 2 / perRow;
    const size_t need = masked ? size_t(c + 1) : size_t(std::max(k, 1));
    if (fit < need)
      throw InputError("completion: a sample of " + std::to_string(need) + " texels of " + std::to_string(d) +
                       " values needs " + std::to_string(double(need * perRow * 2) / 1e9) +
                       " GB, more than the memory budget: raise --memory");
    cap = std::min(cap, fit);
  }
  const std::vector<size_t> seenSample = sampleOf(seenList, cap);

  auto fitStart = std::chrono::steady_clock::now();
  const bool needsSample = report.incompleteTexels > report.unseenTexels.size() || options.unseen == UnseenFill::Mean;
  if (isModelMethod(options.method) && report.incompleteTexels > report.unseenTexels.size()) {
    if (masked) {
      RowMatrixXf rows;
      std::vector<uint8_t> present;
      gatherRows(store, seenSample, rows, present);
      MaskedLpcaOptions m;
      m.clusters = options.method == CompletionMethod::MaskedPca ? 1 : k;
      m.components = c;
      m.iterations = options.maskedIterations;
      m.localRounds = options.localRounds;
      m.ridge = options.ridge;
      m.seed = options.lpca.seed;
      ProgressBar bar("fit", size_t(m.iterations + (m.clusters > 1 ? m.localRounds : 0)), options.quiet);
      m.progress = &bar;
      MaskedLpcaResult fit = fitMaskedLpca(rows, present, store.views, store.lights, m);
      bar.finish();
      completer.model.emplace(fit.model);
      completer.global.emplace(fit.global);
      report.lpcaRmse = fit.presentRmse;
      report.trainingTexels = seenSample.size();
    } else {
      std::vector<size_t> trainingTexels = sampleOf(completeList, cap);
      RowMatrixXf training;
      std::vector<uint8_t> unused;
      gatherRows(store, trainingTexels, training, unused);
      const RowMatrixXf completeRows = training;
      RowMatrixXf seen;
      std::vector<uint8_t> seenPresent;
      if (options.refitIterations > 0) gatherRows(store, seenSample, seen, seenPresent);
      for (int round = 0; round <= options.refitIterations; ++round) {
        LpcaResult fit = fitLpca(training, options.lpca);
        if (round == 0) report.lpcaRmse = fit.rmse;
        if (options.ridgeFromData) completer.dataWeights = dataRidgeWeights(fit, training);
        completer.model.emplace(fit.model);
        if (round == options.refitIterations) break;
        // The next round trains on the complete texels plus the sample's incomplete ones, completed.
        std::vector<Eigen::Index> incompleteRows;
        for (size_t i = 0; i < seenSample.size(); ++i)
          if (kind[seenSample[i]] == 1) incompleteRows.push_back(Eigen::Index(i));
        RowMatrixXf completed(Eigen::Index(incompleteRows.size()), Eigen::Index(d));
#pragma omp parallel for schedule(dynamic, 4)
        for (long i = 0; i < long(incompleteRows.size()); ++i) {
          const Eigen::Index r = incompleteRows[size_t(i)];
          completed.row(i) = seen.row(r);
          std::vector<uint8_t> present(seenPresent.begin() + long(size_t(r) * e), seenPresent.begin() + long(size_t(r + 1) * e));
          completer.complete(completed.row(i).data(), present);
        }
        training.resize(completeRows.rows() + completed.rows(), Eigen::Index(d));
        training.topRows(completeRows.rows()) = completeRows;
        training.bottomRows(completed.rows()) = completed;
      }
      report.trainingTexels = trainingTexels.size();
    }
  } else if (options.method == CompletionMethod::Nearest) {
    completer.lightOrder = neighbourOrder(store.lights);
    completer.viewOrder = neighbourOrder(store.views);
  }
  report.fitSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - fitStart).count();

  // The fill of unseen texels: the mean of the seen sample after completion.
  Eigen::RowVectorXf unseenFill = Eigen::RowVectorXf::Zero(Eigen::Index(d));
  if (!report.unseenTexels.empty() && options.unseen == UnseenFill::Mean && !seenSample.empty() && needsSample) {
    RowMatrixXf rows;
    std::vector<uint8_t> present;
    gatherRows(store, seenSample, rows, present);
#pragma omp parallel for schedule(dynamic, 4)
    for (long i = 0; i < long(seenSample.size()); ++i) {
      if (kind[seenSample[size_t(i)]] != 1) continue;
      std::vector<uint8_t> p(present.begin() + long(size_t(i) * e), present.begin() + long(size_t(i + 1) * e));
      completer.complete(rows.row(i).data(), p);
    }
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(Eigen::Index(d));
    for (Eigen::Index i = 0; i < rows.rows(); ++i) sum += rows.row(i).transpose().cast<double>();
    unseenFill = (sum / double(rows.rows())).transpose().cast<float>();
  }

  // Pass 2: every texel, a chunk at a time.
  const size_t chunk = std::max<size_t>(1, (size_t(64) << 20) / (d * sizeof(float) + e + 1));
  ProgressBar bar("complete", (n + chunk - 1) / chunk, options.quiet);
  for (size_t first = 0; first < n; first += chunk) {
    const size_t count = std::min(chunk, n - first);
    Btf part = store.read(first, count);
    RowMatrixXf rows = texelMatrix(part);
    std::vector<uint8_t> tooFew(count, 0);
#pragma omp parallel for schedule(dynamic, 4)
    for (long i = 0; i < long(count); ++i) {
      const size_t t = first + size_t(i);
      if (kind[t] == 0) continue;
      if (kind[t] == 2) {
        rows.row(i) = unseenFill;
        continue;
      }
      std::vector<uint8_t> present(e);
      for (size_t x = 0; x < e; ++x) present[x] = part.missing[size_t(i) * e + x] ? 0 : 1;
      tooFew[size_t(i)] = completer.complete(rows.row(i).data(), present);
    }
    for (size_t i = 0; i < count; ++i)
      if (tooFew[i]) report.tooFewTexels.push_back(first + i);
    setTexels(part, rows);
    part.completed = true;
    store.write(first, part);
    bar.advance();
  }
  bar.finish();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace

CompletionReport completeBtf(Btf& btf, const CompletionOptions& options) {
  TexelStore store;
  store.texels = btf.texelCount();
  store.lights = btf.lights;
  store.views = btf.views;
  const size_t e = btf.entriesPerTexel(), d = btf.dimension();
  store.read = [&](size_t first, size_t count) {
    Btf part = makeBtf(int(count), 1, btf.lights, btf.views);
    std::copy(btf.values.begin() + long(first * d), btf.values.begin() + long((first + count) * d), part.values.begin());
    if (!btf.missing.empty())
      part.missing.assign(btf.missing.begin() + long(first * e), btf.missing.begin() + long((first + count) * e));
    return part;
  };
  store.readMissing = [&](size_t first, size_t count, uint8_t* mask) {
    if (btf.missing.empty())
      std::fill(mask, mask + count * e, uint8_t(0));
    else
      std::copy(btf.missing.begin() + long(first * e), btf.missing.begin() + long((first + count) * e), mask);
  };
  store.write = [&](size_t first, const Btf& part) {
    std::copy(part.values.begin(), part.values.end(), btf.values.begin() + long(first * d));
  };
  CompletionReport report = completeStore(store, options);
  btf.completed = true;  // every missing entry is filled (the mask stays as provenance)
  return report;
}

CompletionReport completeBtfFile(const std::filesystem::path& input, const std::filesystem::path& output,
                                 const CompletionOptions& options) {
  BtfReader reader(input);
  TexelStore store;
  store.texels = size_t(reader.width()) * size_t(reader.height());
  store.lights = reader.lights();
  store.views = reader.views();
  const size_t e = store.lights.size() * store.views.size();
  store.read = [&](size_t first, size_t count) {
    Btf part = reader.readTexels(first, count);
    if (part.missing.empty()) part.missing.assign(count * e, 0);
    return part;
  };
  store.readMissing = [&](size_t first, size_t count, uint8_t* mask) { reader.archive().readRows("missing", first, count, mask); };
  BtfStreamWriter writer(output, reader.width(), reader.height(), store.lights, store.views, /*completed=*/true);
  store.write = [&](size_t, const Btf& part) { writer.write(part.texelCount(), part.values.data(), part.missing.data()); };
  CompletionReport report = completeStore(store, options);
  writer.commit();
  return report;
}

}  // namespace dome::btf
