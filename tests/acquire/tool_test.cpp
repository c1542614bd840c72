// The dome-acquire tool as a user runs it: plan, capture against the virtual
// dome killed for real (SIGKILL) and resumed, verify, exit codes.
#include "dome/acquire/capture_run.h"
#include "dome/acquire/correction.h"
#include "dome/acquire/manifest.h"
#include "dome/datasets/atomic_file.h"

#include "acquire/acquire_test_support.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace dome;
using namespace dome::acquire;

namespace {

// Run the tool with arguments; return its exit code and stdout.
int runTool(const std::vector<std::string>& args, std::string* out = nullptr) {
  std::string command = DOME_ACQUIRE_TOOL;
  for (const std::string& a : args) command += " '" + a + "'";
  command += " 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  std::string text;
  char buffer[4096];
  while (size_t n = fread(buffer, 1, sizeof buffer, pipe)) text.append(buffer, n);
  int status = pclose(pipe);
  if (out) *out = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

size_t lineCount(const fs::path& file) {
  std::ifstream in(file);
  size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n;
}

}  // namespace

TEST(AcquireTool, PlanPrintsPairsOrderAndTime) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig();
  test::writeSourceCapture(dir / "source", rig);
  std::string out;
  ASSERT_EQ(runTool({"--json", "plan", "--virtual", (dir / "source").string(), "--virtual-exposure", "0.5",
                     "--virtual-download", "2"}, &out), 0);
  nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["pairs"], 49);
  EXPECT_EQ(j["remaining"], 49);
  EXPECT_EQ(j["rounds"].size(), 7u);
  EXPECT_EQ(j["rounds"][3]["flash_camera"], 3);
  EXPECT_NEAR(j["expected_seconds"].get<double>(), 7 * 2.5, 1e-9);
  EXPECT_FALSE(fs::exists(dir / "capture"));
}

TEST(AcquireTool, CaptureKilledForRealResumesWithNoPairLostOrDuplicated) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig();
  Capture source = test::writeSourceCapture(dir / "source", rig);
  fs::path out = dir / "capture";
  pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::freopen("/dev/null", "w", stderr);
    std::freopen("/dev/null", "w", stdout);
    execl(DOME_ACQUIRE_TOOL, DOME_ACQUIRE_TOOL, "--quiet", "capture", out.c_str(), "--virtual", source.folder.c_str(),
          "--virtual-exposure", "0.05", "--virtual-download", "0.01", static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it once a dozen images are journalled, well before the end (7 lights x 50 ms exposures at least).
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (lineCount(out / "manifest.journal") < 12 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the capture ended before it could be killed";
  EXPECT_FALSE(fs::exists(out / "manifest.json"));  // never compacted
  size_t before = Manifest(out).size();
  EXPECT_GE(before, 12u);
  EXPECT_LT(before, 49u);

  std::string report;
  ASSERT_EQ(runTool({"--json", "capture", out.string(), "--virtual", source.folder.string()}, &report), 0);
  nlohmann::json j = nlohmann::json::parse(report);
  EXPECT_EQ(j["already_done"].get<size_t>() + j["captured"].get<size_t>(), 49u);
  EXPECT_GE(j["already_done"].get<size_t>(), before);
  EXPECT_TRUE(j["missing"].empty());
  for (const Camera& c : rig.cameras)
    for (const Light& l : rig.lights)
      EXPECT_EQ(readFile(out / expandImagePattern("images/c{camera:03}/l{light:03}.exr", c.id, l.id)),
                readFile(source.imagePath(c.id, l.id)));
  EXPECT_EQ(runTool({"verify", out.string()}), 0);
  ManifestCheck check = checkManifest(out);
  EXPECT_TRUE(check.ok());
  EXPECT_EQ(check.entries, 49u);
  EXPECT_EQ(check.imagesOnDisk, 49u);
}

TEST(AcquireTool, FaultsAndCorrectionFromTheCommandLine) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig();
  Capture source = test::writeSourceCapture(dir / "source", rig);
  std::string report;
  // Camera 6 gone for good from its first exposure: reported, its pairs and its light missing, exit 1.
  int code = runTool({"--json", "-j", "2", "capture", (dir / "capture").string(), "--virtual", source.folder.string(),
                      "--fault", "6:disconnect:0", "--fault", "2:corrupt:1", "--retry-delay", "0.01",
                      "--correct", (dir / "corrected").string()}, &report);
  EXPECT_EQ(code, 1);
  nlohmann::json j = nlohmann::json::parse(report);
  EXPECT_TRUE(j["down_cameras"].contains("6"));
  EXPECT_EQ(j["missing"].size(), 7u + 6u);  // camera 6 under every light, every other camera under light 6
  EXPECT_EQ(j["captured"], 36);
  Capture corrected = readCapture(dir / "corrected");
  EXPECT_TRUE(corrected.hasImage(2, 1));
  EXPECT_FALSE(corrected.hasImage(6, 0));
  // Linear EXR source, no distortion, identity colour: correction divides by
  // the exposure the virtual cameras report (1/125 s, ISO 100, f/8).
  const double exposure = (1.0 / 125) / 64;
  Image a = corrected.loadImage(2, 1), b = source.loadImage(2, 1);
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  for (size_t i = 0; i < a.pixels.size(); ++i) EXPECT_NEAR(a.pixels[i], b.pixels[i] / exposure, 1e-3 * b.pixels[i] / exposure);
}

