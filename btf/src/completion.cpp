#include "dome/btf/completion.h"

#include "dome/btf/linalg.h"
#include "dome/datasets/error.h"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace dome::btf {

CompletionMethod completionMethodFromName(const std::string& name) {
  if (name == "lpca") return CompletionMethod::Lpca;
  if (name == "zero") return CompletionMethod::Zero;
  if (name == "mean") return CompletionMethod::Mean;
  if (name == "nearest") return CompletionMethod::Nearest;
  throw InputError("unknown completion method '" + name + "' (lpca, zero, mean, nearest)");
}

const char* completionMethodName(CompletionMethod method) {
  switch (method) {
    case CompletionMethod::Lpca: return "lpca";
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

int completeVector(const LpcaModel& model, const std::vector<uint8_t>& present, double ridge, float* vector) {
  double lambda = ridge * double(std::count(present.begin(), present.end(), uint8_t(1))) / double(present.size());
  return completeVector(model, present, Eigen::MatrixXd::Constant(model.clusters(), model.components(), lambda), vector);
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

int completeVector(const LpcaModel& model, const std::vector<uint8_t>& present, const Eigen::MatrixXd& ridgeWeights,
                   float* vector) {
  size_t entries = present.size();
  std::vector<Eigen::Index> rows;
  for (size_t e = 0; e < entries; ++e)
    if (present[e])
      for (int c = 0; c < 3; ++c) rows.push_back(Eigen::Index(3 * e + size_t(c)));
  int components = model.components();
  Eigen::Index p = Eigen::Index(rows.size());
  int best = 0;
  double bestResidual = INFINITY;
  Eigen::VectorXd bestCoeffs;
  for (int k = 0; k < model.clusters(); ++k) {
    Eigen::MatrixXd a(p, components);
    Eigen::VectorXd b(p);
    for (Eigen::Index i = 0; i < p; ++i) {
      a.row(i) = model.bases[size_t(k)].row(rows[size_t(i)]).cast<double>();
      b[i] = double(vector[rows[size_t(i)]]) - double(model.means(k, rows[size_t(i)]));
    }
    Eigen::MatrixXd normal = a.transpose() * a;
    normal.diagonal() += ridgeWeights.row(k).transpose();
    Eigen::VectorXd coeffs = normal.ldlt().solve(a.transpose() * b);
    double residual = (a * coeffs - b).squaredNorm();
    if (residual < bestResidual) bestResidual = residual, best = k, bestCoeffs = coeffs;
  }
  Eigen::VectorXf full = model.means.row(best).transpose() + model.bases[size_t(best)] * bestCoeffs.cast<float>();
  for (size_t e = 0; e < entries; ++e)
    if (!present[e])
      for (int c = 0; c < 3; ++c) vector[3 * e + size_t(c)] = full[Eigen::Index(3 * e + size_t(c))];
  return best;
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

CompletionReport completeBtf(Btf& btf, const CompletionOptions& options) {
  auto start = std::chrono::steady_clock::now();
  CompletionReport report;
  std::vector<uint8_t> complete = completeTexels(btf);
  std::vector<size_t> incomplete;
  for (size_t t = 0; t < complete.size(); ++t) (complete[t] ? report.completeTexels : (incomplete.push_back(t), report.incompleteTexels))++;
  report.filledEntries = btf.missingCount();
  btf.completed = true;  // every missing entry is filled below (the mask stays as provenance)
  if (incomplete.empty()) return report;
  size_t entries = btf.entriesPerTexel(), d = btf.dimension();
  int minPresent = options.minPresent > 0 ? options.minPresent : options.lpca.components + 1;
  auto presentOf = [&](size_t t) {
    std::vector<uint8_t> present(entries);
    for (size_t e = 0; e < entries; ++e) present[e] = btf.missing[t * entries + e] ? 0 : 1;
    return present;
  };
  RowMatrixXf vectors(Eigen::Index(incomplete.size()), Eigen::Index(d));
  for (size_t i = 0; i < incomplete.size(); ++i) vectors.row(Eigen::Index(i)) = texelMatrix(btf, incomplete[i], 1).row(0);
  std::vector<uint8_t> tooFew(incomplete.size(), 0), unseen(incomplete.size(), 0);
  for (size_t i = 0; i < incomplete.size(); ++i) {
    std::vector<uint8_t> present = presentOf(incomplete[i]);
    size_t count = size_t(std::count(present.begin(), present.end(), uint8_t(1)));
    if (count == 0) {
      unseen[i] = 1;
      report.unseenTexels.push_back(incomplete[i]);
    } else if (options.method == CompletionMethod::Lpca && count < size_t(minPresent)) {
      tooFew[i] = 1;
      report.tooFewTexels.push_back(incomplete[i]);
    }
  }

  if (options.method == CompletionMethod::Lpca) {
    std::vector<size_t> full;
    for (size_t t = 0; t < complete.size(); ++t)
      if (complete[t]) full.push_back(t);
    if (int(full.size()) < options.lpca.clusters)
      throw InputError("LPCA completion needs at least " + std::to_string(options.lpca.clusters) + " complete texels, the BTF has " +
                       std::to_string(full.size()));
    RowMatrixXf training(Eigen::Index(full.size()), Eigen::Index(d));
    for (size_t i = 0; i < full.size(); ++i) training.row(Eigen::Index(i)) = texelMatrix(btf, full[i], 1).row(0);
    RowMatrixXf original = vectors;
    const RowMatrixXf completeRows = training;
    for (int round = 0; round <= options.refitIterations; ++round) {
      LpcaResult fit = fitLpca(training, options.lpca);
      if (round == 0) report.lpcaRmse = fit.rmse;
      const Eigen::MatrixXd dataWeights = options.ridgeFromData ? dataRidgeWeights(fit, training) : Eigen::MatrixXd();
      vectors = original;
#pragma omp parallel for schedule(dynamic, 4)
      for (long long i = 0; i < (long long)incomplete.size(); ++i) {
        if (unseen[size_t(i)]) continue;  // filled below
        std::vector<uint8_t> present = presentOf(incomplete[size_t(i)]);
        float* row = vectors.row(Eigen::Index(i)).data();
        if (tooFew[size_t(i)])
          fillMean(row, present);
        else
          options.ridgeFromData ? completeVector(fit.model, present, dataWeights, row)
                                : completeVector(fit.model, present, options.ridge, row);
      }
      if (round < options.refitIterations) {  // next round trains on complete plus completed seen vectors
        Eigen::Index seen = Eigen::Index(incomplete.size() - report.unseenTexels.size());
        training.resize(completeRows.rows() + seen, Eigen::Index(d));
        training.topRows(completeRows.rows()) = completeRows;
        Eigen::Index row = completeRows.rows();
        for (size_t i = 0; i < incomplete.size(); ++i)
          if (!unseen[i]) training.row(row++) = vectors.row(Eigen::Index(i));
      }
    }
  } else {
    auto lightOrder = neighbourOrder(btf.lights), viewOrder = neighbourOrder(btf.views);
#pragma omp parallel for schedule(dynamic, 4)
    for (long long i = 0; i < (long long)incomplete.size(); ++i) {
      if (unseen[size_t(i)]) continue;  // filled below
      std::vector<uint8_t> present = presentOf(incomplete[size_t(i)]);
      float* row = vectors.row(Eigen::Index(i)).data();
      if (options.method == CompletionMethod::Zero) {
        for (size_t e = 0; e < entries; ++e)
          if (!present[e])
            for (int c = 0; c < 3; ++c) row[3 * e + size_t(c)] = 0;
      } else if (options.method == CompletionMethod::Mean) {
        fillMean(row, present);
      } else {
        fillNearest(row, present, btf.lightCount(), lightOrder, viewOrder);
      }
    }
  }
  if (!report.unseenTexels.empty()) {
    // The mean over every seen texel, complete ones read from the BTF, completed ones from `vectors`.
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(Eigen::Index(d));
    size_t seen = 0;
    if (options.unseen == UnseenFill::Mean) {
      for (size_t t = 0; t < complete.size(); ++t)
        if (complete[t]) sum += texelMatrix(btf, t, 1).row(0).transpose().cast<double>(), ++seen;
      for (size_t i = 0; i < incomplete.size(); ++i)
        if (!unseen[i]) sum += vectors.row(Eigen::Index(i)).transpose().cast<double>(), ++seen;
    }
    Eigen::RowVectorXf fill = seen ? Eigen::RowVectorXf((sum / double(seen)).transpose().cast<float>())
                                   : Eigen::RowVectorXf::Zero(Eigen::Index(d));
    for (size_t i = 0; i < incomplete.size(); ++i)
      if (unseen[i]) vectors.row(Eigen::Index(i)) = fill;
  }
  for (size_t i = 0; i < incomplete.size(); ++i) setTexels(btf, RowMatrixXf(vectors.row(Eigen::Index(i))), incomplete[i]);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace dome::btf
