#include "dome/btf/lpca.h"

#include "dome/btf/linalg.h"
#include "dome/datasets/error.h"
#include "dome/datasets/progress.h"
#include "dome/datasets/random.h"
#include "seconds_since.h"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace dome::btf {

namespace {

using Clock = std::chrono::steady_clock;
constexpr Eigen::Index kBlock = 256;

// Per-cluster mean and top-C principal directions of the member rows of
// `data` (rows x dim); rank-deficient clusters get zero columns at the end.
void fitCluster(const RowMatrixXf& data, const std::vector<int>& members, int components, Eigen::VectorXf& mean,
                Eigen::MatrixXf& basis) {
  Eigen::Index dim = data.cols(), n = Eigen::Index(members.size());
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(dim);
  for (int i : members) sum += data.row(i).transpose().cast<double>();
  mean = (sum / double(std::max<Eigen::Index>(1, n))).cast<float>();
  basis = Eigen::MatrixXf::Zero(dim, components);
  if (n < 2) return;
  RowMatrixXf centred(n, dim);
  for (Eigen::Index k = 0; k < n; ++k) centred.row(k) = data.row(members[size_t(k)]) - mean.transpose();
  if (n >= dim) {  // covariance (dim x dim)
    Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(dim, dim);
    for (Eigen::Index r0 = 0; r0 < n; r0 += kBlock) {
      Eigen::Index m = std::min(kBlock, n - r0);
      Eigen::MatrixXf block = centred.middleRows(r0, m);
      cov += (block.transpose() * block).cast<double>();
    }
    Eigen::VectorXd values;
    Eigen::MatrixXd v = topEigenvectors(cov, components, &values);
    for (Eigen::Index k = 0; k < v.cols(); ++k)
      if (values[k] > 1e-12 * std::max(1.0, values[0])) basis.col(k) = v.col(k).cast<float>();
  } else {  // Gram matrix (n x n): the snapshot method
    Eigen::MatrixXf gram = centred * centred.transpose();
    Eigen::VectorXd values;
    Eigen::MatrixXd v = topEigenvectors(gram.cast<double>(), components, &values);
    for (Eigen::Index k = 0; k < v.cols(); ++k) {
      if (!(values[k] > 1e-12 * std::max(1.0, values[0]))) continue;
      Eigen::VectorXf b = centred.transpose() * v.col(k).cast<float>();
      float norm = b.norm();
      if (norm > 0) basis.col(k) = b / norm;
    }
    // Orthonormalise against round-off, keep zero columns zero.
    for (Eigen::Index k = 0; k < basis.cols(); ++k) {
      if (basis.col(k).squaredNorm() == 0) continue;
      for (Eigen::Index j = 0; j < k; ++j) basis.col(k) -= basis.col(j).dot(basis.col(k)) * basis.col(j);
      float norm = basis.col(k).norm();
      basis.col(k) = norm > 1e-6f ? Eigen::VectorXf(basis.col(k) / norm) : Eigen::VectorXf::Zero(dim);
    }
  }
}

// Squared error of every row under every cluster (N x K), in double.
Eigen::MatrixXd clusterErrors(const RowMatrixXf& data, const LpcaModel& model) {
  Eigen::Index n = data.rows();
  int k = model.clusters();
  Eigen::MatrixXd errors(n, k);
  Eigen::Index blocks = (n + kBlock - 1) / kBlock;
  EigenSerialScope serial;
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index b = 0; b < blocks; ++b) {
    Eigen::Index r0 = b * kBlock, m = std::min(kBlock, n - r0);
    for (int c = 0; c < k; ++c) {
      RowMatrixXf d = data.middleRows(r0, m).rowwise() - model.means.row(c);
      Eigen::MatrixXf p = d * model.bases[size_t(c)];
      for (Eigen::Index i = 0; i < m; ++i)
        errors(r0 + i, c) = std::max(0.0, d.row(i).cast<double>().squaredNorm() - p.row(i).cast<double>().squaredNorm());
    }
  }
  return errors;
}

