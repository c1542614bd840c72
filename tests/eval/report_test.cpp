// The report from a run folder with synthetic benchmark CSVs: the plots are
// drawn and embedded, the per-stage BTF table is filled from metrics.json,
// and a CSV without the columns its plot needs is refused by name.
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"
#include "dome/eval/report.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>

namespace dome::eval {
namespace {

bool haveMatplotlib() { return std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") == 0; }

void writeRun(const std::filesystem::path& dir) {
  nlohmann::json error{{"entries", 100}, {"rmse", 0.0125}, {"relative_error", 0.0625}, {"psnr", 31.5},
                       {"peak", 0.5},    {"mean_reference", 0.2}, {"mean_test", 0.21}};
  nlohmann::json output;
  output["truth"] = {{"evaluated_texels", 1234}, {"surface_distance_mean", 0.0007}};
  output["measured_vs_truth"] = error;
  output["completed_vs_truth_missing"] = error;
  output["completed_vs_truth_unseen"] = error;
  nlohmann::json step{{"name", "btf-error"}, {"seconds", 1.5}, {"cpu_seconds", 2.5}, {"peak_memory_mb", 40}};
  step["output"] = output;
  nlohmann::json metrics;
  metrics["steps"] = nlohmann::json::array({step});
  metrics["environments"] = nlohmann::json::array();
  writeFileAtomically(dir / "metrics.json", metrics.dump());
  std::filesystem::create_directories(dir / "bench");
  // Columns as tests/bench/btf/rate_distortion.py and completion_bench.py write them.
  writeFileAtomically(dir / "bench" / "rate_distortion.csv",
                      "codec,params,bytes,ratio,rmse,psnr,encode_seconds,decode_seconds,file\n"
                      "lpca,\"{\"\"clusters\"\":1;\"\"components\"\":2}\",1000,50,0.02,30,0.1,0.1,\n"
                      "lpca,\"{\"\"clusters\"\":4;\"\"components\"\":4}\",4000,12,0.005,42,0.2,0.1,\n"
                      "pca,\"{\"\"components\"\":4}\",3000,16,0.01,36,0.1,0.1,\n");
  writeFileAtomically(dir / "bench" / "completion.csv",
                      "pattern,fraction,method,hidden_entries,rmse_hidden,relative_rmse_hidden,seconds\n"
                      "random,0.10,lpca,100,0.001,0.01,1\nrandom,0.10,zero,100,0.1,1,0\n"
                      "cones,0.10,lpca,100,0.002,0.02,1\ncones,0.10,zero,100,0.1,1,0\n");
}

TEST(Report, DrawsAndEmbedsTheBenchmarkPlotsAndTheBtfTable) {
  if (!haveMatplotlib()) GTEST_SKIP() << "no matplotlib for /usr/bin/python3";
  test::TempDir dir;
  writeRun(dir.path());
  std::filesystem::path report = writeReport(dir.path());
  std::string html = readFile(report);
  EXPECT_TRUE(std::filesystem::file_size(dir / "report" / "rate_distortion.png") > 1000);
  EXPECT_TRUE(std::filesystem::file_size(dir / "report" / "completion.png") > 1000);
  EXPECT_NE(html.find("rate-distortion of the codecs (rate_distortion.csv)"), std::string::npos);
  EXPECT_NE(html.find("completion: known entries"), std::string::npos);
  // Both plots are embedded (besides the stage-time plot).
  size_t images = 0;
  for (size_t at = html.find("data:image/png;base64,"); at != std::string::npos; at = html.find("data:image/png;base64,", at + 1))
    ++images;
  EXPECT_GE(images, 3u);
  EXPECT_NE(html.find("completed vs truth (entries the measurement misses)"), std::string::npos);
  EXPECT_NE(html.find("of them in texels never seen"), std::string::npos);
  EXPECT_EQ(html.find("of them in texels seen at least once"), std::string::npos);  // not in this run's figures
  EXPECT_NE(html.find("0.0625"), std::string::npos);  // the relative error, from metrics.json
  EXPECT_EQ(html.find("compressed vs truth"), std::string::npos);  // not in this run
}

TEST(Report, CsvsGivenByPathAndRefusedWithoutTheirColumns) {
  if (!haveMatplotlib()) GTEST_SKIP() << "no matplotlib for /usr/bin/python3";
  test::TempDir dir;
  writeRun(dir.path());
  std::filesystem::rename(dir / "bench", dir / "elsewhere");
  ReportOptions options;
  options.completion = dir / "elsewhere" / "completion.csv";
  std::string html = readFile(writeReport(dir.path(), options));
  EXPECT_NE(html.find("completion: known entries"), std::string::npos);
  EXPECT_EQ(html.find("rate-distortion of the codecs"), std::string::npos);  // not found, not given

  writeFileAtomically(dir / "bad.csv", "codec,bytes,ratio\nlpca,1,2\n");
  options.rateDistortion = dir / "bad.csv";
  try {
    writeReport(dir.path(), options);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv: no column 'psnr'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dome::eval
