#include "dome/datasets/ray_caster.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace dome {

struct RayCaster::State {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  bool committed = false;
  ~State() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

RayCaster::RayCaster() : state_(std::make_unique<State>()) {
  state_->device = rtcNewDevice(nullptr);
  if (!state_->device) throw std::runtime_error("Embree: cannot create a device (error " +
                                                std::to_string(rtcGetDeviceError(nullptr)) + ")");
  state_->scene = rtcNewScene(state_->device);
  rtcSetSceneFlags(state_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(state_->scene, RTC_BUILD_QUALITY_HIGH);
}

RayCaster::RayCaster(const TriangleMesh& mesh) : RayCaster() {
  addMesh(mesh);
  commit();
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

unsigned RayCaster::addMesh(const TriangleMesh& mesh) {
  if (state_->committed) throw std::logic_error("RayCaster: addMesh after commit");
  RTCGeometry geometry = rtcNewGeometry(state_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                3 * sizeof(float), mesh.positions.size()));
  for (size_t i = 0; i < mesh.positions.size(); ++i) std::memcpy(vertices + 3 * i, mesh.positions[i].data(), 12);
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) indices[3 * i + k] = unsigned(mesh.triangles[i][k]);
  rtcCommitGeometry(geometry);
  unsigned id = rtcAttachGeometry(state_->scene, geometry);
  rtcReleaseGeometry(geometry);
  return id;
}

void RayCaster::commit() {
  rtcCommitScene(state_->scene);
  state_->committed = true;
}

void* RayCaster::embreeScene() const { return state_->scene; }

RayHit RayCaster::intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tNear, float tFar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = o.x(), rh.ray.org_y = o.y(), rh.ray.org_z = o.z();
  rh.ray.dir_x = d.x(), rh.ray.dir_y = d.y(), rh.ray.dir_z = d.z();
  rh.ray.tnear = tNear, rh.ray.tfar = tFar;
  rh.ray.mask = ~0u, rh.ray.flags = 0, rh.ray.time = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(state_->scene, &context, &rh);
  RayHit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.t = rh.ray.tfar;
  hit.meshId = rh.hit.geomID;
  hit.triangleId = rh.hit.primID;
  hit.u = rh.hit.u, hit.v = rh.hit.v;
  hit.geometricNormal = Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  return hit;
}

bool RayCaster::occluded(const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tNear, float tFar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = o.x(), ray.org_y = o.y(), ray.org_z = o.z();
  ray.dir_x = d.x(), ray.dir_y = d.y(), ray.dir_z = d.z();
  ray.tnear = tNear, ray.tfar = tFar;
  ray.mask = ~0u, ray.flags = 0, ray.time = 0;
  rtcOccluded1(state_->scene, &context, &ray);
  return ray.tfar < 0;  // Embree sets tfar to -inf on a hit
}

float rayEpsilon(const Eigen::Vector3f& p) { return 1e-4f * std::max(1.f, p.cwiseAbs().maxCoeff()); }

}  // namespace dome
