#include "dome/acquire/capture_run.h"
#include "dome/acquire/virtual_dome.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include "acquire/acquire_test_support.h"
#include "support/input_error.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <mutex>
#include <set>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace dome;
using namespace dome::acquire;

namespace {

struct Bench {
  test::TempDir dir;
  Rig rig = test::smallDomeRig();
  Capture source = test::writeSourceCapture(dir / "source", rig);
  DomeDescription dome = virtualDomeDescription(rig, "exr", Encoding::Linear);
  fs::path out = dir / "capture";

  CaptureReport run(VirtualDome& virtualDome, CaptureRunOptions options = fastOptions()) {
    return runCapture(dome, [&](const DomeCameraEntry& e) { return virtualDome.open(e.id); }, out, options);
  }
  static CaptureRunOptions fastOptions() {
    CaptureRunOptions o;
    o.retries = 3;
    o.retryDelaySeconds = 0.02;
    o.fileTimeoutSeconds = 0.2;
    return o;
  }
  // Every pair's file equals the source's, byte for byte.
  void expectComplete() {
    for (const Camera& c : rig.cameras)
      for (const Light& l : rig.lights) {
        fs::path path = out / expandImagePattern(captureRig(dome).images.pattern, c.id, l.id);
        ASSERT_TRUE(fs::exists(path)) << path;
        EXPECT_EQ(readFile(path), readFile(source.imagePath(c.id, l.id))) << path;
      }
    ManifestCheck check = checkManifest(out);
    for (const std::string& p : check.problems) ADD_FAILURE() << p;
    EXPECT_EQ(check.entries, rig.cameras.size() * rig.lights.size());
    EXPECT_EQ(check.imagesOnDisk, check.entries);
  }
  size_t pairs() const { return rig.cameras.size() * rig.lights.size(); }
};

}  // namespace

TEST(CaptureRun, FullCaptureEqualsTheSourcePairForPair) {
  Bench b;
  VirtualDome virtualDome(b.rig, imageSourceFromCapture(b.source));
  CaptureReport report = b.run(virtualDome);
  EXPECT_EQ(report.planned, b.pairs());
  EXPECT_EQ(report.captured, b.pairs());
  EXPECT_TRUE(report.missing.empty());
  EXPECT_TRUE(report.downCameras.empty());
  EXPECT_FALSE(report.interrupted);
  b.expectComplete();
  // Each pair exposed and downloaded exactly once; the rig written follows the spec.
  for (const Camera& c : b.rig.cameras)
    for (const Light& l : b.rig.lights) {
      EXPECT_EQ(virtualDome.exposures(c.id, l.id), 1);
      EXPECT_EQ(virtualDome.downloads(c.id, l.id), 1);
    }
  Capture written = readCapture(b.out);
  EXPECT_EQ(written.rig.images.pattern, "images/c{camera:03}/l{light:03}.exr");
  Image image = written.loadImage(3, 5);
  Image expected = test::pairImage(24, 16, 3, 5);
  EXPECT_EQ(image.pixels, expected.pixels);
  // The manifest records serials and settings.
  Manifest manifest(b.out);
  for (const ManifestEntry& e : manifest.entries()) {
    char serial[32];
    std::snprintf(serial, sizeof serial, "VIRTUAL-%03d", e.camera);
    EXPECT_EQ(e.serial, serial);
    EXPECT_EQ(e.settings.at("iso"), "100");
    EXPECT_EQ(e.settings.at("shutterspeed"), "1/125");
  }
  EXPECT_FALSE(fs::exists(b.out / "manifest.journal"));  // compacted into manifest.json
}