TEST(AcquireTool, CorrectionBesideTheCaptureTakesTheJpegPath) {
  // What a dome delivers: sRGB JPEGs from distorting lenses. The images
  // corrected while the capture runs (TurboJPEG decode, vector resampler,
  // streamed EXR) equal the reference correction of the same files.
  test::TempDir dir;
  Rig rig = test::smallDomeRig(48, 32);
  for (Camera& c : rig.cameras) c.distortion = {-0.15, 0.03, 0.001, -0.0005, 0.0};
  rig.images.pattern = "images/c{camera:03}/l{light:03}.jpg";
  rig.images.encoding = Encoding::Srgb;
  writeRig(dir / "source", rig);
  Capture source{dir / "source", rig};
  for (const Camera& c : rig.cameras)
    for (const Light& l : rig.lights) {
      Image image(c.width, c.height);
      for (int y = 0; y < c.height; ++y)
        for (int x = 0; x < c.width; ++x)
          for (int ch = 0; ch < 3; ++ch)
            image.at(x, y)[ch] = 0.2f + 0.5f * float((x * (ch + 1) + 3 * y + 5 * c.id + 7 * l.id) % 23) / 23.f;
      writeImage(source.imagePath(c.id, l.id), image, ImageTransfer::Linear, 8);  // stored values as given
    }
  std::string report;
  ASSERT_EQ(runTool({"--json", "-j", "2", "capture", (dir / "capture").string(), "--virtual", source.folder.string(),
                     "--correct", (dir / "corrected").string()}, &report), 0);
  Capture corrected = readCapture(dir / "corrected");
  const double exposure = (1.0 / 125) / 64;  // the virtual cameras' 1/125 s, ISO 100, f/8
  for (const Camera& c : rig.cameras)
    for (const Light& l : rig.lights) {
      CameraCorrection k;
      k.camera = c;
      k.linearisation = Linearisation::Srgb;
      Image expected = correctImage(readEncodedImage(source.imagePath(c.id, l.id)), k, exposure);
      Image written = readImage(corrected.imagePath(c.id, l.id));
      ASSERT_EQ(written.pixels.size(), expected.pixels.size());
      double worst = 0;
      for (size_t i = 0; i < expected.pixels.size(); ++i)
        worst = std::max(worst, double(std::abs(written.pixels[i] - expected.pixels[i]) / std::max(1e-3f, std::abs(expected.pixels[i]))));
      EXPECT_LT(worst, 1e-3) << "camera " << c.id << " light " << l.id;
    }
}

TEST(AcquireTool, BadInputExitsWithCodeTwo) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig();
  test::writeSourceCapture(dir / "source", rig);
  EXPECT_EQ(runTool({"capture", (dir / "c").string()}), 2);  // neither --dome nor --virtual
  EXPECT_EQ(runTool({"capture", (dir / "c").string(), "--virtual", (dir / "source").string(), "--fault", "x"}), 2);
  EXPECT_EQ(runTool({"capture", (dir / "c").string(), "--dome", (dir / "nosuch.json").string()}), 2);
  EXPECT_EQ(runTool({"verify", (dir / "source").string()}), 2);  // images, no manifest
  EXPECT_EQ(runTool({"ingest", (dir / "source").string(), (dir / "i").string()}), 2);  // no rig given
  EXPECT_EQ(runTool({"--help"}), 0);
}
