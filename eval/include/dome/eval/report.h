// The report of a pipeline run: one self-contained HTML page (images embedded
// as data URIs, plots drawn by matplotlib) from a run folder holding
// metrics.json (see demo_command.cpp) and the files its steps wrote.
#pragma once
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dome::eval {

// The benchmarks' CSVs to plot (tests/bench/btf/rate_distortion.py and
// completion_bench.py, or the demo's own completion benchmark); empty: the
// run folder's bench/rate_distortion.csv and bench/completion.csv when there.
struct ReportOptions {
  std::filesystem::path rateDistortion, completion;
};

// Writes folder/report.html (and its plots under folder/report/); returns its
// path. InputError for a CSV without the columns its plot needs (naming it).
std::filesystem::path writeReport(const std::filesystem::path& folder, const ReportOptions& options = {});
// InputError naming `csv` when it cannot be read or lacks one of `columns` in its header.
void checkCsvColumns(const std::filesystem::path& csv, const std::vector<std::string>& columns);
// The table of errors, times and memory a run prints at its end.
void printDemoSummary(const nlohmann::json& metrics, FILE* out);

}  // namespace dome::eval
