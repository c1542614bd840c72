// The `dome` dispatcher: `dome <stage> ...` runs that stage's tool exactly as
// `dome-<stage> ...` would; `dome demo` runs the whole pipeline (eval stage).
#include "dome/cli/version.h"

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

int runAcquireTool(int argc, char** argv);
int runReconTool(int argc, char** argv);
int runRenderTool(int argc, char** argv);
int runBtfTool(int argc, char** argv);
int runEvalTool(int argc, char** argv);
int runDemo(int argc, char** argv);

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* what;
};

const std::vector<Command>& commands() {
  static const std::vector<Command> table = {
#ifdef DOME_HAVE_ACQUIRE
      {"acquire", runAcquireTool, "capture with a camera dome (libgphoto2), ingest, low-level correction"},
#endif
#ifdef DOME_HAVE_RECON
      {"recon", runReconTool, "silhouettes, visual hull carving (CPU or OpenGL), marching cubes"},
#endif
#ifdef DOME_HAVE_BTF
      {"btf", runBtfTool, "parameterisation, BTF resampling, LPCA compression and completion"},
#endif
#ifdef DOME_HAVE_RENDER
      {"render", runRenderTool, "path tracing of meshes with BTF and analytic materials under HDR maps"},
#endif
#ifdef DOME_HAVE_EVAL
      {"eval", runEvalTool, "synthetic dome captures, geometric and appearance error, reports"},
      {"demo", runDemo, "the whole pipeline on the built-in echinite scene"},
#endif
  };
  return table;
}

void printUsage(FILE* out) {
  std::fprintf(out, "dome %s: geometry and BTF appearance from a camera dome\n\n", DOME_VERSION_STRING);
  std::fprintf(out, "Usage: dome <command> [options]   (dome <command> --help for its options)\n\nCommands:\n");
  for (const Command& c : commands()) std::fprintf(out, "  %-8s %s\n", c.name, c.what);
  std::fprintf(out, "\n  --help     this message\n  --version  the version\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    printUsage(stdout);
    return argc < 2 ? 2 : 0;
  }
  if (!std::strcmp(argv[1], "--version")) {
    std::printf("dome %s\n", DOME_VERSION_STRING);
    return 0;
  }
  for (const Command& c : commands()) {
    if (std::strcmp(argv[1], c.name) != 0) continue;
    // The stage tool sees "dome <stage>" as its program name.
    std::string name = std::string("dome ") + c.name;
    std::vector<char*> args(argv + 1, argv + argc);
    args[0] = name.data();
    return c.run(int(args.size()), args.data());
  }
  std::fprintf(stderr, "dome: error: unknown command '%s'\n\n", argv[1]);
  printUsage(stderr);
  return 2;
}
