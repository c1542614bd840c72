#include "dome/btf/linalg.h"

#include "dome/datasets/random.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace dome::btf {

EigenSerialScope::EigenSerialScope() : previous_(Eigen::nbThreads()) { Eigen::setNbThreads(1); }
EigenSerialScope::~EigenSerialScope() { Eigen::setNbThreads(previous_); }

namespace {
constexpr Eigen::Index kRowBlock = 256;
constexpr Eigen::Index kColBlock = 512;
}  // namespace

Eigen::MatrixXf multiplyRows(const RowMatrixXf& a, const Eigen::MatrixXf& b) {
  EigenSerialScope serial;
  Eigen::MatrixXf out(a.rows(), b.cols());
  Eigen::Index blocks = (a.rows() + kRowBlock - 1) / kRowBlock;
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index k = 0; k < blocks; ++k) {
    Eigen::Index r0 = k * kRowBlock, n = std::min(kRowBlock, a.rows() - r0);
    out.middleRows(r0, n).noalias() = a.middleRows(r0, n) * b;
  }
  return out;
}

Eigen::MatrixXf multiplyTransposed(const RowMatrixXf& a, const Eigen::MatrixXf& b) {
  EigenSerialScope serial;
  Eigen::MatrixXf out(a.cols(), b.cols());
  Eigen::Index blocks = (a.cols() + kColBlock - 1) / kColBlock;
#pragma omp parallel for schedule(dynamic, 1)
  for (Eigen::Index k = 0; k < blocks; ++k) {
    Eigen::Index c0 = k * kColBlock, n = std::min(kColBlock, a.cols() - c0);
    out.middleRows(c0, n).noalias() = a.middleCols(c0, n).transpose() * b;
  }
  return out;
}

Eigen::VectorXf columnMeans(const RowMatrixXf& x) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(x.cols());
  Eigen::Index blocks = (x.cols() + kColBlock - 1) / kColBlock;
#pragma omp parallel for schedule(static)
  for (Eigen::Index k = 0; k < blocks; ++k) {
    Eigen::Index c0 = k * kColBlock, n = std::min(kColBlock, x.cols() - c0);
    for (Eigen::Index r = 0; r < x.rows(); ++r) sum.segment(c0, n) += x.row(r).segment(c0, n).transpose().cast<double>();
  }
  return (sum / double(std::max<Eigen::Index>(1, x.rows()))).cast<float>();
}

// Orthonormal columns spanning M's (thin Householder QR).
static Eigen::MatrixXf orthonormalise(const Eigen::MatrixXf& m) {
  Eigen::HouseholderQR<Eigen::MatrixXf> qr(m);
  return qr.householderQ() * Eigen::MatrixXf::Identity(m.rows(), m.cols());
}

TruncatedSvd randomizedSvd(const RowMatrixXf& x, int rank, int oversample, int powerIterations, uint64_t seed,
                           const Eigen::VectorXf& mean) {
  EigenSerialScope serial;
  Eigen::Index d = x.cols(), n = x.rows();
  Eigen::Index l = std::min<Eigen::Index>(std::min(d, n), rank + oversample);
  rank = int(std::min<Eigen::Index>(rank, l));
  // Gaussian test matrix, one stream per row so it does not depend on threads.
  Eigen::MatrixXf omega(d, l);
  for (Eigen::Index i = 0; i < d; ++i) {
    Rng rng(hashSeed(seed, 0x6f6d656761ULL, uint64_t(i)));
    for (Eigen::Index j = 0; j < l; ++j) {
      double u1 = std::max(1e-300, rng.uniformDouble()), u2 = rng.uniformDouble();
      omega(i, j) = float(std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2));
    }
  }
  bool centred = mean.size() == d;
  // Products with the centred matrix without forming it: (X - 1 m^T) B = XB - 1 (m^T B).
  auto times = [&](const Eigen::MatrixXf& b) {
    Eigen::MatrixXf y = multiplyRows(x, b);
    if (centred) y.rowwise() -= (mean.transpose() * b);
    return y;
  };
  auto transposedTimes = [&](const Eigen::MatrixXf& b) {
    Eigen::MatrixXf z = multiplyTransposed(x, b);
    if (centred) z -= mean * b.colwise().sum();
    return z;
  };
  Eigen::MatrixXf q = orthonormalise(times(omega));
  for (int it = 0; it < powerIterations; ++it) {
    Eigen::MatrixXf z = orthonormalise(transposedTimes(q));
    q = orthonormalise(times(z));
  }
  // B^T = X^T Q (D x l); SVD of B via its l x l Gram matrix.
  Eigen::MatrixXf bt = transposedTimes(q);
  Eigen::MatrixXd gram = (bt.transpose() * bt).cast<double>();
  Eigen::VectorXd values;
  Eigen::MatrixXd u = topEigenvectors(gram, rank, &values);
  TruncatedSvd out;
  out.singular.resize(rank);
  out.basis.resize(d, rank);
  for (int k = 0; k < rank; ++k) {
    double s = std::sqrt(std::max(0.0, values[k]));
    out.singular[k] = float(s);
    Eigen::VectorXf v = bt * u.col(k).cast<float>();
    float norm = v.norm();
    out.basis.col(k) = norm > 0 ? Eigen::VectorXf(v / norm) : Eigen::VectorXf::Zero(d);
  }
  // Re-orthonormalise against round-off (columns of B^T U / s are orthogonal in exact arithmetic).
  out.basis = orthonormalise(out.basis);
  for (int k = 0; k < rank; ++k)
    if (out.basis.col(k).dot(bt * u.col(k).cast<float>()) < 0) out.basis.col(k) *= -1;
  out.coords = times(out.basis);
  return out;
}

Eigen::MatrixXd topEigenvectors(const Eigen::MatrixXd& symmetric, int count, Eigen::VectorXd* eigenvalues) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(symmetric);
  Eigen::Index n = symmetric.rows();
  count = int(std::min<Eigen::Index>(count, n));
  Eigen::MatrixXd out(n, count);
  if (eigenvalues) eigenvalues->resize(count);
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd v = solver.eigenvectors().col(n - 1 - k);
    Eigen::Index i;
    v.cwiseAbs().maxCoeff(&i);
    if (v[i] < 0) v = -v;
    out.col(k) = v;
    if (eigenvalues) (*eigenvalues)[k] = solver.eigenvalues()[n - 1 - k];
  }
  return out;
}

}  // namespace dome::btf