struct Iteration {
  LpcaModel model;
  std::vector<int32_t> assignment;
  std::vector<double> rowError;
  std::vector<double> rmse;
  int iterations = 0;
};

// The Kambhatla-Leen loop on `data`; `offset[i]` is added to each row's
// error (the out-of-span residual of the reduced problem), `scale` turns the
// total into the full-space mean square.
Iteration iterate(const RowMatrixXf& data, std::vector<int32_t> assignment, const std::vector<double>& offset,
                  double entries, const LpcaOptions& options) {
  Iteration it;
  int k = options.clusters;
  Eigen::Index n = data.rows();
  it.model.means.resize(k, data.cols());
  it.model.bases.resize(size_t(k));
  it.assignment = std::move(assignment);
  it.rowError.assign(size_t(n), 0.0);
  double previous = -1;
  for (int iter = 0; iter < options.maxIterations; ++iter) {
    std::vector<std::vector<int>> members(static_cast<size_t>(k));
    for (Eigen::Index i = 0; i < n; ++i) members[size_t(it.assignment[size_t(i)])].push_back(int(i));
    // An empty cluster restarts at the worst-reconstructed row (deterministic).
    for (int c = 0; c < k; ++c) {
      if (!members[size_t(c)].empty()) continue;
      Eigen::Index worst = 0;
      double worstError = -1;
      for (Eigen::Index i = 0; i < n; ++i) {
        int own = it.assignment[size_t(i)];
        if (members[size_t(own)].size() > 1 && it.rowError[size_t(i)] > worstError) worstError = it.rowError[size_t(i)], worst = i;
      }
      int own = it.assignment[size_t(worst)];
      members[size_t(own)].erase(std::find(members[size_t(own)].begin(), members[size_t(own)].end(), int(worst)));
      members[size_t(c)].push_back(int(worst));
      it.assignment[size_t(worst)] = c;
      it.rowError[size_t(worst)] = 0;
    }
    {
      EigenSerialScope serial;
#pragma omp parallel for schedule(dynamic, 1)
      for (int c = 0; c < k; ++c) {
        Eigen::VectorXf mean;
        fitCluster(data, members[size_t(c)], options.components, mean, it.model.bases[size_t(c)]);
        it.model.means.row(c) = mean.transpose();
      }
    }
    Eigen::MatrixXd errors = clusterErrors(data, it.model);
    double total = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best;
      errors.row(i).minCoeff(&best);
      // Keep the current cluster on ties so the error cannot rise by a flip.
      if (errors(i, it.assignment[size_t(i)]) <= errors(i, best)) best = it.assignment[size_t(i)];
      it.assignment[size_t(i)] = int32_t(best);
      it.rowError[size_t(i)] = errors(i, best) + (offset.empty() ? 0.0 : offset[size_t(i)]);
      total += it.rowError[size_t(i)];
    }
    double rmse = std::sqrt(total / entries);
    it.rmse.push_back(rmse);
    it.iterations = iter + 1;
    if (options.onIteration) options.onIteration(iter, rmse);
    advance(options.progress);
    if (previous > 0 && (previous - total) / previous < options.tolerance) break;
    if (total == 0) break;
    previous = total;
  }
  return it;
}

std::vector<int32_t> nearestSeed(const RowMatrixXf& x, const std::vector<int>& seeds) {
  std::vector<int32_t> assignment(size_t(x.rows()));
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    double best = INFINITY;
    for (size_t s = 0; s < seeds.size(); ++s) {
      double d = (x.row(i) - x.row(seeds[s])).cast<double>().squaredNorm();
      if (d < best) best = d, assignment[size_t(i)] = int32_t(s);
    }
  }
  return assignment;
}

