// A tiny end-to-end run of `dome demo` (every stage as a process) whose
// metrics must fall within bounds justified below.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>

#include "support/temp_dir.h"

namespace {
const nlohmann::json* step(const nlohmann::json& metrics, const std::string& name) {
  for (const auto& s : metrics["steps"])
    if (s["name"] == name) return &s["output"];
  return nullptr;
}
}  // namespace

TEST(Demo, TinyPipelineRunsEveryStageWithinBounds) {
  dome::test::TempDir dir;
  std::string command = std::string(DOME_DEMO_EXE) + " demo -q --small -o " + (dir / "run").string() +
                        " --rings 6 --width 64 --height 48 --hull-resolution 64 --hull-faces 6000 --atlas 64"
                        " --layout-rings 3 -k 2 -c 4 --spp 8 --render-width 96 --render-height 72 > " +
                        (dir / "summary.txt").string();
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream in(dir / "run" / "metrics.json");
  nlohmann::json metrics = nlohmann::json::parse(in);
  ASSERT_TRUE(std::filesystem::exists(dir / "run" / "report.html"));

  // Geometry. The echinite is 90 mm wide; a 64^3 grid has ~1.4 mm voxels. A
  // visual hull contains the object, so the hull-to-truth distance (accuracy)
  // measures how much the six rings' silhouettes fail to carve away (the dent,
  // the creases between tubercles, the underside no camera sees): a few
  // millimetres, far below the object's size.
  const nlohmann::json* geom = step(metrics, "geometry");
  ASSERT_TRUE(geom && geom->is_object());
  EXPECT_LT((*geom)["accuracy"]["mean"].get<double>(), 0.006);
  // Completeness is over the ground truth the cameras see: the hull hugs it to about a voxel.
  EXPECT_LT((*geom)["completeness"]["mean"].get<double>(), 0.004);
  EXPECT_GT((*geom)["volume_iou"]["iou"].get<double>(), 0.7);

  // BTF: some entries are hidden (tilted texels leave the dome's coverage,
  // occlusion), never all; completion fills them. With common directions up
  // to 23.5 degrees and cameras up to 45, texels tilted less than about 20
  // degrees (the echinite's top) are complete: on a 64 x 64 atlas about 20
  // to 30 of them (the count moves with the lumps of a 64^3 hull's top),
  // more than the k (c + 1) = 10 that LPCA with 2 clusters of 4 components needs.
  const nlohmann::json* fit = step(metrics, "btf-fit");
  ASSERT_TRUE(fit && fit->is_object());
  double missing = (*fit)["measurement"]["missing_fraction"].get<double>();
  EXPECT_GT(missing, 0.0);
  EXPECT_LT(missing, 0.99);
  EXPECT_GT((*fit)["measurement"]["complete_texels"].get<double>(), 10);

  // Per-stage BTF error against the ground-truth BTF (eval btf). Completion
  // never changes a present entry, so the completed BTF's error on them is the
  // measured one exactly, and the present and missing entries partition all.
  const nlohmann::json* e = step(metrics, "btf-error");
  ASSERT_TRUE(e && e->is_object());
  const auto& measured = (*e)["measured_vs_truth"];
  EXPECT_EQ((*e)["completed_vs_truth_present"]["rmse"].get<double>(), measured["rmse"].get<double>());
  EXPECT_EQ(measured["entries"].get<size_t>() + (*e)["completed_vs_truth_missing"]["entries"].get<size_t>(),
            (*e)["completed_vs_truth"]["entries"].get<size_t>());
  EXPECT_GT((*e)["completed_vs_truth_missing"]["entries"].get<size_t>(), 0u);
  // A measurement unrelated to the truth (or none: zeros) has relative error
  // about 1 or more; the hull lies ~1.3 mm off the truth at this size (the
  // leather's grain cells are 1.6 mm, so parallax mixes neighbouring cells)
  // and its texel normals are a 64^3 hull's: measured 0.35, bound 0.6. The
  // mean must be kept (no lost or invented energy): within 25% (measured 3%).
  EXPECT_LT(measured["relative_error"].get<double>(), 0.6);
  EXPECT_NEAR(measured["mean_test"].get<double>() / measured["mean_reference"].get<double>(), 1.0, 0.25);
  // LPCA with 2 clusters of 4 components against what it compressed: measured 0.20.
  EXPECT_LT((*e)["compressed_vs_measured"]["relative_error"].get<double>(), 0.4);
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "btf" / "truth.btf" / "header.json"));
  // The error-coloured hull, path traced.
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "renders" / "hull_error.png"));

  // Renders of the reconstruction against the ground truth from a novel view:
  // the hull's shape differs from the object's, so only a loose agreement is
  // guaranteed, but it must be far better than an unrelated image (whose
  // SSIM on the object is near 0): SSIM > 0.25 and mean CIEDE2000 < 20 on
  // the object's pixels (measured 0.30-0.32 and 10-11 at this tiny size,
  // where a 64^3 hull's lumps dominate; the default demo does better).
  const nlohmann::json* image = step(metrics, "image-sky");
  ASSERT_TRUE(image && image->is_object());
  EXPECT_GT((*image)["ssim"].get<double>(), 0.25);
  EXPECT_LT((*image)["delta_e2000_mean"].get<double>(), 20.0);
  // The noise floor: the truth against itself with the next seed differs
  // (the seed reaches the renderer) by noise only, so it agrees far better
  // than the reconstruction does.
  const nlohmann::json* noise = step(metrics, "noise-sky");
  ASSERT_TRUE(noise && noise->is_object());
  EXPECT_GT((*noise)["rel_mse"].get<double>(), 0.0);
  EXPECT_GT((*noise)["ssim"].get<double>(), (*image)["ssim"].get<double>());
  EXPECT_GT((*noise)["psnr_srgb"].get<double>(), (*image)["psnr_srgb"].get<double>());
}
