// Filling the missing entries of a measured BTF (the paper, section 6.2).
// lpca: fit local PCA on the complete texels; for each incomplete texel and
// each cluster solve the ridge-regularised least squares for the
// coefficients over the present entries only (the cluster basis restricted to
// them), take the cluster with the least residual and reconstruct the
// missing entries from the full basis; optionally refit on all texels with
// the completed vectors and complete again. Baselines: zero, the texel's
// per-channel mean, and the nearest present direction pair.
// A texel with no present entry at all (never seen: the underside of an
// object on the turntable, or a texel outside every chart) has nothing of its
// own to complete from; by default it gets the mean ABRDF of all seen texels
// after completion (the material's average: the least-squares guess without
// data), or zeros with UnseenFill::Zero.
// Present entries are never changed; the missing mask is kept.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/lpca.h"

#include <string>
#include <vector>

namespace dome::btf {

enum class CompletionMethod { Lpca, Zero, Mean, Nearest };
enum class UnseenFill { Mean, Zero };
CompletionMethod completionMethodFromName(const std::string& name);  // "lpca", "zero", "mean", "nearest"
const char* completionMethodName(CompletionMethod method);
UnseenFill unseenFillFromName(const std::string& name);  // "mean", "zero"

struct CompletionOptions {
  CompletionMethod method = CompletionMethod::Lpca;
  LpcaOptions lpca;
  // Ridge weight relative to the present fraction: lambda = ridge * present / total,
  // matching the scale of the restricted basis' Gram matrix.
  double ridge = 1e-3;
  // Instead of the fixed ridge, per cluster k and component c the weight
  // sigma_k^2 / lambda_kc of the probabilistic-PCA prior, both measured on the
  // training texels: sigma_k^2 the mean squared residual per value of the
  // cluster's members, lambda_kc their mean squared coefficient c. Near zero
  // on data that lies in the subspaces, strong where the fit is noisy.
  bool ridgeFromData = false;
  // A texel with fewer present (light, view) entries than this is reported and
  // filled with its mean instead (0: the number of components + 1).
  int minPresent = 0;
  int refitIterations = 0;  // LPCA refits on completed vectors
  UnseenFill unseen = UnseenFill::Mean;  // texels without any present entry
};

struct CompletionReport {
  size_t completeTexels = 0, incompleteTexels = 0;
  size_t filledEntries = 0;
  std::vector<size_t> tooFewTexels;  // some but too few entries (lpca): completed by their mean
  std::vector<size_t> unseenTexels;  // no present entry: filled as UnseenFill says
  double lpcaRmse = 0;               // of the fit on complete texels (lpca only)
  double seconds = 0;
};

CompletionReport completeBtf(Btf& btf, const CompletionOptions& options);

// Complete one incomplete vector (D = 3 * entries) under a model:
// present[e] for each (view, light) entry. Returns the chosen cluster.
int completeVector(const LpcaModel& model, const std::vector<uint8_t>& present, double ridge, float* vector);
// The same with a ridge weight per cluster and component (K x C, added to the
// normal equations' diagonal as it is).
int completeVector(const LpcaModel& model, const std::vector<uint8_t>& present, const Eigen::MatrixXd& ridgeWeights,
                   float* vector);
// The probabilistic-PCA ridge weights of a fit (see ridgeFromData) on its training rows.
Eigen::MatrixXd dataRidgeWeights(const LpcaResult& fit, const RowMatrixXf& training);

}  // namespace dome::btf
