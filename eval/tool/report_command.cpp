// dome-eval report: the HTML report of a run folder (metrics.json and the files its steps wrote).
#include "dome/cli/tool.h"
#include "dome/eval/report.h"
#include "eval_commands.h"

#include <memory>

namespace dome::eval {

void addReportCommand(CLI::App& app) {
  auto folder = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("report", "Write report.html (self-contained) for a run folder such as dome demo's");
  cmd->add_option("folder", *folder, "Run folder holding metrics.json")->required()->check(CLI::ExistingDirectory);
  cmd->callback([folder] { std::printf("%s\n", writeReport(*folder).string().c_str()); });
}

}  // namespace dome::eval
