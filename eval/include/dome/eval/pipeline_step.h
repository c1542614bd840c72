// One stage of a pipeline run as its own process (this executable with the
// stage's arguments), with its JSON output, wall time and peak memory: how
// `dome demo` runs every stage exactly as a user would from the shell.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dome::eval {

struct StepResult {
  std::string name;
  std::vector<std::string> arguments;
  nlohmann::json output;   // the step's stdout parsed as JSON (null if it printed none)
  std::string text;        // the step's stdout as printed (for steps that print CSV)
  double seconds = 0;      // wall clock
  double cpuSeconds = 0;   // user + system
  double peakMemoryMb = 0; // maximum resident set size
};

// Run `executable args...`, stdout captured (and parsed as JSON), stderr
// passed through. Throws std::runtime_error naming the step if it fails.
StepResult runStep(const std::string& name, const std::filesystem::path& executable,
                   const std::vector<std::string>& args);

// This process's executable (/proc/self/exe).
std::filesystem::path currentExecutable();

}  // namespace dome::eval