void checkOptions(const RowMatrixXf& x, const LpcaOptions& options) {
  if (options.clusters < 1 || options.components < 0) throw InputError("LPCA needs K >= 1 and C >= 0");
  if (x.rows() < options.clusters) throw InputError("LPCA: fewer vectors (" + std::to_string(x.rows()) + ") than clusters (" + std::to_string(options.clusters) + ")");
  if (options.components >= x.cols()) throw InputError("LPCA: C must be smaller than the dimension");
}

}  // namespace

std::vector<int> kmeansPlusPlusSeeds(const RowMatrixXf& x, int clusters, uint64_t seed) {
  Rng rng(hashSeed(seed, 0x6b6d2b2bULL));
  Eigen::Index n = x.rows();
  std::vector<double> nearest(size_t(n), INFINITY);
  std::vector<int> seeds{int(rng.uniformInt(uint32_t(n)))};
  while (int(seeds.size()) < clusters) {
    int last = seeds.back();
#pragma omp parallel for schedule(static)
    for (Eigen::Index i = 0; i < n; ++i)
      nearest[size_t(i)] = std::min(nearest[size_t(i)], (x.row(i) - x.row(last)).cast<double>().squaredNorm());
    double total = 0;
    for (double d : nearest) total += d;
    int pick = -1;
    if (total > 0) {
      double target = rng.uniformDouble() * total, run = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        run += nearest[size_t(i)];
        if (run > target && nearest[size_t(i)] > 0) {
          pick = int(i);
          break;
        }
      }
    }
    if (pick < 0) {  // all rows coincide with seeds: take any row not yet chosen
      for (Eigen::Index i = 0; i < n && pick < 0; ++i)
        if (std::find(seeds.begin(), seeds.end(), int(i)) == seeds.end()) pick = int(i);
    }
    seeds.push_back(pick);
  }
  return seeds;
}

// Each vector's coefficients in its cluster's basis: (x_i - mean_c) B_c.
static Eigen::MatrixXf projectOntoClusters(const LpcaModel& model, const RowMatrixXf& x,
                                           const std::vector<int32_t>& assignment) {
  Eigen::MatrixXf coefficients(x.rows(), model.components());
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    int c = assignment[size_t(i)];
    coefficients.row(i) = (x.row(i) - model.means.row(c)) * model.bases[size_t(c)];
  }
  return coefficients;
}

// The first assignment: k-means++ seeds, each vector to its nearest seed.
static std::vector<int32_t> seededAssignment(const RowMatrixXf& x, const LpcaOptions& options) {
  return nearestSeed(x, kmeansPlusPlusSeeds(x, options.clusters, options.seed));
}

std::vector<double> encodeWithModel(const LpcaModel& model, const RowMatrixXf& x, std::vector<int32_t>& assignment,
                                    Eigen::MatrixXf& coefficients) {
  Eigen::MatrixXd errors = clusterErrors(x, model);
  Eigen::Index n = x.rows();
  assignment.resize(size_t(n));
  std::vector<double> rowError(static_cast<size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index best;
    rowError[size_t(i)] = errors.row(i).minCoeff(&best);
    assignment[size_t(i)] = int32_t(best);
  }
  EigenSerialScope serial;
  coefficients = projectOntoClusters(model, x, assignment);
  return rowError;
}

RowMatrixXf decodeLpca(const LpcaModel& model, const std::vector<int32_t>& assignment, const Eigen::MatrixXf& coefficients) {
  RowMatrixXf out(Eigen::Index(assignment.size()), model.dimension());
  EigenSerialScope serial;
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    int c = assignment[size_t(i)];
    out.row(i) = model.means.row(c) + coefficients.row(i) * model.bases[size_t(c)].transpose();
  }
  return out;
}

static double exactRmse(const RowMatrixXf& x, const LpcaResult& r) {
  double total = 0;
#pragma omp parallel for schedule(static) reduction(+ : total)
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    int c = r.assignment[size_t(i)];
    Eigen::RowVectorXf y = r.model.means.row(c) + r.coefficients.row(i) * r.model.bases[size_t(c)].transpose();
    total += (x.row(i) - y).cast<double>().squaredNorm();
  }
  return std::sqrt(total / (double(x.rows()) * double(x.cols())));
}

