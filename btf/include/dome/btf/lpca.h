// Local PCA (Kambhatla & Leen 1997, as Mueller, Meseth & Klein 2003 apply
// it to BTFs): each texel's ABRDF vector is assigned to one of K clusters,
// each cluster a mean plus C principal components; assignment by least
// reconstruction error and refitting alternate until the relative decrease
// of the total squared error falls under a tolerance.
//
// fitLpca (fast): k-means++ seeding on the full vectors; then a global
// randomised-SVD pre-reduction to r dimensions (r >= K (C + 1), so every
// cluster model fits in the reduced space), and the iteration on the reduced
// coordinates: since the models lie in the reduced span, each texel's error
// is its constant out-of-span residual plus its reduced-space error, so the
// assignments are those of the full problem restricted to the span. Finally
// the cluster means are refitted on the full vectors (for fixed bases the
// mean is the optimal offset) and the final error is measured exactly.
// fitLpcaPlain: the same iteration on the full vectors (per cluster PCA by
// its Gram matrix), the baseline of the benchmark.
#pragma once
#include "dome/btf/btf.h"

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <vector>

namespace dome {
class ProgressBar;
}

namespace dome::btf {

struct LpcaOptions {
  int clusters = 16;
  int components = 8;
  int maxIterations = 40;
  double tolerance = 1e-4;  // stop when (E_prev - E) / E_prev < tolerance
  int reducedRank = 0;      // 0: K (C + 1) + 32, capped by N and D
  int oversample = 16;
  int powerIterations = 0;  // the spectrum of ABRDF data decays fast; 1-2 for flatter data
  uint64_t seed = 1;
  ProgressBar* progress = nullptr;                            // advanced once per iteration
  std::function<void(int iteration, double rmse)> onIteration;  // called after each iteration
};

struct LpcaModel {
  Eigen::MatrixXf means;               // K x D
  std::vector<Eigen::MatrixXf> bases;  // K of D x C, orthonormal columns
  int clusters() const { return int(means.rows()); }
  int components() const { return bases.empty() ? 0 : int(bases[0].cols()); }
  Eigen::Index dimension() const { return means.cols(); }
};

struct LpcaResult {
  LpcaModel model;
  std::vector<int32_t> assignment;     // N
  Eigen::MatrixXf coefficients;        // N x C
  std::vector<double> rmsePerIteration;  // after each reassignment (full-space RMSE)
  double rmse = 0;                     // final, measured exactly on the decoded vectors
  int iterations = 0;
  double seedSeconds = 0, reductionSeconds = 0, iterationSeconds = 0, totalSeconds = 0;
  int reducedRank = 0;                 // 0 for the plain loop
};

LpcaResult fitLpca(const RowMatrixXf& x, const LpcaOptions& options);
LpcaResult fitLpcaPlain(const RowMatrixXf& x, const LpcaOptions& options);

// k-means++ seeds (indices of rows), deterministic for the seed.
std::vector<int> kmeansPlusPlusSeeds(const RowMatrixXf& x, int clusters, uint64_t seed);

// Assign rows to the model's clusters by least error and project them.
// Returns each row's squared error.
std::vector<double> encodeWithModel(const LpcaModel& model, const RowMatrixXf& x, std::vector<int32_t>& assignment,
                                    Eigen::MatrixXf& coefficients);
RowMatrixXf decodeLpca(const LpcaModel& model, const std::vector<int32_t>& assignment, const Eigen::MatrixXf& coefficients);

}  // namespace dome::btf
