// Filling the missing entries of a measured BTF.
//
// masked-lpca (default) and masked-pca: local PCA (or one global PCA) fitted
// to the present entries of all seen texels by alternating least squares
// (masked_lpca.h), so no complete texel is needed; each incomplete texel is
// then completed by the ridge-regularised least squares of its present
// entries in every cluster (the least residual wins), missing entries taken
// from that cluster's full basis. A texel with too few entries for the
// clusters is completed under the global PCA instead.
// paper: the paper's method (section 6.2), the baseline: LPCA fitted on the
// complete texels only, then the same least squares; optionally refitted on
// complete plus completed vectors. A texel with too few entries gets its
// mean. It needs complete texels, which a sparse rig or tilted texels do not
// give. Baselines: zero, the texel's per-channel mean, and the nearest present
// direction pair.
// A texel with no present entry at all (never seen: the underside of an
// object on the turntable, or a texel outside every chart) has nothing of its
// own to complete from; by default it gets the mean ABRDF of the seen texels
// after completion (the material's average: the least-squares guess without
// data), or zeros with UnseenFill::Zero.
// Present entries are never changed; the missing mask is kept.
//
// Memory: the models are fitted on at most `sampleTexels` texels (evenly
// strided over the atlas; all of them when there are fewer), the mean of
// unseen texels comes from the same sample, and completeBtfFile streams the
// rest chunk by chunk, so a BTF of any size completes within
// `memoryBytes`; a method that cannot run on the BTF (paper without enough
// complete texels, a budget too small for the sample) is refused before
// the long work, naming the option that fixes it.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/lpca.h"

#include <filesystem>

#include <string>
#include <vector>

namespace dome::btf {

enum class CompletionMethod { MaskedLpca, MaskedPca, Paper, Zero, Mean, Nearest };
enum class UnseenFill { Mean, Zero };
// "masked-lpca", "masked-pca", "paper" (also "lpca", its name before the
// masked methods), "zero", "mean", "nearest"
CompletionMethod completionMethodFromName(const std::string& name);
const char* completionMethodName(CompletionMethod method);
UnseenFill unseenFillFromName(const std::string& name);  // "mean", "zero"

struct CompletionOptions {
  CompletionMethod method = CompletionMethod::MaskedLpca;
  LpcaOptions lpca;  // clusters, components and seed of every model; iteration limits of the paper's fit
  int maskedIterations = 30;  // masked methods: alternating least squares rounds (MaskedLpcaOptions)
  int localRounds = 4;        // masked-lpca: imputation rounds of the local PCA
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
  // completed under the global PCA (masked methods) or filled with its mean
  // (paper) instead (0: the number of components + 1).
  int minPresent = 0;
  int refitIterations = 0;  // paper: LPCA refits on complete plus completed vectors
  UnseenFill unseen = UnseenFill::Mean;  // texels without any present entry
  size_t sampleTexels = 16384;  // models are fitted on at most this many texels
  size_t memoryBytes = 0;       // completeBtfFile: budget for the sample and a chunk (0: no limit)
  bool quiet = true;            // no progress bars on stderr
};

struct CompletionReport {
  size_t completeTexels = 0, incompleteTexels = 0;
  size_t filledEntries = 0;
  std::vector<size_t> tooFewTexels;  // some but too few entries for the clusters (minPresent)
  std::vector<size_t> unseenTexels;  // no present entry: filled as UnseenFill says
  double lpcaRmse = 0;               // of the model: paper on its complete texels, masked on present entries
  size_t trainingTexels = 0;         // texels the model was fitted on
  double fitSeconds = 0, seconds = 0;
};

CompletionReport completeBtf(Btf& btf, const CompletionOptions& options);
// A raw BTF file into a completed one ("completed": true), streamed.
CompletionReport completeBtfFile(const std::filesystem::path& input, const std::filesystem::path& output,
                                 const CompletionOptions& options);

// A model ready to complete many vectors (each cluster's basis row-major).
class CompletionModel {
 public:
  explicit CompletionModel(const LpcaModel& model);
  // The least squares of every cluster over the present entries; the
  // reconstruction (D floats) of the cluster of least residual, which is
  // returned. ridgeWeights (K x C) replace the ridge when given.
  int reconstruct(const float* vector, const std::vector<uint8_t>& present, double ridge,
                  const Eigen::MatrixXd* ridgeWeights, float* reconstruction) const;
  // The same, writing only the missing entries into `vector`.
  int complete(float* vector, const std::vector<uint8_t>& present, double ridge,
               const Eigen::MatrixXd* ridgeWeights = nullptr) const;

 private:
  LpcaModel model_;
  std::vector<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> rowMajor_;
};

// Complete one incomplete vector (D = 3 * entries) under a model:
// present[e] for each (view, light) entry. Returns the chosen cluster.
int completeVector(const LpcaModel& model, const std::vector<uint8_t>& present, double ridge, float* vector);
// The same with a ridge weight per cluster and component (K x C, added to the
// normal equations' diagonal as it is).
int completeVector(const LpcaModel& model, const std::vector<uint8_t>& present, const Eigen::MatrixXd& ridgeWeights,
                   float* vector);
// The model's reconstruction of the whole vector (D floats) from its present
// entries by the same least squares and cluster choice; returns the cluster.
int reconstructVector(const LpcaModel& model, const std::vector<uint8_t>& present, double ridge, const float* vector,
                      float* reconstruction);
// The probabilistic-PCA ridge weights of a fit (see ridgeFromData) on its training rows.
Eigen::MatrixXd dataRidgeWeights(const LpcaResult& fit, const RowMatrixXf& training);

}  // namespace dome::btf