LpcaResult fitLpca(const RowMatrixXf& x, const LpcaOptions& options) {
  checkOptions(x, options);
  EigenSerialScope serial;
  Clock::time_point start = Clock::now();
  LpcaResult result;
  std::vector<int32_t> initial = seededAssignment(x, options);
  result.seedSeconds = secondsSince(start);

  Clock::time_point t = Clock::now();
  int rank = options.reducedRank > 0 ? options.reducedRank : options.clusters * (options.components + 1) + 32;
  rank = int(std::min<Eigen::Index>({Eigen::Index(rank), x.rows(), x.cols()}));
  TruncatedSvd svd = randomizedSvd(x, rank, options.oversample, options.powerIterations, options.seed);
  RowMatrixXf reduced = svd.coords;
  std::vector<double> residual(size_t(x.rows()));
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    residual[size_t(i)] = std::max(0.0, x.row(i).cast<double>().squaredNorm() - reduced.row(i).cast<double>().squaredNorm());
  result.reductionSeconds = secondsSince(t);
  result.reducedRank = rank;

  t = Clock::now();
  double entries = double(x.rows()) * double(x.cols());
  Iteration it = iterate(reduced, std::move(initial), residual, entries, options);
  result.iterationSeconds = secondsSince(t);

  // Lift the models to the full space; refit the means on the full vectors.
  result.assignment = it.assignment;
  result.rmsePerIteration = it.rmse;
  result.iterations = it.iterations;
  int k = options.clusters;
  result.model.means = (it.model.means * svd.basis.transpose());
  result.model.bases.resize(size_t(k));
  for (int c = 0; c < k; ++c) result.model.bases[size_t(c)] = multiplyRows(RowMatrixXf(svd.basis), it.model.bases[size_t(c)]);
  {
    std::vector<Eigen::VectorXd> sums(size_t(k), Eigen::VectorXd::Zero(x.cols()));
    std::vector<int> counts(size_t(k), 0);
    Eigen::Index blocks = (x.cols() + 511) / 512;
#pragma omp parallel for schedule(static)
    for (Eigen::Index b = 0; b < blocks; ++b) {
      Eigen::Index c0 = b * 512, m = std::min<Eigen::Index>(512, x.cols() - c0);
      for (Eigen::Index i = 0; i < x.rows(); ++i)
        sums[size_t(result.assignment[size_t(i)])].segment(c0, m) += x.row(i).segment(c0, m).transpose().cast<double>();
    }
    for (int32_t a : result.assignment) counts[size_t(a)]++;
    for (int c = 0; c < k; ++c)
      if (counts[size_t(c)] > 0) result.model.means.row(c) = (sums[size_t(c)] / double(counts[size_t(c)])).cast<float>().transpose();
  }
  result.coefficients = projectOntoClusters(result.model, x, result.assignment);
  result.rmse = exactRmse(x, result);
  result.totalSeconds = secondsSince(start);
  return result;
}

LpcaResult fitLpcaPlain(const RowMatrixXf& x, const LpcaOptions& options) {
  checkOptions(x, options);
  EigenSerialScope serial;
  Clock::time_point start = Clock::now();
  LpcaResult result;
  std::vector<int32_t> initial = seededAssignment(x, options);
  result.seedSeconds = secondsSince(start);
  Clock::time_point t = Clock::now();
  Iteration it = iterate(x, std::move(initial), {}, double(x.rows()) * double(x.cols()), options);
  result.iterationSeconds = secondsSince(t);
  result.model = std::move(it.model);
  result.assignment = std::move(it.assignment);
  result.rmsePerIteration = it.rmse;
  result.iterations = it.iterations;
  result.coefficients = projectOntoClusters(result.model, x, result.assignment);
  result.rmse = exactRmse(x, result);
  result.totalSeconds = secondsSince(start);
  return result;
}

}  // namespace dome::btf
