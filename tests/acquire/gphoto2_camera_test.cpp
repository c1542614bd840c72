// The real libgphoto2, without hardware: its "Directory Browse" driver over a
// disk: port serves a folder as a camera's storage (listing, download and
// delete; no capture), so discovery, open, list and download run through the
// library itself.
#include "dome/acquire/gphoto2_camera.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/image.h"

#include "acquire/acquire_test_support.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

namespace fs = std::filesystem;
using namespace dome;
using namespace dome::acquire;

namespace {

class Gphoto2 : public ::testing::Test {
 protected:
  void SetUp() override {
    // libgphoto2 loads every driver in CAMLIBS and IOLIBS; the tests need only
    // the directory camera driver and the disk port driver, so they get
    // folders holding just those (this also keeps libusb, whose device lists
    // libgphoto2 never frees, out of the sanitizer runs).
    fs::path camlib = fs::path(DOME_GPHOTO2_CAMLIBS) / "directory.so", iolib = fs::path(DOME_GPHOTO2_IOLIBS) / "disk.so";
    if (!fs::exists(camlib) || !fs::exists(iolib))
      GTEST_SKIP() << "libgphoto2's directory or disk driver is not installed (" << camlib << ", " << iolib << ")";
    static const test::TempDir folder;  // removed at exit
    static const fs::path drivers = [&] {
      fs::create_directories(folder.path() / "camlibs");
      fs::create_directories(folder.path() / "iolibs");
      fs::create_symlink(camlib, folder.path() / "camlibs/directory.so");
      fs::create_symlink(iolib, folder.path() / "iolibs/disk.so");
      return folder.path();
    }();
    setenv("CAMLIBS", (drivers / "camlibs").c_str(), 1);
    setenv("IOLIBS", (drivers / "iolibs").c_str(), 1);
    writeImage(dir / "DCIM/100TEST/IMG_0001.jpg", test::pairImage(24, 16, 1, 2), ImageTransfer::Srgb, 8);
    writeImage(dir / "DCIM/100TEST/IMG_0002.jpg", test::pairImage(24, 16, 3, 4), ImageTransfer::Srgb, 8);
    writeImage(dir / "IMG_0003.jpg", test::pairImage(24, 16, 5, 6), ImageTransfer::Srgb, 8);
  }
  test::TempDir dir;
};

// The tests sit in the anonymous namespace with their fixture: in a unity
// batch a test class outside it, derived from a fixture inside, warns
// (-Wsubobject-linkage).
TEST_F(Gphoto2, DetectionRunsWithoutHardware) {
  // Only the disk port driver is loaded and no camera is attached: whatever
  // is found is well formed.
  for (const DetectedCamera& camera : detectCameras()) {
    EXPECT_FALSE(camera.model.empty());
    EXPECT_FALSE(camera.port.empty());
  }
  EXPECT_FALSE(gphoto2Version().empty());
}

TEST_F(Gphoto2, DirectoryBrowseListsAndDownloadsThroughTheLibrary) {
  auto camera = openGphoto2Camera("Directory Browse", "disk:" + dir.path().string());
  EXPECT_FALSE(camera->connected());
  camera->connect();
  ASSERT_TRUE(camera->connected());
  std::vector<CameraFile> files = camera->listFiles("/");
  std::vector<std::string> paths;
  for (const CameraFile& f : files) paths.push_back(f.path());
  std::sort(paths.begin(), paths.end());
  ASSERT_EQ(paths.size(), 3u) << testing::PrintToString(paths);
  EXPECT_EQ(paths[0], "/DCIM/100TEST/IMG_0001.jpg");
  EXPECT_EQ(paths[2], "/IMG_0003.jpg");
  for (const CameraFile& f : files) {
    fs::path onDisk = dir.path() / f.path().substr(1);
    EXPECT_EQ(camera->download(f), readFile(onDisk)) << f.path();
  }
  // Delete from the "card".
  CameraFile third{"/", "IMG_0003.jpg"};
  camera->deleteFile(third);
  EXPECT_FALSE(fs::exists(dir / "IMG_0003.jpg"));
  EXPECT_EQ(camera->listFiles("/").size(), 2u);
  EXPECT_THROW(camera->download(third), DeviceError);
  camera->disconnect();
  EXPECT_FALSE(camera->connected());
  EXPECT_THROW(camera->listFiles("/"), DeviceError);
}

TEST_F(Gphoto2, DriverWithoutCaptureOrConfigSaysSo) {
  auto camera = openGphoto2Camera("Directory Browse", "disk:" + dir.path().string());
  camera->connect();
  EXPECT_EQ(camera->getConfig("iso"), std::nullopt);  // the driver has no such widget
  EXPECT_FALSE(camera->setConfig("iso", "100"));
  EXPECT_EQ(camera->serial(), "");
  EXPECT_THROW(camera->triggerCapture(), DeviceError);  // Directory Browse cannot capture
  EXPECT_THROW(camera->waitForFileAdded(0.05), DeviceError);
}

TEST_F(Gphoto2, UnknownModelOrPortIsADeviceError) {
  EXPECT_THROW(openGphoto2Camera("No Such Camera 3000", "disk:" + dir.path().string())->connect(), DeviceError);
  EXPECT_THROW(openGphoto2Camera("Directory Browse", "nosuchport:42")->connect(), DeviceError);
  DomeCameraEntry entry;
  entry.id = 7;
  entry.serial = "NOT-ATTACHED";
  EXPECT_THROW(openDomeCamera(entry), DeviceError);
  entry.serial.clear();
  entry.port = "disk:" + dir.path().string();
  entry.model = "Directory Browse";
  auto device = openDomeCamera(entry);
  device->connect();
  EXPECT_EQ(device->listFiles("/").size(), 3u);
}

}  // namespace
