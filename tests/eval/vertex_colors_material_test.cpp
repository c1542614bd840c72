// The vertex-colours material: the colour at a triangle's vertices and
// barycentre, Lambert reflection of it, emission, and its scene-file type.
#include "dome/datasets/image.h"
#include "dome/datasets/mesh.h"
#include "dome/eval/vertex_colors_material.h"
#include "dome/render/sampling.h"
#include "dome/render/scene_file.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace dome::eval {
namespace {

std::shared_ptr<TriangleMesh> twoTriangles() {
  auto m = std::make_shared<TriangleMesh>();
  m->positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  m->triangles = {{0, 1, 2}, {1, 3, 2}};
  m->colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5f, 0.5f, 0.5f}};
  return m;
}

render::RGB linear(const Eigen::Vector3f& srgb) {
  return {linearFromSrgb(srgb.x()), linearFromSrgb(srgb.y()), linearFromSrgb(srgb.z())};
}

TEST(VertexColorsMaterial, ColourAtVerticesAndBarycentre) {
  auto mesh = twoTriangles();
  VertexColorsMaterial m(mesh);
  for (unsigned t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) {
      int v = mesh->triangles[t][k];
      EXPECT_TRUE(m.colorAt(t, mesh->positions[size_t(v)]).isApprox(linear(mesh->colors[size_t(v)]), 1e-6f)) << t << k;
    }
  // Barycentre of triangle 1: the mean of its vertices' (sRGB) colours.
  Eigen::Vector3f centre = (mesh->positions[1] + mesh->positions[3] + mesh->positions[2]) / 3;
  Eigen::Vector3f mean = (mesh->colors[1] + mesh->colors[3] + mesh->colors[2]) / 3;
  EXPECT_TRUE(m.colorAt(1, centre).isApprox(linear(mean), 1e-5f));
  // A point off the plane reads its projection; outside the triangle, the nearest of its colours (clamped).
  EXPECT_TRUE(m.colorAt(1, centre + Eigen::Vector3f(0, 0, 0.3f)).isApprox(linear(mean), 1e-5f));
  EXPECT_TRUE(m.colorAt(7, centre).isZero());  // no such triangle
}

TEST(VertexColorsMaterial, LambertWithTheColourAsAlbedoAndOptionalEmission) {
  auto mesh = twoTriangles();
  VertexColorsMaterial reflect(mesh), glow(mesh, 0.5f, 2.f);
  render::ShadingPoint sp;
  sp.triangleId = 0;
  sp.position = {0.2f, 0.3f, 0};
  render::RGB c = reflect.colorAt(0, sp.position);
  render::Vec3 wo(0, 0, 1), wi = render::Vec3(0.6f, 0, 0.8f);
  EXPECT_TRUE(reflect.evaluate(sp, wo, wi).isApprox(c * 0.8f / float(M_PI), 1e-6f));
  EXPECT_TRUE(reflect.evaluate(sp, wo, render::Vec3(0.6f, 0, -0.8f)).isZero());
  EXPECT_TRUE(reflect.emitted(sp, wo).isZero());
  EXPECT_TRUE(glow.emitted(sp, wo).isApprox(2.f * c, 1e-6f));
  EXPECT_TRUE(glow.albedo(sp).isApprox(0.5f * c, 1e-6f));
  // sample() agrees with evaluate() / pdf().
  auto s = reflect.sample(sp, wo, {0.3f, 0.7f}, 0.5f);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->pdf, reflect.pdf(sp, wo, s->wi), 1e-6f);
  EXPECT_TRUE(s->value.isApprox(reflect.evaluate(sp, wo, s->wi) / s->pdf, 1e-5f));
}

TEST(VertexColorsMaterial, SceneFileType) {
  test::TempDir dir;
  writePly(dir / "coloured.ply", *twoTriangles());
  registerVertexColorsMaterialType();
  auto material = render::materialFromJson({{"type", "vertex_colors"}, {"file", "coloured.ply"}, {"glow", 1.0}},
                                           dir.path(), "scene.json");
  render::ShadingPoint sp;
  sp.triangleId = 0;
  sp.position = {0, 0, 0};
  TriangleMesh read = readMesh(dir / "coloured.ply");
  ASSERT_EQ(read.colors.size(), 4u);
  EXPECT_TRUE(material->emitted(sp, {0, 0, 1}).isApprox(render::RGB(1, 0, 0), 1e-5f));
  TriangleMesh plain = *twoTriangles();
  plain.colors.clear();
  writePly(dir / "plain.ply", plain);
  EXPECT_THROW(render::materialFromJson({{"type", "vertex_colors"}, {"file", "plain.ply"}}, dir.path(), "scene.json"),
               std::exception);
}

}  // namespace
}  // namespace dome::eval
