// A programmatic scene: triangle meshes each with a material, distant
// illumination, point and directional lights, over one Embree 3 BVH. Build it,
// commit() once, then query it from any number of threads (queries are const).
#pragma once
#include "dome/datasets/camera.h"
#include "dome/datasets/capture.h"
#include "dome/datasets/mesh.h"
#include "dome/render/environment.h"
#include "dome/render/material.h"

#include <limits>
#include <memory>
#include <optional>
#include <vector>

namespace dome::render {

// How shading normals are made for a mesh.
enum class NormalMode {
  FromMesh,  // interpolate the mesh's vertex normals; flat when it has none
  Flat,      // geometric normals (faceted)
  Smooth,    // area-weighted vertex normals computed from the faces
};

// Which hemisphere light and reflections may arrive from at a mesh's surface.
// Geometric (the default) trusts the triangles: nothing passes below a
// facet's plane. Shading trusts the interpolated normals: for low-poly
// meshes standing in for a smooth surface (visual hulls), a direction above
// the shading normal's horizon counts even when a facet tilts away from it,
// and its shadow ray leaves from the lifted point (see spawnOrigin); without
// it, facets near the terminator turn black one by one.
enum class Horizon { Geometric, Shading };

// A ray hit with everything shading needs. Normals are as the mesh is wound
// (not flipped toward the ray); use faceForward() before shading.
struct SurfaceInteraction {
  Vec3 position = Vec3::Zero();
  Vec3 geometricNormal = Vec3::UnitZ();  // unit, (v1 - v0) x (v2 - v0)
  Frame shading;                         // z = interpolated shading normal, x along dp/du
  Vec2 uv = Vec2::Zero();
  float distance = 0;                    // ray parameter (the ray direction is unit)
  float b1 = 0, b2 = 0;                  // barycentrics of vertices 1 and 2
  unsigned meshId = 0, triangleId = 0;
  const Material* material = nullptr;

  ShadingPoint shadingPoint() const { return {uv, position, meshId, triangleId}; }
};

// Two-sided shading: flip both normals to the side `wo` (unit, pointing away
// from the surface) is on; if the shading normal still faces away from wo, the
// geometric normal's frame is used instead (keeps wo.z > 0 in the local frame).
void faceForward(SurfaceInteraction& si, const Vec3& wo);

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Meshes are copied. Returns the mesh id (its order of addition).
  unsigned addMesh(const TriangleMesh& mesh, std::shared_ptr<const Material> material,
                   NormalMode normals = NormalMode::FromMesh);
  void setHorizon(unsigned meshId, Horizon horizon) { meshes_[meshId].horizon = horizon; }
  Horizon horizon(unsigned meshId) const { return meshes_[meshId].horizon; }
  // Whether light from (or a reflection toward) unit `direction` reaches a
  // faced interaction, by its mesh's Horizon.
  bool arrivesFrom(const SurfaceInteraction& si, const Vec3& direction) const;
  void setEnvironment(std::shared_ptr<const Environment> environment) { environment_ = std::move(environment); }
  void addLight(const Light& light) { lights_.push_back(light); }
  void commit();  // build the BVH; no more meshes afterwards

  std::optional<SurfaceInteraction> intersect(const Vec3& origin, const Vec3& direction,
                                              float tMax = std::numeric_limits<float>::infinity()) const;
  bool occluded(const Vec3& origin, const Vec3& direction,
                float tMax = std::numeric_limits<float>::infinity()) const;

  // Origin for a ray leaving the surface toward `direction`: pushed off along
  // the geometric normal, and for rays on the shading side lifted onto the
  // vertex normals' tangent planes (Hanika 2021, "Hacking the shadow
  // terminator") so low-poly hulls with smooth normals show no terminator steps.
  Vec3 spawnOrigin(const SurfaceInteraction& si, const Vec3& direction) const;
  // True when nothing blocks the segment from the surface to `target`.
  bool visible(const SurfaceInteraction& si, const Vec3& target) const;
  bool visibleToward(const SurfaceInteraction& si, const Vec3& direction) const;  // to infinity

  const Environment* environment() const { return environment_.get(); }
  const std::vector<Light>& lights() const { return lights_; }
  size_t meshCount() const { return meshes_.size(); }
  const TriangleMesh& mesh(unsigned id) const { return meshes_[id].mesh; }
  const Material& material(unsigned id) const { return *meshes_[id].material; }
  Eigen::AlignedBox3f bounds() const;
  void* embreeScene() const;  // RTCScene, for benchmarks that trace raw rays

 private:
  struct Entry {
    TriangleMesh mesh;  // normals already resolved by NormalMode (empty = flat)
    std::vector<Vec3> tangents;  // per triangle dp/du, zero when no uvs
    std::shared_ptr<const Material> material;
    Horizon horizon = Horizon::Geometric;
  };
  struct Embree;
  std::vector<Entry> meshes_;
  std::shared_ptr<const Environment> environment_;
  std::vector<Light> lights_;
  std::unique_ptr<Embree> embree_;
};

// A pinhole camera looking from eye at target, vertical field of view in
// degrees, principal point at the image centre ((w - 1) / 2, (h - 1) / 2 in
// the capture spec's pixel-centre convention), no distortion.
Camera makeLookAtCamera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                        double fovYDegrees, int width, int height);

}  // namespace dome::render
