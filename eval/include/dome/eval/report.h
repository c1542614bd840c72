// The report of a pipeline run: one self-contained HTML page (images embedded
// as data URIs, plots drawn by matplotlib) from a run folder holding
// metrics.json (see demo_command.cpp) and the files its steps wrote.
#pragma once
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace dome::eval {

// Writes folder/report.html (and its plots under folder/report/); returns its path.
std::filesystem::path writeReport(const std::filesystem::path& folder);
// The table of errors, times and memory a run prints at its end.
void printDemoSummary(const nlohmann::json& metrics, FILE* out);

}  // namespace dome::eval
