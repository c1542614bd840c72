#include "dome/acquire/virtual_dome.h"
#include "dome/acquire/image_check.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include "acquire/acquire_test_support.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

using namespace dome;
using namespace dome::acquire;

TEST(VirtualDome, ExposureShowsTheArmedFlashesLight) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig();
  Capture source = test::writeSourceCapture(dir / "source", rig);
  VirtualDome dome(rig, imageSourceFromCapture(source));
  auto camera2 = dome.open(2), camera5 = dome.open(5);
  camera2->connect();
  camera5->connect();
  EXPECT_EQ(camera2->serial(), "VIRTUAL-002");
  EXPECT_EQ(camera5->port(), "virtual:5");
  ASSERT_TRUE(camera5->setConfig("flashmode", "On"));
  ASSERT_TRUE(camera2->setConfig("flashmode", "Off"));
  camera2->triggerCapture();
  CameraFile file = camera2->waitForFileAdded(1.0);
  EXPECT_EQ(camera2->download(file), readFile(source.imagePath(2, 5)));
  EXPECT_EQ(camera2->listFiles("/").size(), 1u);
  camera2->deleteFile(file);
  EXPECT_TRUE(camera2->listFiles("/").empty());
  EXPECT_EQ(dome.exposures(2, 5), 1);
  EXPECT_EQ(dome.downloads(2, 5), 1);
  // Two flashes armed: no single light to show.
  camera2->setConfig("flashmode", "On");
  EXPECT_THROW(camera2->triggerCapture(), DeviceError);
  EXPECT_FALSE(camera2->setConfig("nosuchwidget", "1"));
  EXPECT_FALSE(camera2->getConfig("nosuchwidget"));
  EXPECT_THROW(camera2->setConfig("flashmode", "Maybe"), DeviceError);
}

TEST(VirtualDome, FaultsStrikeAtTheirExposure) {
  test::TempDir dir;
  Rig rig = test::smallDomeRig();
  Capture source = test::writeSourceCapture(dir / "source", rig);
  VirtualDomeOptions options;
  options.faults = {parseVirtualFault("0:timeout:0"), parseVirtualFault("0:corrupt:1"),
                    parseVirtualFault("0:disconnect:2:0.05")};
  VirtualDome dome(rig, imageSourceFromCapture(source), options);
  auto camera = dome.open(0);
  camera->connect();
  camera->setConfig("flashmode", "On");
  camera->triggerCapture();  // exposure 0: its file never comes
  EXPECT_THROW(camera->waitForFileAdded(0.01), DeviceTimeout);
  camera->triggerCapture();  // exposure 1: first download damaged, second fine
  CameraFile file = camera->waitForFileAdded(1.0);
  std::string damaged = camera->download(file);
  EXPECT_NE(damaged, readFile(source.imagePath(0, 0)));
  writeFileAtomically(dir / "damaged.exr", damaged);
  EXPECT_NE(imageProblem(dir / "damaged.exr"), "");
  EXPECT_EQ(camera->download(file), readFile(source.imagePath(0, 0)));
  EXPECT_THROW(camera->triggerCapture(), DeviceError);  // exposure 2: gone for 50 ms
  EXPECT_THROW(camera->connect(), DeviceError);
  std::this_thread::sleep_for(std::chrono::milliseconds(80));
  camera->connect();
  EXPECT_TRUE(camera->connected());
  camera->triggerCapture();
  EXPECT_NO_THROW(camera->waitForFileAdded(1.0));
}

TEST(VirtualDome, RendersOnDemandThroughACallback) {
  Rig rig = test::smallDomeRig(20, 10);
  auto render = [](int camera, int light) { return test::pairImage(20, 10, camera, light); };
  VirtualDome dome(rig, imageSourceFromCallback(render, "exr"));
  auto camera = dome.open(3);
  camera->connect();
  auto flash = dome.open(6);
  flash->connect();
  flash->setConfig("flashmode", "On");
  camera->triggerCapture();
  std::string bytes = camera->download(camera->waitForFileAdded(1.0));
  test::TempDir dir;
  writeFileAtomically(dir / "got.exr", bytes);
  EXPECT_EQ(readImage(dir / "got.exr").pixels, test::pairImage(20, 10, 3, 6).pixels);
}

TEST(VirtualDome, FaultTextIsParsedOrRejected) {
  VirtualFault f = parseVirtualFault("3:disconnect:5:0.5");
  EXPECT_EQ(f.camera, 3);
  EXPECT_EQ(f.kind, VirtualFault::Kind::Disconnect);
  EXPECT_EQ(f.exposure, 5);
  EXPECT_DOUBLE_EQ(f.seconds, 0.5);
  EXPECT_TRUE(std::isinf(parseVirtualFault("1:disconnect:0").seconds));
  EXPECT_EQ(parseVirtualFault("2:corrupt:0").kind, VirtualFault::Kind::Corrupt);
  for (const char* bad : {"", "3", "3:explode:1", "x:timeout:1", "1:timeout:-1", "1:timeout:2:soon", "1:a:b:c:d"})
    EXPECT_THROW(parseVirtualFault(bad), InputError) << bad;
  Rig rig = test::smallDomeRig();
  VirtualDomeOptions options;
  options.faults = {parseVirtualFault("42:timeout:0")};
  EXPECT_THROW(VirtualDome(rig, VirtualImageSource{"exr", nullptr}, options), InputError);
}
