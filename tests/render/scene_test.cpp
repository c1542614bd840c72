#include "dome/datasets/error.h"
#include "dome/datasets/shapes.h"
#include "dome/render/materials.h"
#include "dome/render/scene.h"
#include "dome/render/scene_file.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

namespace dome::render {
namespace {

TriangleMesh quadWithUvs() {
  // A unit square in z = 0 whose u axis runs along +y and v along -x.
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {0, 1, 0}, {-1, 1, 0}, {-1, 0, 0}};
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(Frame, IsOrthonormalAndRightHanded) {
  for (Vec3 z : {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(1, 2, 3).normalized(), Vec3(-0.3f, 0.1f, -0.9f).normalized()}) {
    Frame f = Frame::fromZ(z);
    EXPECT_NEAR(f.x.dot(f.y), 0, 1e-6f);
    EXPECT_NEAR(f.x.norm(), 1, 1e-6f);
    EXPECT_NEAR((f.x.cross(f.y) - z).norm(), 0, 1e-5f);
    Vec3 w(0.3f, -0.5f, 0.8f);
    EXPECT_NEAR((f.fromLocal(f.toLocal(w)) - w).norm(), 0, 1e-6f);
  }
  Frame s = shadingFrame(Vec3(0, 0, 1), Vec3(2, 0, 1));  // tangent made orthogonal
  EXPECT_NEAR((s.x - Vec3(1, 0, 0)).norm(), 0, 1e-6f);
  EXPECT_NEAR((s.y - Vec3(0, 1, 0)).norm(), 0, 1e-6f);
  Frame d = shadingFrame(Vec3(0, 0, 1), Vec3(0, 0, 3));  // degenerate: any frame
  EXPECT_NEAR(d.x.dot(Vec3(0, 0, 1)), 0, 1e-6f);
}

TEST(Scene, IntersectionGivesPositionNormalsUvAndTangentAlongU) {
  Scene scene;
  auto mat = std::make_shared<LambertMaterial>(RGB::Ones());
  scene.addMesh(quadWithUvs(), mat);
  scene.commit();
  auto hit = scene.intersect(Vec3(-0.25f, 0.75f, 2), Vec3(0, 0, -1));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 2, 1e-6f);
  EXPECT_NEAR((hit->position - Vec3(-0.25f, 0.75f, 0)).norm(), 0, 1e-6f);
  EXPECT_NEAR((hit->geometricNormal - Vec3(0, 0, 1)).norm(), 0, 1e-6f);
  EXPECT_NEAR((hit->uv - Vec2(0.75f, 0.25f)).norm(), 0, 1e-6f);
  EXPECT_NEAR((hit->shading.x - Vec3(0, 1, 0)).norm(), 0, 1e-6f);  // follows u
  EXPECT_NEAR((hit->shading.y - Vec3(-1, 0, 0)).norm(), 0, 1e-6f);
  EXPECT_EQ(hit->material, mat.get());
  EXPECT_FALSE(scene.intersect(Vec3(0.5f, 0.5f, 2), Vec3(0, 0, -1)));
  EXPECT_TRUE(scene.occluded(Vec3(-0.5f, 0.5f, 2), Vec3(0, 0, -1)));
  EXPECT_FALSE(scene.occluded(Vec3(-0.5f, 0.5f, 2), Vec3(0, 0, -1), 1.5f));
  // From below, faceForward flips both normals and keeps the frame right-handed.
  auto below = scene.intersect(Vec3(-0.5f, 0.5f, -1), Vec3(0, 0, 1));
  ASSERT_TRUE(below);
  faceForward(*below, Vec3(0, 0, -1));
  EXPECT_NEAR(below->geometricNormal.z(), -1, 1e-6f);
  EXPECT_NEAR(below->shading.z.z(), -1, 1e-6f);
  EXPECT_NEAR((below->shading.x.cross(below->shading.y) - below->shading.z).norm(), 0, 1e-6f);
  Vec3 o = scene.spawnOrigin(*below, Vec3(0, 0, -1));
  EXPECT_LT(o.z(), 0.f);
}

TEST(Scene, TerminatorLiftKeepsLowPolySpheresFreeOfSelfShadowing) {
  // A coarse sphere with smooth normals: points near the shading terminator
  // see a light just above the shading horizon without hitting their own facet.
  Scene scene;
  scene.addMesh(makeIcosphere(1, 1), std::make_shared<LambertMaterial>(RGB::Ones()), NormalMode::Smooth);
  scene.commit();
  int blocked = 0, tested = 0;
  for (int i = 0; i < 200; ++i) {
    float a = 0.01f * i;
    Vec3 o(3 * std::cos(a), 3 * std::sin(a), 0.3f);
    auto hit = scene.intersect(o, (-o).normalized());
    ASSERT_TRUE(hit);
    faceForward(*hit, (o - hit->position).normalized());
    // Light 80 degrees from the shading normal, in the shading frame.
    Vec3 wi = hit->shading.fromLocal(Vec3(std::sin(1.4f), 0, std::cos(1.4f)));
    if (hit->geometricNormal.dot(wi) <= 0) continue;
    ++tested;
    blocked += !scene.visibleToward(*hit, wi);
  }
  EXPECT_GT(tested, 50);
  EXPECT_EQ(blocked, 0);
}

TEST(Camera, LookAtCameraLooksAtTarget) {
  Camera c = makeLookAtCamera({1, -3, 2}, {0, 0, 0.5}, {0, 0, 1}, 40, 64, 48);
  auto p = projectToPixel(c, {0, 0, 0.5});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), 31.5, 1e-9);
  EXPECT_NEAR(p->y(), 23.5, 1e-9);
  // Vertical field of view: the top edge (pixel row -0.5) is 20 degrees above the axis.
  Ray r = worldRayFromPixel(c, {31.5, -0.5});
  EXPECT_NEAR(std::acos(r.direction.dot(c.viewDirection())) * 180 / M_PI, 20, 1e-6);
}

