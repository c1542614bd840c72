// Ray queries against triangle meshes through Embree 3, for every stage that
// needs visibility (synthetic captures, BTF resampling, evaluation). Queries
// are const and thread-safe once the scene is committed.
#pragma once
#include "dome/datasets/mesh.h"

#include <Eigen/Core>
#include <limits>
#include <memory>

namespace dome {

struct RayHit {
  float t = std::numeric_limits<float>::infinity();
  unsigned meshId = ~0u;      // order of addMesh
  unsigned triangleId = ~0u;
  float u = 0, v = 0;         // barycentrics of vertices 1 and 2
  Eigen::Vector3f geometricNormal = Eigen::Vector3f::Zero();  // unnormalised, (v1 - v0) x (v2 - v0)
  bool valid() const { return triangleId != ~0u; }
};

class RayCaster {
 public:
  RayCaster();
  explicit RayCaster(const TriangleMesh& mesh);
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;

  // Add meshes, then commit once before querying. The mesh data is copied.
  unsigned addMesh(const TriangleMesh& mesh);
  void commit();

  RayHit intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float tNear = 0.f,
                   float tFar = std::numeric_limits<float>::infinity()) const;
  bool occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float tNear = 0.f,
                float tFar = std::numeric_limits<float>::infinity()) const;

  // The Embree scene (RTCScene) for callers that trace packets or streams themselves.
  void* embreeScene() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Offset for secondary rays leaving a surface at `point` (scaled to its magnitude),
// to avoid self-intersection without visibly shifting shadows.
float rayEpsilon(const Eigen::Vector3f& point);

}  // namespace dome
