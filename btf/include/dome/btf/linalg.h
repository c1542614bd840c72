// Dense linear algebra for the codecs, deterministic for a given seed
// whatever the thread count: products are split into fixed-size blocks, each
// block computed by a serial Eigen (blocked, vectorised) product, the blocks
// spread over OpenMP threads; nothing is reduced across threads.
#pragma once
#include "dome/btf/btf.h"

#include <Eigen/Core>

#include <cstdint>

namespace dome::btf {

// Keeps Eigen's own threading off while alive (its parallel GEMM may pick
// blockings by thread count, which would change the last bits).
class EigenSerialScope {
 public:
  EigenSerialScope();
  ~EigenSerialScope();

 private:
  int previous_;
};

// A (N x D, row-major) * B (D x k)  ->  N x k.
Eigen::MatrixXf multiplyRows(const RowMatrixXf& a, const Eigen::MatrixXf& b);
// A^T (D x N) * B (N x k)  ->  D x k.
Eigen::MatrixXf multiplyTransposed(const RowMatrixXf& a, const Eigen::MatrixXf& b);

// Truncated SVD of the rows of X (N x D) by a randomised range finder
// (Halko, Martinsson & Tropp 2011): X ~= coords * basis^T with basis D x r
// orthonormal (right singular vectors), coords = X * basis = U S (N x r).
struct TruncatedSvd {
  Eigen::MatrixXf basis;       // D x r
  Eigen::MatrixXf coords;      // N x r
  Eigen::VectorXf singular;    // r, descending
};
// Passes over X: 2 + 2 * powerIterations. `center` subtracts `mean` (D)
// from every row first (mean may be empty: no centring).
TruncatedSvd randomizedSvd(const RowMatrixXf& x, int rank, int oversample, int powerIterations, uint64_t seed,
                           const Eigen::VectorXf& mean = Eigen::VectorXf());

// The top `count` eigenvectors (columns, eigenvalue descending) of a
// symmetric matrix, each signed so its largest-magnitude entry is positive.
Eigen::MatrixXd topEigenvectors(const Eigen::MatrixXd& symmetric, int count, Eigen::VectorXd* eigenvalues = nullptr);

// Column means of X (D), deterministic.
Eigen::VectorXf columnMeans(const RowMatrixXf& x);

}  // namespace dome::btf