// Writes `bad` as bad.json in `dir` and expects loading it to fail with an
// error containing `fragment` and, unless the fault is in another file it
// names, the scene file's name.
void expectSceneError(const std::filesystem::path& dir, const nlohmann::json& bad, const std::string& fragment,
                      bool namesSceneFile = true) {
  std::ofstream(dir / "bad.json") << bad.dump();
  try {
    loadSceneFile(dir / "bad.json");
    ADD_FAILURE() << "no error for " << fragment;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    if (namesSceneFile) {
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    }
  }
}

TEST(SceneFile, LoadsEverythingAndNamesBadKeys) {
  dome::test::TempDir dir;
  writePly(dir.path() / "box.ply", makeBox({-1, -1, -1}, {1, 1, 1}));
  nlohmann::json j = {
      {"materials", {{"red", {{"type", "lambert"}, {"albedo", {0.8, 0.1, 0.1}}}}}},
      {"meshes",
       {{{"file", "box.ply"}, {"material", "red"}, {"normals", "flat"}},
        {{"shape", "sphere"}, {"radius", 0.5}, {"center", {0, 0, 2}}, {"material", {{"type", "conductor"}, {"roughness", 0.2}, {"eta", {0.2, 0.9, 1.1}}, {"k", {3.9, 2.4, 2.1}}}}},
        {{"shape", "box"}, {"size", 0.3}, {"translate", {3, 0, 0}}, {"material", {{"type", "plastic"}, {"albedo", 0.5}}}}}},
      {"environment", {{"constant", {0.5, 0.5, 0.5}}, {"scale", 2}}},
      {"lights", {{{"type", "point"}, {"position", {0, 0, 5}}, {"intensity", 10}}, {{"type", "directional"}, {"direction", {0, 0, 1}}}}},
      {"camera", {{"eye", {0, -6, 1}}, {"target", {0, 0, 0}}, {"fovY", 30}, {"width", 40}, {"height", 30}}},
      {"render", {{"spp", 3}, {"maxDepth", 5}, {"filter", "gaussian"}}}};
  std::ofstream(dir.path() / "scene.json") << j.dump();
  SceneFile sf = loadSceneFile(dir.path() / "scene.json");
  EXPECT_EQ(sf.scene->meshCount(), 3u);
  EXPECT_EQ(sf.scene->lights().size(), 2u);
  EXPECT_EQ(sf.camera.width, 40);
  EXPECT_EQ(sf.settings.samplesPerPixel, 3);
  EXPECT_EQ(sf.settings.filter, PixelFilter::Gaussian);
  EXPECT_FLOAT_EQ(sf.scene->environment()->radiance(Vec3::UnitX())[0], 1.f);
  EXPECT_NEAR(sf.scene->material(0).albedo({})[0], 0.8f, 1e-6f);
  auto hit = sf.scene->intersect(Vec3(0, 0, 5), Vec3(0, 0, -1));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->position.z(), 2.5f, 1e-2f);  // the sphere's top
  EXPECT_EQ(hit->meshId, 1u);

  auto expectError = [&](const nlohmann::json& bad, const std::string& fragment) {
    expectSceneError(dir.path(), bad, fragment);
  };
  auto bad = j;
  bad["meshes"][0]["material"] = "blue";
  expectError(bad, "meshes[0].material");
  bad = j;
  bad["meshes"][1]["material"]["type"] = "velvet";
  expectError(bad, "unknown material type \"velvet\"");
  bad = j;
  bad["render"]["filter"] = "mitchell";
  expectError(bad, "render.filter");
  bad = j;
  bad.erase("camera");
  expectError(bad, "\"camera\"");
  bad = j;
  bad["environment"] = {{"file", "missing.exr"}};
  expectSceneError(dir.path(), bad, "missing.exr", false);
}

