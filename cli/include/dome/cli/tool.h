// What every dome tool shares: common options (--quiet, --json, --seed,
// --threads, --version), and one wrapper that turns errors into one clear
// line on stderr and the exit code (2 bad input, 1 failure, 0 success).
#pragma once
#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <string>

namespace dome::cli {

struct CommonOptions {
  bool quiet = false;
  bool json = false;
  uint64_t seed = 1;
  int threads = 0;  // 0: OpenMP's default (all cores)
  // Budget for a run's large buffers, in GB (10^9 bytes). Tools plan their
  // chunks and passes to stay within it and refuse, before the long work, a
  // run that cannot; the default leaves room on an 8 GB machine for the rest.
  double memoryGb = 6.0;
  size_t memoryBytes() const { return size_t(memoryGb * 1e9); }
};

// A CLI11 app whose --help shows every default, with --version.
void configureApp(CLI::App& app);
void addQuietOption(CLI::App& app, CommonOptions& options);
void addJsonOption(CLI::App& app, CommonOptions& options);
void addSeedOption(CLI::App& app, CommonOptions& options);
void addThreadsOption(CLI::App& app, CommonOptions& options);
void addMemoryOption(CLI::App& app, CommonOptions& options);
// Checks for numeric options, as CLI11's PositiveNumber and
// NonNegativeNumber but with a plain message ("--clusters: must be
// positive, got 0" instead of a range up to DBL_MAX).
CLI::Validator positive();
CLI::Validator nonNegative();
// Parse argv, run the callback of whichever (sub)command was chosen, map
// exceptions to messages and exit codes.
int runApp(CLI::App& app, int argc, char** argv);
// Apply --threads to OpenMP.
void applyThreads(const CommonOptions& options);

}  // namespace dome::cli
