#include "dome/btf/masked_lpca.h"

#include "dome/btf/linalg.h"
#include "dome/datasets/error.h"
#include "dome/datasets/progress.h"
#include "seconds_since.h"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace dome::btf {
namespace {

using RowMatrixXfW = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

float directionAngle(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

// For every entry (view-major), the nearest entry with `usable` set, by
// (view angle)^2 + (light angle)^2; itself when usable; -1 when none is.
std::vector<int> nearestUsableEntry(const std::vector<uint8_t>& usable, const DirectionLayout& views,
                                    const DirectionLayout& lights) {
  const size_t nv = views.size(), nl = lights.size();
  std::vector<float> va(nv * nv), la(nl * nl);
  for (size_t i = 0; i < nv; ++i)
    for (size_t j = 0; j < nv; ++j) va[i * nv + j] = std::pow(directionAngle(views.directions[i], views.directions[j]), 2.f);
  for (size_t i = 0; i < nl; ++i)
    for (size_t j = 0; j < nl; ++j) la[i * nl + j] = std::pow(directionAngle(lights.directions[i], lights.directions[j]), 2.f);
  std::vector<int> out(nv * nl, -1);
#pragma omp parallel for schedule(dynamic, 16)
  for (long e = 0; e < long(nv * nl); ++e) {
    if (usable[size_t(e)]) {
      out[size_t(e)] = int(e);
      continue;
    }
    const size_t v = size_t(e) / nl, l = size_t(e) % nl;
    float best = INFINITY;
    for (size_t v2 = 0; v2 < nv; ++v2) {
      const float dv = va[v * nv + v2];
      if (dv >= best) continue;
      for (size_t l2 = 0; l2 < nl; ++l2) {
        const float d = dv + la[l * nl + l2];
        if (d < best && usable[v2 * nl + l2]) best = d, out[size_t(e)] = int(v2 * nl + l2);
      }
    }
  }
  return out;
}

double solveRow(const float* x, const uint8_t* present, size_t entries, const float* mu, const RowMatrixXfW& w,
                double ridge, Eigen::VectorXd& z) {
  Eigen::VectorXf zf(w.cols());
  const double error = maskedLeastSquares(x, present, entries, mu, w.data(), int(w.cols()), ridge, zf.data());
  z = zf.cast<double>();
  return error;
}

// x_i ~ mu + W z_i by alternating least squares over the present entries.
struct GlobalPca {
  Eigen::VectorXf mu;  // D
  RowMatrixXfW w;      // D x C, orthonormal columns
  Eigen::MatrixXd z;   // S x C
};

// W = Q R, z <- R z, then the columns turned to the principal axes of the
// coefficients (largest variance first): the same model, orthonormal W.
void orthonormalise(GlobalPca& m) {
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(m.w.cast<double>());
  const Eigen::Index c = m.w.cols();
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(m.w.rows(), c);
  Eigen::MatrixXd r = qr.matrixQR().topRows(c).triangularView<Eigen::Upper>();
  Eigen::MatrixXd z = m.z * r.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(z.transpose() * z);
  Eigen::MatrixXd axes = eig.eigenvectors().rowwise().reverse();  // descending variance
  m.w = (q * axes).cast<float>();
  m.z = z * axes;
}

}  // namespace

double maskedLeastSquares(const float* x, const uint8_t* present, size_t entries, const float* mean,
                          const float* basis, int components, double ridge, float* z, const double* ridgeDiagonal) {
  // The present rows of the basis and the residuals, gathered once: the
  // normal equations are then one small product (per-thread scratch).
  thread_local Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> a;
  thread_local Eigen::VectorXf b;
  const int c = components;
  size_t count = 0;
  for (size_t e = 0; e < entries; ++e) count += present[e] != 0;
  Eigen::Map<Eigen::VectorXf> zOut(z, c);
  if (count == 0) {
    zOut.setZero();
    return 0;
  }
  a.resize(Eigen::Index(3 * count), c);
  b.resize(Eigen::Index(3 * count));
  Eigen::Index row = 0;
  for (size_t e = 0; e < entries; ++e) {
    if (!present[e]) continue;
    for (size_t d = 3 * e; d < 3 * e + 3; ++d, ++row) {
      std::copy(basis + d * size_t(c), basis + (d + 1) * size_t(c), a.row(row).data());
      b[row] = x[d] - mean[d];
    }
  }
  Eigen::MatrixXd g = (a.transpose() * a).cast<double>();
  if (ridgeDiagonal)
    g.diagonal() += Eigen::Map<const Eigen::VectorXd>(ridgeDiagonal, c);
  else
    g.diagonal().array() += ridge * double(count) / double(entries);
  const Eigen::VectorXd zd = g.ldlt().solve((a.transpose() * b).cast<double>());
  zOut = zd.cast<float>();
  return double((a * zOut - b).squaredNorm());
}

MaskedLpcaResult fitMaskedLpca(RowMatrixXf& rows, const std::vector<uint8_t>& present, const DirectionLayout& views,
                               const DirectionLayout& lights, const MaskedLpcaOptions& options) {
  EigenSerialScope serial;
  auto start = std::chrono::steady_clock::now();
  const size_t entries = views.size() * lights.size(), dims = 3 * entries;
  if (size_t(rows.cols()) != dims || present.size() != size_t(rows.rows()) * entries)
    throw std::invalid_argument("fitMaskedLpca: rows and mask do not match the layouts");
  // Rows with data.
  std::vector<Eigen::Index> used;
  for (Eigen::Index i = 0; i < rows.rows(); ++i)
    if (std::any_of(present.begin() + long(size_t(i) * entries), present.begin() + long(size_t(i + 1) * entries),
                    [](uint8_t p) { return p != 0; }))
      used.push_back(i);
  if (options.components < 1 || Eigen::Index(dims) <= options.components)
    throw InputError("masked LPCA: need 1 <= components < dimension");
  if (used.size() < size_t(options.components + 1))
    throw InputError("masked completion needs at least " + std::to_string(options.components + 1) +
                     " texels with present entries, got " + std::to_string(used.size()));
  // The global PCA's components: at most one fewer than the rows and the dimension.
  const int c = std::min({options.globalComponents > 0
                              ? options.globalComponents
                              : std::clamp(options.clusters * (options.components + 1) - 1, options.components, 16),
                          int(used.size()) - 1, int(dims) - 1});
  const Eigen::Index s = Eigen::Index(used.size());
  auto mask = [&](Eigen::Index k) { return &present[size_t(used[size_t(k)]) * entries]; };
  auto row = [&](Eigen::Index k) { return rows.row(used[size_t(k)]).data(); };
  MaskedLpcaResult result;

  // Per entry: how many rows have it; per dimension: the mean where present.
  std::vector<size_t> count(entries, 0);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(Eigen::Index(dims));
  for (Eigen::Index k = 0; k < s; ++k)
    for (size_t e = 0; e < entries; ++e)
      if (mask(k)[e]) {
        ++count[e];
        for (size_t d = 3 * e; d < 3 * e + 3; ++d) sum[Eigen::Index(d)] += row(k)[d];
      }
  std::vector<uint8_t> observed(entries), wellObserved(entries);
  for (size_t e = 0; e < entries; ++e) observed[e] = count[e] > 0, wellObserved[e] = count[e] >= size_t(c + 2);
  if (std::none_of(wellObserved.begin(), wellObserved.end(), [](uint8_t o) { return o != 0; }))
    std::copy(observed.begin(), observed.end(), wellObserved.begin());
  const std::vector<int> nearestObserved = nearestUsableEntry(observed, views, lights);
  const std::vector<int> nearestWell = nearestUsableEntry(wellObserved, views, lights);
  result.neverObservedDimensions = 3 * size_t(std::count(observed.begin(), observed.end(), uint8_t(0)));
  Eigen::VectorXf mean = Eigen::VectorXf::Zero(Eigen::Index(dims));
  for (size_t e = 0; e < entries; ++e) {
    const size_t from = size_t(nearestObserved[e]);
    for (int ch = 0; ch < 3; ++ch) mean[Eigen::Index(3 * e + size_t(ch))] = float(sum[Eigen::Index(3 * from + size_t(ch))] / double(count[from]));
  }

  // Start: each row's missing entries from the mean ABRDF scaled per channel
  // to its present ones (rank 1: its albedo times the mean shape).
  auto scaledMeanFill = [&](Eigen::Index k) {
    float* x = row(k);
    const uint8_t* m = mask(k);
    for (int ch = 0; ch < 3; ++ch) {
      double xm = 0, mm = 0;
      for (size_t e = 0; e < entries; ++e)
        if (m[e]) xm += double(x[3 * e + size_t(ch)]) * mean[Eigen::Index(3 * e + size_t(ch))],
                  mm += double(mean[Eigen::Index(3 * e + size_t(ch))]) * mean[Eigen::Index(3 * e + size_t(ch))];
      const float scale = mm > 0 ? float(xm / mm) : 1.f;
      for (size_t e = 0; e < entries; ++e)
        if (!m[e]) x[3 * e + size_t(ch)] = scale * mean[Eigen::Index(3 * e + size_t(ch))];
    }
  };
#pragma omp parallel for schedule(dynamic, 16)
  for (Eigen::Index k = 0; k < s; ++k) scaledMeanFill(k);
  GlobalPca g;
  const bool allRows = size_t(s) == size_t(rows.rows());
  {
    RowMatrixXf copy;  // only when some rows had no data
    if (!allRows) {
      copy.resize(s, Eigen::Index(dims));
      for (Eigen::Index k = 0; k < s; ++k) copy.row(k) = rows.row(used[size_t(k)]);
    }
    const RowMatrixXf& filled = allRows ? rows : copy;
    g.mu = columnMeans(filled);
    TruncatedSvd svd = randomizedSvd(filled, c, 8, 1, options.seed, g.mu);
    g.w = svd.basis;
    g.z = svd.coords.cast<double>();
  }

  // Alternating least squares on the present entries.
  const size_t block = 64;  // entries per column-step work item
  double previous = INFINITY;
  for (int round = 0; round < options.iterations; ++round) {
    double error = 0;
    size_t values = 0;
#pragma omp parallel for schedule(dynamic, 16) reduction(+ : error, values)
    for (Eigen::Index k = 0; k < s; ++k) {
      Eigen::VectorXd z;
      error += solveRow(row(k), mask(k), entries, g.mu.data(), g.w, options.ridge, z);
      g.z.row(k) = z.transpose();
      values += 3 * size_t(std::count_if(mask(k), mask(k) + entries, [](uint8_t p) { return p != 0; }));
    }
    const double rmse = std::sqrt(error / double(std::max<size_t>(1, values)));
    result.rmsePerRound.push_back(rmse);
    result.globalRounds = round + 1;
    advance(options.progress);
    if (previous < INFINITY && (previous - rmse) / previous < options.tolerance) break;
    previous = rmse;
    // Column step: per dimension, [mu_d, W_d] from the rows that have it.
#pragma omp parallel for schedule(dynamic, 1)
    for (long b = 0; b < long((entries + block - 1) / block); ++b) {
      const size_t e0 = size_t(b) * block, e1 = std::min(entries, e0 + block);
      // The three channels of an entry share the rows that have it, so its normal matrix.
      std::vector<Eigen::MatrixXd> a(e1 - e0, Eigen::MatrixXd::Zero(c + 1, c + 1));
      std::vector<Eigen::VectorXd> rhs(3 * (e1 - e0), Eigen::VectorXd::Zero(c + 1));
      Eigen::VectorXd u(c + 1);
      for (Eigen::Index k = 0; k < s; ++k) {
        const uint8_t* m = mask(k);
        const float* x = row(k);
        bool any = false;
        for (size_t e = e0; e < e1 && !any; ++e) any = m[e] != 0;
        if (!any) continue;
        u[0] = 1;
        u.tail(c) = g.z.row(k).transpose();
        const Eigen::MatrixXd outer = u * u.transpose();
        for (size_t e = e0; e < e1; ++e) {
          if (!m[e]) continue;
          a[e - e0] += outer;
          for (size_t ch = 0; ch < 3; ++ch) rhs[3 * (e - e0) + ch] += double(x[3 * e + ch]) * u;
        }
      }
      for (size_t e = e0; e < e1; ++e) {
        if (!wellObserved[e]) continue;
        Eigen::MatrixXd& ad = a[e - e0];
        const double lambda = options.ridge * std::max(1e-12, ad.diagonal().tail(c).sum() / double(c));
        ad.diagonal().tail(c).array() += lambda;
        const Eigen::LDLT<Eigen::MatrixXd> solver(ad);
        for (size_t ch = 0; ch < 3; ++ch) {
          const Eigen::VectorXd sol = solver.solve(rhs[3 * (e - e0) + ch]);
          const Eigen::Index d = Eigen::Index(3 * e + ch);
          g.mu[d] = float(sol[0]);
          g.w.row(d) = sol.tail(c).cast<float>().transpose();
        }
      }
    }
    // Entries too rarely seen to fit follow their nearest well-observed entry.
    for (size_t e = 0; e < entries; ++e)
      if (!wellObserved[e])
        for (size_t ch = 0; ch < 3; ++ch) {
          const Eigen::Index d = Eigen::Index(3 * e + ch), from = Eigen::Index(3 * size_t(nearestWell[e]) + ch);
          g.mu[d] = g.mu[from];
          g.w.row(d) = g.w.row(from);
        }
    orthonormalise(g);
  }
  result.global.means = g.mu.transpose();
  result.global.bases = {Eigen::MatrixXf(g.w)};

  // Impute every row's missing entries under a model, each row in its own
  // cluster; returns the present-entry RMSE.
  auto impute = [&](const LpcaModel& model, const std::vector<int32_t>* assignment) {
    std::vector<RowMatrixXfW> bases(model.bases.begin(), model.bases.end());  // rows of a basis contiguous
    double error = 0;
    size_t values = 0;
#pragma omp parallel for schedule(dynamic, 16) reduction(+ : error, values)
    for (Eigen::Index k = 0; k < s; ++k) {
      const int j = assignment ? (*assignment)[size_t(k)] : 0;
      Eigen::VectorXd z;
      float* x = row(k);
      const uint8_t* m = mask(k);
      const Eigen::VectorXf mu = model.means.row(j).transpose();
      error += solveRow(x, m, entries, mu.data(), bases[size_t(j)], options.ridge, z);
      values += 3 * size_t(std::count_if(m, m + entries, [](uint8_t p) { return p != 0; }));
      const Eigen::VectorXf zf = z.cast<float>();
      for (size_t e = 0; e < entries; ++e)
        if (!m[e])
          for (size_t ch = 0; ch < 3; ++ch) {
            const Eigen::Index dd = Eigen::Index(3 * e + ch);
            x[dd] = mu[dd] + bases[size_t(j)].row(dd).dot(zf);
          }
    }
    return std::sqrt(error / double(std::max<size_t>(1, values)));
  };
  result.presentRmse = impute(result.global, nullptr);
  result.model = result.global;

  const int clusters = std::min(options.clusters, int(s / (options.components + 1)));
  if (clusters > 1) {
    // fitLpca reads the imputed rows (a copy only when some rows had no data).
    RowMatrixXf copy;
    const bool all = allRows;
    for (int round = 0; round < options.localRounds; ++round) {
      if (!all) {
        copy.resize(s, Eigen::Index(dims));
        for (Eigen::Index k = 0; k < s; ++k) copy.row(k) = rows.row(used[size_t(k)]);
      }
      LpcaOptions lpca;
      lpca.clusters = clusters;
      lpca.components = options.components;
      lpca.seed = options.seed;
      LpcaResult fit = fitLpca(all ? rows : copy, lpca);
      const double previousRmse = result.presentRmse;
      result.presentRmse = impute(fit.model, &fit.assignment);
      result.model = std::move(fit.model);
      result.rmsePerRound.push_back(result.presentRmse);
      result.localRounds = round + 1;
      advance(options.progress);
      if (round > 0 && (previousRmse - result.presentRmse) / previousRmse < options.tolerance) break;
    }
  }
  result.seconds = secondsSince(start);
  return result;
}

}  // namespace dome::btf