// A misspelt key would otherwise be ignored and its default used: every
// object of the scene file is checked against the keys its reader knows.
TEST(SceneFile, MisspeltKeysAreRefusedWithTheirPlace) {
  dome::test::TempDir dir;
  nlohmann::json j = {
      {"meshes", {{{"shape", "sphere"}, {"material", {{"type", "lambert"}, {"albedo", 0.5}}}}}},
      {"environment", {{"sky", {{"sunElevation", 30}}}}},
      {"lights", {{{"type", "point"}, {"position", {0, 0, 5}}}}},
      {"camera", {{"eye", {0, -6, 1}}, {"fovY", 30}, {"width", 8}, {"height", 6}}},
      {"render", {{"spp", 1}}}};
  std::ofstream(dir.path() / "scene.json") << j.dump();
  EXPECT_EQ(loadSceneFile(dir.path() / "scene.json").camera.width, 8);  // the valid file loads
  auto expectError = [&](const nlohmann::json& bad, const std::string& fragment) {
    expectSceneError(dir.path(), bad, fragment);
  };
  auto bad = j;
  bad["enviroment"] = bad["environment"];
  expectError(bad, "unknown key \"enviroment\" (did you mean \"environment\"?)");
  bad = j;
  bad["meshes"][0]["material"]["albdo"] = 0.2;
  expectError(bad, "meshes[0].material (lambert): unknown key \"albdo\" (did you mean \"albedo\"?)");
  bad = j;
  bad["meshes"][0]["material"]["roughness"] = 0.2;  // a key of other materials, not of lambert
  expectError(bad, "unknown key \"roughness\"");
  bad = j;
  bad["meshes"][0]["radios"] = 2;
  expectError(bad, "meshes[0]: unknown key \"radios\" (did you mean \"radius\"?)");
  bad = j;
  bad["camera"]["fov"] = 20;
  expectError(bad, "camera: unknown key \"fov\" (did you mean \"fovY\"?)");
  bad = j;
  bad["render"]["quality"] = 4;
  expectError(bad, "render: unknown key \"quality\" (known keys: filter, filterRadius, maxDepth");
  bad = j;
  bad["environment"]["sky"]["sunElevaton"] = 10;
  expectError(bad, "environment.sky: unknown key \"sunElevaton\"");
  bad = j;
  bad["lights"][0]["direction"] = {0, 0, 1};  // a directional light's key on a point light
  expectError(bad, "lights[0] (point): unknown key \"direction\"");
}

