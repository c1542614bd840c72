#include "dome/recon/carve_gl.h"
#include "dome/recon/silhouette.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/mesh_check.h"
#include "dome/recon/voxel_grid.h"
#include "recon/synthetic.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

int runReconTool(int argc, char** argv);

namespace dome::recon {
namespace {

int run(std::vector<std::string> args) {
  args.insert(args.begin(), "dome-recon");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return runReconTool(int(argv.size()), argv.data());
}

class ReconTool : public ::testing::Test {
 protected:
  void SetUp() override {
    rig_ = test::smallDomeRig(4, 96, 72, 150);
    test::writeFlashCapture(dir_ / "capture", rig_, makeIcosphere(0.1, 3, Eigen::Vector3d(0, 0, 0.1)));
  }
  test::TempDir dir_;
  Rig rig_;
};

TEST_F(ReconTool, HullWritesAWatertightMeshAndDebugOutputs) {
  std::string out = (dir_ / "hull.ply").string();
  ASSERT_EQ(run({"hull", (dir_ / "capture").string(), "--out", out, "--resolution", "40", "--masks-out",
                 (dir_ / "masks").string(), "--occupancy-out", (dir_ / "hull.occ").string(), "--smooth", "2",
                 "--faces", "1500", "-q", "--json"}),
            0);
  TriangleMesh mesh = readMesh(out);
  MeshReport r = checkMesh(mesh);
  EXPECT_TRUE(r.watertight()) << r.summary();
  EXPECT_LE(mesh.triangleCount(), 1500u);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "masks" / "c000.png"));
  Occupancy occ = readOccupancy(dir_ / "hull.occ");
  EXPECT_GT(occ.insideCount(), 100u);
  EXPECT_EQ(occ.grid.dims.maxCoeff(), 40);
}

TEST_F(ReconTool, CarveThenMeshEqualsHull) {
  std::string occ = (dir_ / "a.occ").string();
  ASSERT_EQ(run({"carve", (dir_ / "capture").string(), "--out", occ, "--resolution", "32", "-q"}), 0);
  ASSERT_EQ(run({"mesh", (dir_ / "capture").string(), "--occupancy", occ, "--out", (dir_ / "a.ply").string(), "-q"}), 0);
  ASSERT_EQ(run({"hull", (dir_ / "capture").string(), "--out", (dir_ / "b.ply").string(), "--resolution", "32", "-q"}), 0);
  TriangleMesh a = readMesh(dir_ / "a.ply"), b = readMesh(dir_ / "b.ply");
  EXPECT_EQ(a.triangleCount(), b.triangleCount());
  EXPECT_EQ(a.vertexCount(), b.vertexCount());
  // `hull` refines with the carver's view sets, `mesh` classifies the views
  // itself: the same file, byte for byte.
  EXPECT_EQ(readFile(dir_ / "a.ply"), readFile(dir_ / "b.ply"));
}

TEST_F(ReconTool, GlCarverGivesTheSameOccupancy) {
  std::string cpu = (dir_ / "cpu.occ").string(), gl = (dir_ / "gl.occ").string();
  ASSERT_EQ(run({"carve", (dir_ / "capture").string(), "--out", cpu, "--resolution", "32", "-q"}), 0);
  ASSERT_EQ(run({"carve", (dir_ / "capture").string(), "--out", gl, "--resolution", "32", "--carver", "gl", "-q"}), 0);
  EXPECT_EQ(readOccupancy(cpu).inside, readOccupancy(gl).inside);
  if (!eglDevices().empty()) {  // the EGL device platform, forced (Mesa's software device without a GPU)
    std::string device = (dir_ / "device.occ").string();
    ASSERT_EQ(run({"carve", (dir_ / "capture").string(), "--out", device, "--resolution", "32", "--carver", "gl",
                   "--gl-platform", "device", "-q"}),
              0);
    EXPECT_EQ(readOccupancy(cpu).inside, readOccupancy(device).inside);
  }
  EXPECT_EQ(run({"carve", (dir_ / "capture").string(), "--out", gl, "--carver", "gl", "--gl-platform", "gpu", "-q"}), 2);
}

TEST_F(ReconTool, SilhouettesCommandWritesEveryMask) {
  ASSERT_EQ(run({"silhouettes", (dir_ / "capture").string(), "--out", (dir_ / "m").string(), "-q"}), 0);
  for (const Camera& c : rig_.cameras) EXPECT_TRUE(std::filesystem::exists(maskPath(dir_ / "m", c.id)));
}

