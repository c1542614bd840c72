// dome-eval report: the HTML report of a run folder (metrics.json and the files its steps wrote).
#include "dome/cli/tool.h"
#include "dome/eval/report.h"
#include "eval_commands.h"

#include <memory>

namespace dome::eval {

void addReportCommand(CLI::App& app) {
  auto folder = std::make_shared<std::string>();
  auto options = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand("report", "Write report.html (self-contained) for a run folder such as dome demo's");
  cmd->add_option("folder", *folder, "Run folder holding metrics.json")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--rate-distortion", options->rateDistortion,
                  "rate_distortion.csv of tests/bench/btf/rate_distortion.py to plot (default: FOLDER/bench/ when "
                  "there; a rate_distortion_renders.csv beside it is plotted too)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--completion", options->completion,
                  "completion.csv of tests/bench/btf/completion_bench.py or dome demo --completion-bench to plot "
                  "(default: FOLDER/bench/ when there)")
      ->check(CLI::ExistingFile);
  cmd->callback([folder, options] { std::printf("%s\n", writeReport(*folder, *options).string().c_str()); });
}

}  // namespace dome::eval