TEST(CaptureRun, CameraSettingsFromTheDescriptionAreAppliedAndRecorded) {
  Bench b;
  b.dome.settings = {{"iso", "200"}, {"aperture", "11"}, {"nosuchwidget", "1"}};
  b.dome.cameras[2].settings = {{"iso", "400"}};
  VirtualDome virtualDome(b.rig, imageSourceFromCapture(b.source));
  std::mutex mutex;
  std::vector<std::string> messages;
  CaptureRunOptions options = Bench::fastOptions();
  options.onMessage = [&](const std::string& m) {
    std::lock_guard<std::mutex> lock(mutex);
    messages.push_back(m);
  };
  b.run(virtualDome, options);
  for (const ManifestEntry& e : Manifest(b.out).entries()) {
    EXPECT_EQ(e.settings.at("iso"), e.camera == 2 ? "400" : "200");
    EXPECT_EQ(e.settings.at("aperture"), "11");
  }
  bool warned = false;
  for (const std::string& m : messages) warned |= m.find("nosuchwidget") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(CaptureRun, ShortDisconnectIsRetriedAndNothingIsLost) {
  Bench b;
  VirtualDomeOptions faults;
  faults.faults = {parseVirtualFault("2:disconnect:3:0.05"), parseVirtualFault("5:disconnect:0:0.03")};
  VirtualDome virtualDome(b.rig, imageSourceFromCapture(b.source), faults);
  CaptureReport report = b.run(virtualDome);
  EXPECT_TRUE(report.missing.empty());
  EXPECT_TRUE(report.downCameras.empty());
  b.expectComplete();
  for (const Camera& c : b.rig.cameras)
    for (const Light& l : b.rig.lights) EXPECT_EQ(virtualDome.downloads(c.id, l.id), 1);
}

TEST(CaptureRun, CorruptDownloadIsFetchedAgain) {
  Bench b;
  VirtualDomeOptions faults;
  faults.faults = {parseVirtualFault("1:corrupt:2"), parseVirtualFault("6:corrupt:0")};
  VirtualDome virtualDome(b.rig, imageSourceFromCapture(b.source), faults);
  CaptureReport report = b.run(virtualDome);
  EXPECT_TRUE(report.missing.empty());
  b.expectComplete();
  EXPECT_EQ(virtualDome.exposures(1, b.rig.lights[2].id), 1);  // downloaded again, not exposed again
}

TEST(CaptureRun, LostExposureIsTakenAgainUnderTheSameLight) {
  Bench b;
  VirtualDomeOptions faults;
  faults.faults = {parseVirtualFault("3:timeout:1")};
  VirtualDome virtualDome(b.rig, imageSourceFromCapture(b.source), faults);
  CaptureReport report = b.run(virtualDome);
  EXPECT_TRUE(report.missing.empty());
  b.expectComplete();
  EXPECT_EQ(virtualDome.exposures(3, 1), 2);  // the repeat of light 1 for camera 3
  EXPECT_EQ(virtualDome.exposures(1, 1), 2);  // light 1's own camera fired its flash again
  EXPECT_EQ(virtualDome.exposures(0, 1), 1);  // the others were not exposed again
  for (const Camera& c : b.rig.cameras)
    for (const Light& l : b.rig.lights) EXPECT_EQ(virtualDome.downloads(c.id, l.id), 1);
}

TEST(CaptureRun, CameraDownIsReportedOthersGoOnAndAResumeCompletes) {
  Bench b;
  VirtualDomeOptions faults;
  faults.faults = {parseVirtualFault("4:disconnect:2")};  // for good, from its third exposure
  VirtualDome broken(b.rig, imageSourceFromCapture(b.source), faults);
  CaptureReport first = b.run(broken);
  ASSERT_EQ(first.downCameras.size(), 1u);
  EXPECT_EQ(first.downCameras.begin()->first, 4);
  // Missing: camera 4 from light 2 on (perhaps earlier ones still on its card),
  // and every camera under light 4, camera 4's flash.
  std::set<std::pair<int, int>> missing;
  for (const MissingPair& m : first.missing) EXPECT_TRUE(missing.insert({m.camera, m.light}).second) << "listed twice";
  for (int light = 2; light < 7; ++light) EXPECT_TRUE(missing.count({4, light})) << light;
  for (int camera = 0; camera < 7; ++camera) EXPECT_TRUE(missing.count({camera, 4})) << camera;
  for (const MissingPair& m : first.missing) EXPECT_TRUE(m.camera == 4 || m.light == 4);
  EXPECT_EQ(first.captured + missing.size(), b.pairs());
  ManifestCheck check = checkManifest(b.out);
  EXPECT_TRUE(check.ok());
  EXPECT_EQ(check.entries, first.captured);

  // The camera is fixed; the resume takes exactly the missing pairs.
  VirtualDome fixed(b.rig, imageSourceFromCapture(b.source));
  CaptureReport second = b.run(fixed);
  EXPECT_EQ(second.alreadyDone, first.captured);
  EXPECT_EQ(second.captured, missing.size());
  EXPECT_TRUE(second.missing.empty());
  for (const Camera& c : b.rig.cameras)
    for (const Light& l : b.rig.lights)
      EXPECT_EQ(broken.downloads(c.id, l.id) + fixed.downloads(c.id, l.id), 1) << c.id << " " << l.id;
  b.expectComplete();
}

TEST(CaptureRun, InterruptedRunResumesWithNoPairTwiceAndNoneLost) {
  Bench b;
  CaptureRunOptions options = Bench::fastOptions();
  options.stopAfterPairs = 17;
  VirtualDome first(b.rig, imageSourceFromCapture(b.source));
  CaptureReport report = b.run(first, options);
  EXPECT_TRUE(report.interrupted);
  EXPECT_GE(report.captured, 17u);
  EXPECT_TRUE(fs::exists(b.out / "manifest.journal"));  // as a kill leaves it

  Manifest journalled(b.out);
  std::set<std::pair<int, int>> done;
  for (const ManifestEntry& e : journalled.entries()) done.insert({e.camera, e.light});
  EXPECT_EQ(done.size(), report.captured);
  // What a kill can also leave: an unfinished temporary file, and a complete
  // image renamed into place whose journal line was never written.
  writeFileAtomically(b.out / "images/c000/.l006.partial-1-1.exr", "half an image");
  std::pair<int, int> orphan{-1, -1};
  for (const Camera& c : b.rig.cameras)
    for (const Light& l : b.rig.lights)
      if (orphan.first < 0 && !done.count({c.id, l.id})) orphan = {c.id, l.id};
  fs::path orphanPath = b.out / expandImagePattern(captureRig(b.dome).images.pattern, orphan.first, orphan.second);
  fs::create_directories(orphanPath.parent_path());
  fs::copy_file(b.source.imagePath(orphan.first, orphan.second), orphanPath, fs::copy_options::overwrite_existing);

  VirtualDome second(b.rig, imageSourceFromCapture(b.source));
  CaptureReport resumed = b.run(second);
  EXPECT_EQ(resumed.recovered, 1u);
  EXPECT_EQ(resumed.alreadyDone, done.size() + 1);
  EXPECT_EQ(resumed.captured, b.pairs() - done.size() - 1);
  for (const Camera& c : b.rig.cameras)
    for (const Light& l : b.rig.lights) {
      bool before = done.count({c.id, l.id}) || std::make_pair(c.id, l.id) == orphan;
      EXPECT_EQ(second.downloads(c.id, l.id), before ? 0 : 1) << c.id << " " << l.id;
    }
  b.expectComplete();
  EXPECT_TRUE(Manifest(b.out).entries().size() == b.pairs());
}

TEST(CaptureRun, EveryImageIsHandedToTheCallbackOnce) {
  Bench b;
  VirtualDome virtualDome(b.rig, imageSourceFromCapture(b.source));
  std::mutex mutex;
  std::multiset<std::pair<int, int>> seen;
  CaptureRunOptions options = Bench::fastOptions();
  options.onImage = [&](const CapturedImage& image) {
    EXPECT_TRUE(fs::exists(image.path));
    std::lock_guard<std::mutex> lock(mutex);
    seen.insert({image.camera, image.light});
  };
  b.run(virtualDome, options);
  EXPECT_EQ(seen.size(), b.pairs());
  for (const auto& pair : seen) EXPECT_EQ(seen.count(pair), 1u);
}

TEST(CaptureRun, PlanCountsPairsOrderAndTimeWithoutCameras) {
  Bench b;
  b.dome.timing = {0.1, 0.5, 2.0};
  CapturePlan plan = planCapture(b.dome, nullptr);
  EXPECT_EQ(plan.totalPairs, b.pairs());
  EXPECT_EQ(plan.remainingPairs, b.pairs());
  ASSERT_EQ(plan.rounds.size(), b.rig.lights.size());
  for (size_t i = 0; i < plan.rounds.size(); ++i) {
    EXPECT_EQ(plan.rounds[i].light, b.rig.lights[i].id);
    EXPECT_EQ(plan.rounds[i].flashCamera, b.rig.lights[i].id);  // co-located flashes
    EXPECT_EQ(plan.rounds[i].cameras.size(), b.rig.cameras.size());
  }
  EXPECT_NEAR(plan.expectedSeconds, 7 * 2.6, 1e-9);
  // Restricted to two lights.
  CapturePlan two = planCapture(b.dome, nullptr, {5, 2});
  ASSERT_EQ(two.rounds.size(), 2u);
  EXPECT_EQ(two.rounds[0].light, 5);
  EXPECT_THROW(planCapture(b.dome, nullptr, {99}), InputError);
}

TEST(CaptureRun, RefusesToResumeIntoAnotherRigsFolder) {
  Bench b;
  Rig other = b.rig;
  other.cameras.pop_back();
  writeRig(b.out, other);
  VirtualDome virtualDome(b.rig, imageSourceFromCapture(b.source));
  EXPECT_THROW(b.run(virtualDome), InputError);
}

// Two runs on one folder would both take every pair: the second is refused
// while the first holds the folder, and runs once it is free.
TEST(CaptureRun, ASecondRunOnTheSameFolderIsRefusedWhileOneRuns) {
  Bench b;
  fs::create_directories(b.out);
  const int held = ::open(b.out.c_str(), O_RDONLY | O_DIRECTORY);
  ASSERT_GE(held, 0);
  ASSERT_EQ(::flock(held, LOCK_EX | LOCK_NB), 0);  // what a running capture holds
  VirtualDome virtualDome(b.rig, imageSourceFromCapture(b.source));
  const std::string message = test::inputErrorOf([&] { b.run(virtualDome); });
  EXPECT_NE(message.find("another capture is running"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(b.out / "rig.json"));  // refused before it wrote anything
  ::close(held);
  b.run(virtualDome);
  b.expectComplete();
}
