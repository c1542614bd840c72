// dome-btf complete: fill the missing entries of a measured BTF file
// (completion.h), streamed within the memory budget.
#include "dome/btf/completion.h"
#include "dome/cli/tool.h"
#include "dome/datasets/error.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>

namespace dome::btf {
namespace {

struct CompleteArgs {
  cli::CommonOptions common;
  std::string input, output, method = "masked-lpca", unseen = "mean";
  CompletionOptions options;
};

void runComplete(CompleteArgs& a) {
  cli::applyThreads(a.common);
  a.options.method = completionMethodFromName(a.method);
  a.options.unseen = unseenFillFromName(a.unseen);
  a.options.lpca.seed = a.common.seed;
  a.options.memoryBytes = a.common.memoryBytes();
  a.options.quiet = a.common.quiet;
  CompletionReport r = completeBtfFile(a.input, a.output, a.options);
  nlohmann::json j = {{"method", completionMethodName(a.options.method)},
                      {"complete_texels", r.completeTexels},
                      {"incomplete_texels", r.incompleteTexels},
                      {"filled_entries", r.filledEntries},
                      {"too_few_texels", r.tooFewTexels.size()},
                      {"unseen_texels", r.unseenTexels.size()},
                      {"unseen_fill", a.unseen},
                      {"training_texels", r.trainingTexels},
                      {"model_rmse", r.lpcaRmse},
                      {"fit_seconds", r.fitSeconds},
                      {"seconds", r.seconds}};
  if (a.common.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("%s: filled %zu entries in %zu texels (%zu complete) in %.1f s\n", completionMethodName(a.options.method),
              r.filledEntries, r.incompleteTexels, r.completeTexels, r.seconds);
  if (r.trainingTexels) std::printf("  model fitted on %zu texels, RMSE %.4g\n", r.trainingTexels, r.lpcaRmse);
  if (!r.tooFewTexels.empty())
    std::printf("  %zu texels had too few entries for the clusters (completed by %s)\n", r.tooFewTexels.size(),
                a.options.method == CompletionMethod::Paper ? "their mean" : "the global PCA");
  if (!r.unseenTexels.empty())
    std::printf("  %zu texels had no entry at all and got %s\n", r.unseenTexels.size(),
                a.unseen == "mean" ? "the mean ABRDF" : "zeros");
}

}  // namespace

void addCompleteCommand(CLI::App& app) {
  auto a = std::make_shared<CompleteArgs>();
  CLI::App* cmd = app.add_subcommand("complete", "Fill the missing entries of a measured BTF");
  cmd->add_option("input", a->input, "Raw BTF file with missing entries")->required();
  cmd->add_option("output", a->output, "Completed raw BTF file to write")->required();
  cmd->add_option("--method", a->method,
                  "masked-lpca: LPCA fitted to the present entries of every texel (needs no complete texel); "
                  "masked-pca: one PCA fitted the same way; paper: LPCA fitted on the complete texels (the paper's "
                  "section 6.2; also 'lpca'); zero | mean | nearest: baselines")
      ->check(CLI::IsMember({"masked-lpca", "masked-pca", "paper", "lpca", "zero", "mean", "nearest"}));
  CompletionOptions& o = a->options;
  cmd->add_option("-k,--clusters", o.lpca.clusters, "LPCA clusters K")->check(dome::cli::positive());
  cmd->add_option("-c,--components", o.lpca.components, "Components C per cluster")->check(dome::cli::positive());
  cmd->add_option("--ridge", o.ridge, "Ridge weight of the least squares (relative to the present fraction)")
      ->capture_default_str();
  cmd->add_flag("--ridge-from-data", o.ridgeFromData,
                "paper: per cluster and component the probabilistic-PCA weight (residual variance / coefficient variance "
                "of the training texels) instead of --ridge");
  cmd->add_option("--min-present", o.minPresent,
                  "Fewest present entries to complete a texel in its cluster (0: C + 1); fewer: the global PCA "
                  "(masked methods) or the texel's mean (paper)");
  cmd->add_option("--refit", o.refitIterations, "paper: refit LPCA on complete plus completed vectors this many times");
  cmd->add_option("--iterations", o.maskedIterations, "masked methods: alternating least squares rounds")
      ->check(dome::cli::positive());
  cmd->add_option("--local-rounds", o.localRounds, "masked-lpca: imputation rounds of the local PCA")
      ->check(dome::cli::nonNegative());
  cmd->add_option("--sample-texels", o.sampleTexels,
                  "Fit the model on at most this many texels, evenly strided over the atlas")
      ->check(dome::cli::positive());
  cmd->add_option("--unseen", a->unseen,
                  "Texels with no present entry: mean (the mean ABRDF of the sampled seen texels after completion) | zero")
      ->check(CLI::IsMember({"mean", "zero"}));
  cli::addQuietOption(*cmd, a->common);
  cli::addJsonOption(*cmd, a->common);
  cli::addSeedOption(*cmd, a->common);
  cli::addThreadsOption(*cmd, a->common);
  cli::addMemoryOption(*cmd, a->common);
  cmd->callback([a] { runComplete(*a); });
}

}  // namespace dome::btf
