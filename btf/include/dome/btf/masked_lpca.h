// PCA and local PCA fitted to vectors with missing entries, needing no
// complete vector: the completion model for BTFs whose every texel misses
// something (a sparse rig, a tilted texel, occlusion).
//
// Global PCA by alternating least squares over the present entries only
// (Ilin & Raiko 2010, "Practical approaches to PCA in the presence of missing
// values"): x_i ~ mu + W z_i. Row step: per vector, z_i minimising the squared
// error over its present entries plus ridge |z_i|^2. Column step: per
// dimension d, (mu_d, W_d) minimising the error over the vectors where d is
// present plus ridge |W_d|^2. W is re-orthonormalised after each column step
// (W = Q R, z <- R z: the same model). A dimension no vector has (a
// direction pair no texel saw) takes mu_d and W_d of the angularly nearest
// observed one (view angle^2 + light angle^2), so it varies with the texel as
// its neighbour does. Initialised from the per-texel scaled mean ABRDF
// (rank 1: each texel's albedo times the mean shape) and a randomised SVD of
// that fill.
//
// Local PCA (clusters > 1): the global PCA has enough components for the
// clusters' subspaces together (globalComponents); starting from its
// imputation, a
// few rounds of fitLpca on the imputed vectors, each followed by the masked
// least-squares re-imputation of every vector in its assigned cluster. The
// clusters' bases then carry the global model's structure in dimensions
// their own members never had.
//
// Present entries are never altered; only the model is returned, and
// completeVector (completion.h) completes any vector under it.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/lpca.h"

#include <cstdint>
#include <vector>

namespace dome {
class ProgressBar;
}

namespace dome::btf {

struct MaskedLpcaOptions {
  int clusters = 16;          // 1: global PCA only
  int components = 8;
  // Components of the global PCA; 0: K (C + 1) - 1 (enough to hold K affine
  // C-dimensional subspaces) clamped to [C, 16].
  int globalComponents = 0;
  int iterations = 30;        // alternating least squares rounds of the global PCA
  double tolerance = 1e-4;    // stop when the present-entry error decreases by less (relative)
  int localRounds = 4;        // imputation rounds of the local PCA (clusters > 1)
  double ridge = 1e-3;        // relative weight of |z|^2 and |W_d|^2 (scaled to the data, see the source)
  uint64_t seed = 1;
  ProgressBar* progress = nullptr;  // advanced once per round
};

struct MaskedLpcaResult {
  LpcaModel model;                    // K x D means, orthonormal D x C bases
  LpcaModel global;                   // the global PCA (K = 1, globalComponents)
  std::vector<double> rmsePerRound;   // present entries, after each round (global, then local)
  double presentRmse = 0;             // of the returned model on the present entries
  size_t neverObservedDimensions = 0; // filled from their nearest observed direction pair
  int globalRounds = 0, localRounds = 0;
  double seconds = 0;
};

// Least squares of one vector under an affine subspace over its present
// entries only: z minimising |x_P - mean_P - B_P z|^2 + lambda |z|^2 with
// lambda = ridge x (present entries / entries), the scale of B_P^T B_P for
// an orthonormal B. `basis` is D x C row-major (a dimension's C values
// contiguous); an entry's three channels share its `present` byte. With
// `ridgeDiagonal` (C values) those are added to the normal equations'
// diagonal instead. Returns the squared error over the present values; z
// holds C values.
double maskedLeastSquares(const float* x, const uint8_t* present, size_t entries, const float* mean,
                          const float* basis, int components, double ridge, float* z,
                          const double* ridgeDiagonal = nullptr);

// rows: S x D vectors of a BTF with `views` x `lights` entries (D = 3 V L,
// entry order view-major as btf.h); present: S x V L bytes, non-zero where
// the entry is present. Rows without any present entry are ignored. On
// return the missing entries of `rows` hold their imputation under the
// model (each row in its cluster). InputError when fewer rows have data
// than the model needs.
MaskedLpcaResult fitMaskedLpca(RowMatrixXf& rows, const std::vector<uint8_t>& present,
                               const DirectionLayout& views, const DirectionLayout& lights,
                               const MaskedLpcaOptions& options);

}  // namespace dome::btf
