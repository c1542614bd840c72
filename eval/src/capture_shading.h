// The light loop of synthetic captures (synthetic_capture.cpp): a camera
// sample's surface point prepared once, then shaded by every flash of the
// camera, eight lights at a time in vector lanes that repeat the renderer's
// float arithmetic operation for operation (bit-identical images; see
// capture_shading.cpp). Internal to eval/.
#pragma once
#include "dome/datasets/capture.h"
#include "dome/render/materials.h"
#include "dome/render/scene.h"

#include <cstdint>
#include <vector>

namespace dome::eval::capture {

using render::RGB;
using render::Vec3;

constexpr int kLightLanes = 8;  // lights shaded together

// What a light's shading needs at one faced surface point, all of it
// independent of the light: computed once per camera sample and shared by
// every light. The ground-truth SVBRDF is evaluated here, once, into `lobes`.
struct ShadePoint {
  Vec3 position, origin, ng;  // the hit, its shadow-ray origin (Scene::spawnOrigin toward the faced side), faced normal
  render::Frame frame;        // faced shading frame
  Vec3 woLocal;
  render::PlasticLobes lobes;             // the rough plastic at this point (ground-truth material)
  const render::Material* other = nullptr;  // any other material: evaluated per light through its interface
  bool shadingHorizon = false;              // the mesh's render::Horizon is Shading (Scene::arrivesFrom)
  render::ShadingPoint sp;
};

// A light in the float arithmetic of render::deltaLight, converted once per camera.
struct DeltaLight {
  bool point = true;
  Vec3 position = Vec3::Zero(), direction = Vec3::UnitZ();
  RGB power = RGB::Zero();  // intensity (point) or irradiance (directional)
};

// The lights of a camera as lanes; padded lanes are inactive.
struct LightLanes {
  size_t count = 0, padded = 0;
  std::vector<float> x, y, z;     // point: position; directional: unit direction
  std::vector<float> r, g, b;     // intensity or irradiance
  std::vector<int> point, active;  // lane masks (-1 true, 0 false)
  explicit LightLanes(const std::vector<DeltaLight>& lights) : count(lights.size()) {
    padded = (count + kLightLanes - 1) / kLightLanes * kLightLanes;
    for (auto* v : {&x, &y, &z, &r, &g, &b}) v->assign(padded, 0.f);
    point.assign(padded, -1), active.assign(padded, 0);
    for (size_t l = 0; l < count; ++l) {
      const DeltaLight& d = lights[l];
      const Vec3& v = d.point ? d.position : d.direction;
      x[l] = v.x(), y[l] = v.y(), z[l] = v.z();
      r[l] = d.power[0], g[l] = d.power[1], b[l] = d.power[2];
      point[l] = d.point ? -1 : 0, active[l] = -1;
    }
  }
};

DeltaLight deltaLightOf(const Light& light);
// A faced interaction turned into its ShadePoint; false for a purely specular
// material (delta lights do not reach it), as in render::directLighting.
bool prepareShadePoint(const render::Scene& scene, render::SurfaceInteraction si, const Vec3& wo, ShadePoint& out);
// Radiance at p from every light (out[l]), the values render::directLighting
// gives light by light; `traced` counts the shadow rays.
void shadeAllLights(const render::Scene& scene, const ShadePoint& p, const std::vector<DeltaLight>& lights,
                    const LightLanes& lanes, RGB* out, uint64_t& traced);

}  // namespace dome::eval::capture
