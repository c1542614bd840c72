// dome-eval end to end: the executable on files, its JSON and its outputs.
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/capture.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/image.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/shapes.h"
#include "dome/eval/color_map.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

namespace dome::eval {
namespace {

namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out;
};

Result run(const std::string& args) {
  Result r;
  FILE* pipe = popen((std::string(DOME_EVAL_TOOL) + " " + args + " 2>/dev/null").c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) r.out.append(buffer, n);
  int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(EvalTool, GeomOnConcentricSpheresWithColouredOutputs) {
  test::TempDir dir;
  writePly(dir / "rec.ply", makeIcosphere(1.05, 3));
  writePly(dir / "gt.ply", makeIcosphere(1.0, 3));
  Result r = run("geom " + (dir / "rec.ply").string() + " " + (dir / "gt.ply").string() +
                 " --samples 4000 --tau 0.1 --iou-resolution 32 --json -q --colored-out " + (dir / "c.ply").string() +
                 " --colored-gt-out " + (dir / "g.ply").string() + " --color-max 0.1");
  ASSERT_EQ(r.code, 0) << r.out;
  nlohmann::json json = nlohmann::json::parse(r.out);
  EXPECT_NEAR(json["chamfer_l1"].get<double>(), 0.05, 0.01);
  EXPECT_EQ(json["f_score"].get<double>(), 1.0);
  EXPECT_EQ(json["accuracy"]["count"].get<int>(), 4000);
  EXPECT_GT(json["volume_iou"]["iou"].get<double>(), 0.8);
  EXPECT_EQ(json["colored_reconstruction"]["range"][1].get<double>(), 0.1);
  // Every vertex of the outer sphere is 0.05 from the inner one's vertices (~half the map).
  TriangleMesh colored = readMesh(dir / "c.ply");
  ASSERT_EQ(colored.colors.size(), colored.positions.size());
  for (const Eigen::Vector3f& c : colored.colors) EXPECT_LT((c - viridis(0.5)).norm(), 0.03);
  EXPECT_EQ(readMesh(dir / "g.ply").colors.size(), readMesh(dir / "gt.ply").positions.size());

  // Same seed, same figures; the text form prints the same numbers.
  Result again = run("geom " + (dir / "rec.ply").string() + " " + (dir / "gt.ply").string() +
                     " --samples 4000 --tau 0.1 --iou-resolution 32 --json -q -j 1");
  nlohmann::json second = nlohmann::json::parse(again.out);
  EXPECT_EQ(second["accuracy"].dump(), json["accuracy"].dump());
  Result text = run("geom " + (dir / "rec.ply").string() + " " + (dir / "gt.ply").string() + " -n 1000 -q");
  EXPECT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("f-score"), std::string::npos);
}

TEST(EvalTool, GeomWithAnObservabilityRig) {
  test::TempDir dir;
  writePly(dir / "gt.ply", makeIcosphere(0.05, 3));
  DomeRigSpec spec;
  spec.directions = bonnDomeDirections(3);
  spec.width = 64;
  spec.height = 48;
  spec.focalPx = 120;
  writeRig(dir.path(), buildDomeRig(spec));
  Result r = run("geom " + (dir / "gt.ply").string() + " " + (dir / "gt.ply").string() + " --rig " +
                 dir.path().string() + " -n 2000 --iou-resolution 0 --json -q");
  ASSERT_EQ(r.code, 0);
  nlohmann::json json = nlohmann::json::parse(r.out);
  EXPECT_TRUE(json["observability_mask"].get<bool>());
  const int observed = json["ground_truth_samples_observed"].get<int>();
  EXPECT_GT(observed, 200);
  EXPECT_LT(observed, 2000);  // the underside is never seen
  EXPECT_FALSE(json.contains("volume_iou"));
}

TEST(EvalTool, ImageWithMaskAndErrorMap) {
  test::TempDir dir;
  Image ref(32, 24, 0.25f), test = ref;
  for (int y = 0; y < 24; ++y)
    for (int x = 16; x < 32; ++x) test.at(x, y)[0] = 0.5f;
  writeExr(dir / "ref.exr", ref, {false, "zip"});
  writeExr(dir / "test.exr", test, {false, "zip"});
  Image mask(32, 24, 0.f);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 16; ++x) mask.at(x, y)[0] = mask.at(x, y)[1] = mask.at(x, y)[2] = 1.f;
  writePngSrgb(dir / "mask.png", mask);

  Result whole = run("image " + (dir / "test.exr").string() + " " + (dir / "ref.exr").string() + " --json --peak 0.5 --error-map " +
                     (dir / "map.png").string() + " --map-metric abs");
  ASSERT_EQ(whole.code, 0) << whole.out;
  nlohmann::json json = nlohmann::json::parse(whole.out);
  // Half the pixels differ by 0.25 in one channel of three.
  EXPECT_NEAR(json["mse"].get<double>(), 0.5 * 0.0625 / 3, 1e-7);
  EXPECT_NEAR(json["psnr_linear"].get<double>(), 10 * std::log10(0.25 / (0.5 * 0.0625 / 3)), 1e-4);
  EXPECT_EQ(json["error_map"]["metric"], "abs");
  Image map = readImage(dir / "map.png");
  EXPECT_EQ(map.width, 32);
  EXPECT_EQ(map.height, 24);

  Result masked = run("image " + (dir / "test.exr").string() + " " + (dir / "ref.exr").string() + " --json --mask " +
                      (dir / "mask.png").string());
  ASSERT_EQ(masked.code, 0);
  nlohmann::json m = nlohmann::json::parse(masked.out);
  EXPECT_EQ(m["pixels"].get<int>(), 16 * 24);
  EXPECT_EQ(m["mse"].get<double>(), 0.0);
  EXPECT_TRUE(m["psnr_linear"].is_null());
}

TEST(EvalTool, BadInputExitsWithTwo) {
  test::TempDir dir;
  writePly(dir / "gt.ply", makeIcosphere(1.0, 1));
  writeFileAtomically(dir / "broken.ply", "ply\nformat nonsense\n");
  EXPECT_EQ(run("geom " + (dir / "missing.ply").string() + " " + (dir / "gt.ply").string()).code, 2);
  EXPECT_EQ(run("geom " + (dir / "broken.ply").string() + " " + (dir / "gt.ply").string() + " -q").code, 2);
  writeExr(dir / "a.exr", Image(16, 16, 0.f));
  writeExr(dir / "b.exr", Image(16, 17, 0.f));
  EXPECT_EQ(run("image " + (dir / "a.exr").string() + " " + (dir / "b.exr").string()).code, 2);
  EXPECT_EQ(run("image " + (dir / "a.exr").string() + " " + (dir / "a.exr").string() + " --map-metric nope").code, 2);
  EXPECT_EQ(run("").code, 2);  // a subcommand is required
}

TEST(EvalTool, GeomRefusesAMeshWithoutAreaNamingIt) {
  test::TempDir dir;
  writePly(dir / "gt.ply", makeIcosphere(1.0, 1));
  TriangleMesh flat;  // three collinear points: a face of zero area
  flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  writePly(dir / "flat.ply", flat);
  fs::path err = dir / "stderr.txt";
  int status = std::system((std::string(DOME_EVAL_TOOL) + " geom " + (dir / "flat.ply").string() + " " +
                            (dir / "gt.ply").string() + " -q 2>" + err.string()).c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2);
  std::ifstream in(err);
  std::string message((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(message.find("flat.ply"), std::string::npos) << message;
  EXPECT_NE(message.find("no surface area"), std::string::npos) << message;
}

}  // namespace
}  // namespace dome::eval
