// dome-eval: evaluation against ground truth, one subcommand per task.
#include "dome/cli/tool.h"
#include "eval_commands.h"

int runEvalTool(int argc, char** argv) {
  CLI::App app("Evaluate reconstructions against ground truth: geometric error of meshes, "
               "appearance error of images, per-stage BTF error, synthetic dome captures with ground truth",
               "dome-eval");
  dome::cli::configureApp(app);
  app.require_subcommand(1);
  dome::eval::addGeomCommand(app);
  dome::eval::addImageCommand(app);
  dome::eval::addSynthCommand(app);
  dome::eval::addReportCommand(app);
#ifdef DOME_EVAL_HAVE_BTF
  dome::eval::addBtfCommand(app);
#endif
  return dome::cli::runApp(app, argc, argv);
}