// fovY 0 aborted in Embree, width 1e8 ended in bad_alloc, width 2^31 read
// "must be positive" and eye == target gave a black image (issue 26).
TEST(SceneFile, CamerasThatCannotRenderAreRefusedWithTheirKey) {
  dome::test::TempDir dir;
  nlohmann::json j = {{"meshes", {{{"shape", "sphere"}, {"material", {{"type", "lambert"}}}}}},
                      {"camera", {{"eye", {0, -6, 1}}, {"fovY", 30}, {"width", 8}, {"height", 6}}}};
  std::ofstream(dir.path() / "scene.json") << j.dump();
  EXPECT_EQ(loadSceneFile(dir.path() / "scene.json").camera.height, 6);
  auto expectCameraError = [&](const char* key, const nlohmann::json& value, const std::string& fragment) {
    auto bad = j;
    bad["camera"][key] = value;
    expectSceneError(dir.path(), bad, fragment);
  };
  for (double fov : {0.0, -10.0, 180.0, 400.0}) expectCameraError("fovY", fov, "camera: fovY must be between 0 and 180");
  expectCameraError("width", 1e8, "camera.width: must be a whole number of pixels from 1 to 32768, got 100000000");
  expectCameraError("height", 2147483648.0, "camera.height: must be a whole number of pixels from 1 to 32768, got 2147483648");
  expectCameraError("width", 0, "camera.width");
  expectCameraError("width", 12.5, "camera.width");
  expectCameraError("target", {0, -6, 1}, "camera: eye and target are the same point");
  expectCameraError("up", {0, 0, 0}, "camera: up must not be the zero vector");
  // A calibrated (K, R, t) camera gets the same bounds on its size.
  auto calibrated = j;
  calibrated["camera"] = {{"K", {{10, 0, 4}, {0, 10, 3}, {0, 0, 1}}}, {"R", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
                          {"t", {0, 0, 5}}, {"width", 40000}, {"height", 6}};
  expectSceneError(dir.path(), calibrated, "camera.width: must be a whole number of pixels from 1 to 32768");
}

// Hand-made inputs run through the scene fuzz target (tests/fuzz; kept in
// corpus/fuzz_scene/regression-*) showed: counts past int's range were cast
// undefinedly, "subdivisions": 14 and a sky
// "width": 1e5 ran for minutes or exhausted memory, and 1e300 became inf
// vertices and colours without a word.
TEST(SceneFile, CountsAndValuesOutOfRangeAreRefusedWithTheirKey) {
  dome::test::TempDir dir;
  nlohmann::json j = {{"meshes", {{{"shape", "sphere"}, {"subdivisions", 2}, {"material", {{"type", "lambert"}}}}}},
                      {"camera", {{"eye", {0, -6, 1}}, {"width", 8}, {"height", 6}}},
                      {"render", {{"spp", 2}, {"seed", 7}}}};
  std::ofstream(dir.path() / "scene.json") << j.dump();
  EXPECT_EQ(loadSceneFile(dir.path() / "scene.json").settings.samplesPerPixel, 2);
  auto expectRenderError = [&](const char* key, const nlohmann::json& value, const std::string& fragment) {
    auto bad = j;
    bad["render"][key] = value;
    expectSceneError(dir.path(), bad, fragment);
  };
  expectRenderError("spp", 1e300, "render.spp: must be a finite number within a float's range, got 1e+300");
  expectRenderError("spp", 4294967296.0, "render.spp: must be a whole number from 1 to 2147483647");
  expectRenderError("spp", 0, "render.spp: must be a whole number from 1");
  expectRenderError("maxDepth", -1, "render.maxDepth: must be a whole number from 0");
  expectRenderError("rrDepth", 1e20, "render.rrDepth");
  expectRenderError("seed", -1, "render.seed");
  expectRenderError("seed", 0.5, "render.seed");
  auto expectSphereError = [&](const char* key, const nlohmann::json& value, const std::string& fragment) {
    auto bad = j;
    bad["meshes"][0][key] = value;
    expectSceneError(dir.path(), bad, fragment);
  };
  expectSphereError("subdivisions", 14, "meshes[0].subdivisions: must be a whole number from 0 to 7, got 14");
  expectSphereError("subdivisions", -3, "meshes[0].subdivisions");
  expectSphereError("subdivisions", 1e300, "meshes[0].subdivisions");
  expectSphereError("radius", 0, "meshes[0].radius: must be positive");
  expectSphereError("radius", 1e300, "meshes[0].radius: must be a finite number within a float's range");
  expectSphereError("scale", 1e39, "meshes[0].scale");
  expectSphereError("translate", {1e300, 0, 0}, "meshes[0].translate");
  // Each value within range, their sum past it.
  auto bad = j;
  bad["meshes"][0]["radius"] = 3e38;
  bad["meshes"][0]["center"] = {3e38, 0, 0};
  expectSceneError(dir.path(), bad, "meshes[0]: vertices are not finite once placed");
  bad = j;
  bad["meshes"][0] = {{"shape", "box"}, {"size", {1, 0, 1}}, {"material", {{"type", "lambert"}}}};
  expectSceneError(dir.path(), bad, "meshes[0].size: must be positive");
  bad = j;
  bad["meshes"][0]["material"]["albedo"] = 1e300;
  expectSceneError(dir.path(), bad, "meshes[0].material.albedo: must be a finite number within a float's range");
  bad = j;
  bad["environment"] = {{"sky", {{"width", 100000}}}};
  expectSceneError(dir.path(), bad, "environment.sky.width: must be a whole number from 1 to 2048, got 100000");
}

TEST(SceneFile, OtherStagesCanRegisterMaterials) {
  registerMaterialType("test-grey", {"level"}, [](const nlohmann::json& j, const std::filesystem::path&, const std::string&) {
    return std::make_shared<LambertMaterial>(RGB::Constant(j.value("level", 0.f)));
  });
  auto m = materialFromJson({{"type", "test-grey"}, {"level", 0.25}}, ".", "test");
  EXPECT_FLOAT_EQ(m->albedo({})[2], 0.25f);
  // Any type takes "emission" (and still reflects as before).
  auto e = materialFromJson({{"type", "test-grey"}, {"level", 0.25}, {"emission", {1, 2, 3}}}, ".", "test");
  EXPECT_FLOAT_EQ(e->albedo({})[2], 0.25f);
  EXPECT_FLOAT_EQ(e->emitted({}, Vec3(0, 0, 1))[1], 2.f);
  EXPECT_FLOAT_EQ(m->emitted({}, Vec3(0, 0, 1))[1], 0.f);
  EXPECT_THROW(materialFromJson({{"type", "lambert"}, {"emission", -1}}, ".", "test"), InputError);
  // Only the keys it was registered with (and "type", "emission").
  EXPECT_THROW(materialFromJson({{"type", "test-grey"}, {"levl", 0.25}}, ".", "test"), InputError);
}

}  // namespace
}  // namespace dome::render
