#include "dome/cli/tool.h"

#include "dome/cli/version.h"
#include "dome/datasets/error.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iterator>
#include <stdexcept>
#include <system_error>

namespace dome::cli {

void configureApp(CLI::App& app) {
  // The --version text is made here, before parse() could name the app from
  // argv[0]: a tool without its name printed " 0.1.0".
  if (app.get_name().empty()) throw std::logic_error("configureApp: name the CLI::App after its tool (dome-NAME)");
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", std::string(app.get_name()) + " " + DOME_VERSION_STRING);
  app.require_subcommand(0, 1);
  app.fallthrough();
}

void addQuietOption(CLI::App& app, CommonOptions& options) {
  app.add_flag("-q,--quiet", options.quiet, "No progress bar on stderr");
}
void addJsonOption(CLI::App& app, CommonOptions& options) {
  app.add_flag("--json", options.json, "Print figures as JSON on stdout");
}
void addSeedOption(CLI::App& app, CommonOptions& options) {
  app.add_option("--seed", options.seed, "Random seed: same inputs and seed give identical outputs");
}
void addThreadsOption(CLI::App& app, CommonOptions& options) {
  app.add_option("-j,--threads", options.threads, "Worker threads (0: all cores)")->check(nonNegative());
}

void addMemoryOption(CLI::App& app, CommonOptions& options) {
  app.add_option("--memory", options.memoryGb,
                 "Memory budget in GB for the large buffers: the work is chunked to fit, and a run that cannot fit "
                 "says so before it starts")
      ->check(positive());
}

namespace {
CLI::Validator numberCheck(bool allowZero) {
  return CLI::Validator(
      [allowZero](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v) || !std::isfinite(v)) return "must be a number, got " + text;
        if (v > 0 || (allowZero && v == 0)) return "";
        return std::string(allowZero ? "must not be negative" : "must be positive") + ", got " + text;
      },
      allowZero ? "NONNEGATIVE" : "POSITIVE");
}
}  // namespace

CLI::Validator positive() { return numberCheck(false); }
CLI::Validator nonNegative() { return numberCheck(true); }

void applyThreads(const CommonOptions& options) {
  if (options.threads > 0) omp_set_num_threads(options.threads);
}

int runApp(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: error: %s\n", app.get_name().c_str(), e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the user gave that cannot be followed (a symlink loop, a file
    // where a folder must be, no permission) is bad input; a disk that
    // fails or fills is a failure.
    const std::errc input[] = {std::errc::too_many_symbolic_link_levels, std::errc::no_such_file_or_directory,
                               std::errc::not_a_directory, std::errc::is_a_directory, std::errc::permission_denied,
                               std::errc::filename_too_long};
    const bool isInput = std::any_of(std::begin(input), std::end(input), [&](std::errc c) { return e.code() == c; });
    std::fprintf(stderr, "%s: %s: %s: %s\n", app.get_name().c_str(), isInput ? "error" : "failed",
                 e.path1().string().c_str(), e.code().message().c_str());
    return isInput ? 2 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: failed: %s\n", app.get_name().c_str(), e.what());
    return 1;
  }
  return 0;
}

}  // namespace dome::cli