TEST_F(ReconTool, ThresholdsAreReportedPerCameraAndInSummary) {
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  ASSERT_EQ(run({"silhouettes", (dir_ / "capture").string(), "--out", (dir_ / "m").string(), "--json"}), 0);
  std::string out = testing::internal::GetCapturedStdout(), err = testing::internal::GetCapturedStderr();
  nlohmann::json report = nlohmann::json::parse(out);
  const nlohmann::json& t = report.at("thresholds");
  ASSERT_EQ(t.at("cameras").size(), rig_.cameras.size());
  for (const nlohmann::json& c : t.at("cameras")) {
    EXPECT_EQ(c.at("method"), "noise");
    EXPECT_EQ(c.at("lights"), 1);  // a diagonal capture
    EXPECT_GE(c.at("threshold").get<double>(), c.at("level").get<double>());
  }
  EXPECT_LE(t.at("min").at("threshold").get<double>(), t.at("median").get<double>());
  EXPECT_LE(t.at("median").get<double>(), t.at("max").at("threshold").get<double>());
  EXPECT_FALSE(t.at("holder").at("present").get<bool>());
  EXPECT_NE(err.find("dome-recon: thresholds (noise, 1 light per camera): min "), std::string::npos) << err;
  // The old method by name, and a fixed threshold; --quiet leaves stderr empty.
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  ASSERT_EQ(run({"carve", (dir_ / "capture").string(), "--out", (dir_ / "a.occ").string(), "--resolution", "24",
                 "--threshold-method", "otsu-log", "--json", "-q"}),
            0);
  report = nlohmann::json::parse(testing::internal::GetCapturedStdout());
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(report.at("thresholds").at("cameras").at(0).at("method"), "otsu-log");
  testing::internal::CaptureStdout();
  ASSERT_EQ(run({"hull", (dir_ / "capture").string(), "--out", (dir_ / "h.ply").string(), "--resolution", "24",
                 "--threshold", "0.01", "--json", "-q"}),
            0);
  report = nlohmann::json::parse(testing::internal::GetCapturedStdout());
  EXPECT_EQ(report.at("thresholds").at("cameras").at(0).at("method"), "fixed");
  EXPECT_EQ(report.at("thresholds").at("median").get<double>(), 0.01);
}

TEST_F(ReconTool, DarkFramesAreSubtracted) {
  // A black level of 0.02 in every image: with the dark frame in
  // CAPTURE/darks the masks are those of the clean capture; a dark frame of
  // the wrong size is bad input naming its file.
  Capture capture = readCapture(dir_ / "capture");
  ASSERT_EQ(run({"silhouettes", (dir_ / "capture").string(), "--out", (dir_ / "clean").string(), "-q"}), 0);
  for (const Camera& c : rig_.cameras) {
    Image image = capture.loadImage(c.id, *c.flash);
    for (float& v : image.pixels) v += 0.02f;
    writeExr(capture.imagePath(c.id, *c.flash), image);
  }
  std::filesystem::create_directories(dir_ / "capture" / "darks");
  writeExr(dir_ / "capture" / "darks" / "dark.exr", Image(96, 72, 0.02f));
  testing::internal::CaptureStdout();
  ASSERT_EQ(run({"silhouettes", (dir_ / "capture").string(), "--out", (dir_ / "dark").string(), "--json", "-q"}), 0);
  nlohmann::json report = nlohmann::json::parse(testing::internal::GetCapturedStdout());
  EXPECT_TRUE(report.at("thresholds").at("cameras").at(0).at("darkFrame").get<bool>());
  for (const Camera& c : rig_.cameras)
    EXPECT_EQ(readMask(maskPath(dir_ / "dark", c.id)).pixels, readMask(maskPath(dir_ / "clean", c.id)).pixels)
        << "camera " << c.id;
  writeExr(dir_ / "capture" / "darks" / "c002.exr", Image(10, 10, 0.02f));
  testing::internal::CaptureStderr();
  EXPECT_EQ(run({"silhouettes", (dir_ / "capture").string(), "--out", (dir_ / "bad").string(), "-q"}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("c002.exr: dark frame is 10x10 but camera 2 is 96x72"),
            std::string::npos);
  // Without it (--no-dark), the black level is measured as the backdrop's.
  ASSERT_EQ(run({"silhouettes", (dir_ / "capture").string(), "--out", (dir_ / "level").string(), "--no-dark", "-q"}), 0);
  for (const Camera& c : rig_.cameras)
    EXPECT_EQ(readMask(maskPath(dir_ / "level", c.id)).pixels, readMask(maskPath(dir_ / "clean", c.id)).pixels)
        << "camera " << c.id;
}

TEST_F(ReconTool, BadInputExitsWithTwo) {
  EXPECT_EQ(run({"hull", (dir_ / "missing").string(), "--out", (dir_ / "x.ply").string(), "-q"}), 2);
  EXPECT_EQ(run({"hull", (dir_ / "capture").string(), "--out", (dir_ / "x.ply").string(), "--box", "0", "0", "0", "0",
                 "1", "1", "-q"}),
            2);
  EXPECT_EQ(run({"mesh", (dir_ / "capture").string(), "--occupancy", (dir_ / "capture" / "rig.json").string(), "--out",
                 (dir_ / "x.ply").string(), "-q"}),
            2);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "x.ply"));
  // A numeric option out of its range: exit 2 and a message that names the
  // option and the value, in plain words.
  testing::internal::CaptureStderr();
  EXPECT_EQ(run({"hull", (dir_ / "capture").string(), "--out", (dir_ / "x.ply").string(), "--smooth=-1", "-q"}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--smooth: must not be negative, got -1"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run({"hull", (dir_ / "capture").string(), "--out", (dir_ / "x.ply").string(), "--close=many", "-q"}), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--close"), std::string::npos);
  EXPECT_EQ(run({"hull", (dir_ / "capture").string(), "--out", (dir_ / "x.ply").string(), "--threshold-method", "mean",
                 "-q"}),
            2);
  EXPECT_EQ(run({"hull", (dir_ / "capture").string(), "--out", (dir_ / "x.ply").string(), "--dark",
                 (dir_ / "nowhere").string(), "-q"}),
            2);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "x.ply"));
}

}  // namespace
}  // namespace dome::recon
