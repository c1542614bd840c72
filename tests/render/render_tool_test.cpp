// dome-render end to end: a scene file with a textured SVBRDF renders to an
// EXR with AOV layers and a PNG; bad input exits with 2 naming the culprit.
#include "dome/cli/version.h"
#include "dome/datasets/image.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/shapes.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <string>
#include <vector>

int runRenderTool(int argc, char** argv);

namespace {

int run(std::vector<std::string> args) {
  args.insert(args.begin(), "dome-render");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return runRenderTool(int(argv.size()), argv.data());
}

TEST(RenderTool, RendersASceneFileWithTexturesAndAovs) {
  dome::test::TempDir dir;
  dome::TriangleMesh quad;
  quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  quad.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  quad.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  dome::writePly(dir / "quad.ply", quad);
  dome::Image albedo(2, 2, 0.2f);
  albedo.at(1, 0)[0] = 0.9f;  // top right red-ish
  dome::writePngSrgb(dir / "albedo.png", albedo);
  nlohmann::json scene = {
      {"meshes", {{{"file", "quad.ply"}, {"material", {{"type", "svbrdf"}, {"albedo", "albedo.png"}, {"roughness", 0.6}}}}}},
      {"environment", {{"sky", {{"width", 64}}}}},
      {"lights", {{{"type", "point"}, {"position", {0, 0, 2}}, {"intensity", 4}}}},
      {"camera", {{"eye", {0, 0, 3}}, {"target", {0, 0, 0}}, {"up", {0, 1, 0}}, {"fovY", 50}, {"width", 24}, {"height", 16}}},
      {"render", {{"spp", 4}}}};
  std::ofstream(dir / "scene.json") << scene.dump();
  ASSERT_EQ(run({(dir / "scene.json").string(), "-o", (dir / "out.exr").string(), "--png", (dir / "out.png").string(),
                 "--quiet", "--threads", "2"}), 0);
  dome::Image out = dome::readImage(dir / "out.exr");
  EXPECT_EQ(out.width, 24);
  EXPECT_EQ(out.height, 16);
  // The red texel lands in the image's top right (u right, v up as seen from +z
  // with y up): red over green there is well above that of the grey bottom left.
  auto redness = [&](int x, int y) { return out.at(x, y)[0] / out.at(x, y)[1]; };
  EXPECT_GT(redness(16, 3), 1.5f * redness(8, 12));
  EXPECT_TRUE(std::filesystem::exists(dir / "out.png"));
  // Options alone: a mesh with the built-in sky.
  dome::writePly(dir / "ball.ply", dome::makeIcosphere(1, 2));
  EXPECT_EQ(run({"--mesh", (dir / "ball.ply").string(), "--material", "conductor", "--width", "16", "--height", "12",
                 "--spp", "2", "-o", (dir / "ball.exr").string(), "--quiet", "--json"}), 0);
  EXPECT_TRUE(std::filesystem::exists(dir / "ball.exr"));
}

// The scene file's "render.seed" is the one used, unless --seed is given.
TEST(RenderTool, SeedComesFromTheSceneUnlessGiven) {
  dome::test::TempDir dir;
  dome::writePly(dir / "ball.ply", dome::makeIcosphere(1, 2));
  auto writeScene = [&](const std::string& name, int seed) {
    nlohmann::json scene = {
        {"meshes", {{{"file", "ball.ply"}, {"material", {{"type", "plastic"}, {"albedo", {0.5, 0.5, 0.5}}, {"roughness", 0.4}}}}}},
        {"environment", {{"sky", {{"width", 64}}}}},
        {"camera", {{"eye", {0, -3, 1}}, {"target", {0, 0, 0}}, {"fovY", 40}, {"width", 16}, {"height", 12}}},
        {"render", {{"spp", 2}, {"seed", seed}}}};
    std::ofstream(dir / name) << scene.dump();
  };
  writeScene("seed1.json", 1);
  writeScene("seed2.json", 2);
  auto render = [&](const std::string& scene, const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args{(dir / scene).string(), "-o", (dir / out).string(), "--quiet", "--no-aovs"};
    args.insert(args.end(), extra.begin(), extra.end());
    EXPECT_EQ(run(args), 0);
    return dome::readImage(dir / out);
  };
  auto same = [](const dome::Image& a, const dome::Image& b) {
    return a.width == b.width && a.height == b.height && a.pixels == b.pixels;
  };
  const dome::Image one = render("seed1.json", "one.exr", {}), two = render("seed2.json", "two.exr", {});
  EXPECT_FALSE(same(one, two));  // the file's seed is used
  EXPECT_TRUE(same(two, render("seed1.json", "one_as_two.exr", {"--seed", "2"})));  // --seed overrides it
  EXPECT_TRUE(same(one, render("seed1.json", "one_again.exr", {})));
}

// The version names the tool as every other's does (issue 26: " 0.1.0").
TEST(RenderTool, VersionNamesTheTool) {
  testing::internal::CaptureStdout();
  const int code = run({"--version"});
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(code, 0);
  EXPECT_EQ(out, std::string("dome-render ") + DOME_VERSION_STRING + "\n");
}

TEST(RenderTool, BadInputExitsWithTwo) {
  dome::test::TempDir dir;
  EXPECT_EQ(run({(dir / "missing.json").string(), "--quiet"}), 2);
  std::ofstream(dir / "bad.json") << R"({"meshes": [{"shape": "sphere", "material": {"type": "chrome"}}], "camera": {"eye": [0, 0, 3]}})";
  EXPECT_EQ(run({(dir / "bad.json").string(), "--quiet"}), 2);
  EXPECT_EQ(run({"--quiet"}), 2);  // nothing to render
}

// Camera options that cannot render exit 2 before any work (issue 26: fovY 0
// aborted in Embree, width 1e8 ended in bad_alloc with exit 1).
TEST(RenderTool, CamerasThatCannotRenderExitWithTwo) {
  dome::test::TempDir dir;
  dome::writePly(dir / "ball.ply", dome::makeIcosphere(1, 1));
  auto render = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"--mesh", (dir / "ball.ply").string(), "--spp", "1", "-o", (dir / "o.exr").string(),
                                     "--quiet", "--width", "8", "--height", "6"};
    args.insert(args.end(), extra.begin(), extra.end());
    return run(args);
  };
  EXPECT_EQ(render({}), 0);
  EXPECT_EQ(render({"--fov", "0"}), 2);
  EXPECT_EQ(render({"--fov", "180"}), 2);
  EXPECT_EQ(render({"--width", "100000000"}), 2);
  EXPECT_EQ(render({"--height", "2147483648"}), 2);
  EXPECT_EQ(render({"--width", "0"}), 2);
  EXPECT_EQ(render({"--eye", "1", "2", "3", "--target", "1", "2", "3"}), 2);
  nlohmann::json scene = {{"meshes", {{{"file", "ball.ply"}, {"material", {{"type", "lambert"}}}}}},
                          {"camera", {{"eye", {0, -3, 0}}, {"fovY", 0}, {"width", 8}, {"height", 6}}}};
  std::ofstream(dir / "fov0.json") << scene.dump();
  EXPECT_EQ(run({(dir / "fov0.json").string(), "-o", (dir / "f.exr").string(), "--quiet"}), 2);
  scene["camera"]["fovY"] = 40;
  scene["camera"]["width"] = 1e8;
  std::ofstream(dir / "wide.json") << scene.dump();
  EXPECT_EQ(run({(dir / "wide.json").string(), "-o", (dir / "w.exr").string(), "--quiet"}), 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "f.exr"));
  EXPECT_FALSE(std::filesystem::exists(dir / "w.exr"));
}

}  // namespace
