#include "dome/render/scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace dome::render {

struct Scene::Embree {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  bool committed = false;
  float epsilonScale = 1e-4f;  // ray offset for points near the origin, from the scene's size
  ~Embree() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

Scene::Scene() : embree_(std::make_unique<Embree>()) {
  embree_->device = rtcNewDevice(nullptr);
  if (!embree_->device)
    throw std::runtime_error("Embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  embree_->scene = rtcNewScene(embree_->device);
  rtcSetSceneBuildQuality(embree_->scene, RTC_BUILD_QUALITY_HIGH);
}

Scene::~Scene() = default;

unsigned Scene::addMesh(const TriangleMesh& mesh, std::shared_ptr<const Material> material, NormalMode normals) {
  if (embree_->committed) throw std::logic_error("Scene: addMesh after commit");
  if (!material) throw std::invalid_argument("Scene: a mesh needs a material");
  Entry e;
  e.mesh = mesh;
  e.material = std::move(material);
  if (normals == NormalMode::Flat) e.mesh.normals.clear();
  if (normals == NormalMode::Smooth) e.mesh.normals = computeVertexNormals(e.mesh);
  if (e.mesh.normals.size() != e.mesh.positions.size()) e.mesh.normals.clear();
  for (auto& n : e.mesh.normals) {
    float len = n.norm();
    n = len > 0 ? Vec3(n / len) : Vec3::UnitZ();
  }
  if (e.mesh.uvs.size() != e.mesh.positions.size()) e.mesh.uvs.clear();
  e.tangents = computeTriangleTangents(e.mesh);

  RTCGeometry g = rtcNewGeometry(embree_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), e.mesh.positions.size()));
  for (size_t i = 0; i < e.mesh.positions.size(); ++i) std::memcpy(v + 3 * i, e.mesh.positions[i].data(), 12);
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), e.mesh.triangles.size()));
  for (size_t i = 0; i < e.mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      int vi = e.mesh.triangles[i][k];
      if (vi < 0 || size_t(vi) >= e.mesh.positions.size()) {
        rtcReleaseGeometry(g);
        throw std::invalid_argument("Scene: triangle " + std::to_string(i) + " has a vertex index out of range");
      }
      idx[3 * i + k] = unsigned(vi);
    }
  rtcCommitGeometry(g);
  rtcAttachGeometryByID(embree_->scene, g, unsigned(meshes_.size()));
  rtcReleaseGeometry(g);
  meshes_.push_back(std::move(e));
  return unsigned(meshes_.size() - 1);
}

void Scene::commit() {
  rtcCommitScene(embree_->scene);
  embree_->committed = true;
  Eigen::AlignedBox3f b = bounds();
  float extent = b.isEmpty() ? 1.f : b.diagonal().norm();
  embree_->epsilonScale = 1e-5f * std::max(extent, 1e-3f);
}

Eigen::AlignedBox3f Scene::bounds() const {
  Eigen::AlignedBox3f b;
  for (const auto& e : meshes_) b.extend(boundingBox(e.mesh));
  return b;
}

void* Scene::embreeScene() const { return embree_->scene; }

std::optional<SurfaceInteraction> Scene::intersect(const Vec3& o, const Vec3& d, float tMax) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = o.x(), rh.ray.org_y = o.y(), rh.ray.org_z = o.z();
  rh.ray.dir_x = d.x(), rh.ray.dir_y = d.y(), rh.ray.dir_z = d.z();
  rh.ray.tnear = 0, rh.ray.tfar = tMax;
  rh.ray.mask = ~0u, rh.ray.flags = 0, rh.ray.time = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(embree_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;

  const Entry& e = meshes_[rh.hit.geomID];
  const auto& tri = e.mesh.triangles[rh.hit.primID];
  SurfaceInteraction si;
  si.meshId = rh.hit.geomID;
  si.triangleId = rh.hit.primID;
  si.distance = rh.ray.tfar;
  si.b1 = rh.hit.u, si.b2 = rh.hit.v;
  float b0 = 1 - si.b1 - si.b2;
  const Vec3 &p0 = e.mesh.positions[tri[0]], &p1 = e.mesh.positions[tri[1]], &p2 = e.mesh.positions[tri[2]];
  si.position = b0 * p0 + si.b1 * p1 + si.b2 * p2;  // more precise than o + t d far from the origin
  Vec3 ng = (p1 - p0).cross(p2 - p0);
  float len = ng.norm();
  si.geometricNormal = len > 0 ? Vec3(ng / len) : Vec3(-d);
  Vec3 ns = si.geometricNormal;
  if (!e.mesh.normals.empty()) {
    Vec3 n = b0 * e.mesh.normals[tri[0]] + si.b1 * e.mesh.normals[tri[1]] + si.b2 * e.mesh.normals[tri[2]];
    float nl = n.norm();
    if (nl > 0) ns = n / nl;
  }
  if (!e.mesh.uvs.empty()) si.uv = b0 * e.mesh.uvs[tri[0]] + si.b1 * e.mesh.uvs[tri[1]] + si.b2 * e.mesh.uvs[tri[2]];
  si.shading = shadingFrame(ns, e.tangents[rh.hit.primID]);
  si.material = e.material.get();
  return si;
}

bool Scene::occluded(const Vec3& o, const Vec3& d, float tMax) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = o.x(), ray.org_y = o.y(), ray.org_z = o.z();
  ray.dir_x = d.x(), ray.dir_y = d.y(), ray.dir_z = d.z();
  ray.tnear = 0, ray.tfar = tMax;
  ray.mask = ~0u, ray.flags = 0, ray.time = 0;
  rtcOccluded1(embree_->scene, &context, &ray);
  return ray.tfar < 0;
}

void faceForward(SurfaceInteraction& si, const Vec3& wo) {
  if (si.geometricNormal.dot(wo) < 0) {
    si.geometricNormal = -si.geometricNormal;
    si.shading.z = -si.shading.z;
    si.shading.y = -si.shading.y;  // keep the frame right-handed with x unchanged
  }
  if (si.shading.z.dot(wo) <= 0) si.shading = shadingFrame(si.geometricNormal, si.shading.x);
}

Vec3 Scene::spawnOrigin(const SurfaceInteraction& si, const Vec3& dir) const {
  const Entry& e = meshes_[si.meshId];
  bool front = si.geometricNormal.dot(dir) > 0 || (e.horizon == Horizon::Shading && si.shading.z.dot(dir) > 0);
  Vec3 p = si.position;
  if (front && !e.mesh.normals.empty()) {
    // Lift p onto the tangent planes of the vertex normals (Hanika 2021), with
    // the normals turned to the side si is faced to.
    const auto& tri = e.mesh.triangles[si.triangleId];
    const Vec3 &p0 = e.mesh.positions[tri[0]], &p1 = e.mesh.positions[tri[1]], &p2 = e.mesh.positions[tri[2]];
    Vec3 raw = (p1 - p0).cross(p2 - p0);
    float side = raw.dot(si.geometricNormal) >= 0 ? 1.f : -1.f;
    float b[3] = {1 - si.b1 - si.b2, si.b1, si.b2};
    Vec3 lift = Vec3::Zero();
    for (int k = 0; k < 3; ++k) {
      Vec3 n = side * e.mesh.normals[tri[k]];
      float h = (si.position - e.mesh.positions[tri[k]]).dot(n);
      if (h < 0) lift -= b[k] * h * n;
    }
    // The lifted point must stay above the triangle (it does for normals within 90 degrees).
    if (lift.dot(si.geometricNormal) > 0) p += lift;
  }
  float eps = embree_->epsilonScale + 1e-6f * p.cwiseAbs().maxCoeff();
  return p + (front ? eps : -eps) * si.geometricNormal;
}

bool Scene::arrivesFrom(const SurfaceInteraction& si, const Vec3& direction) const {
  if (si.geometricNormal.dot(direction) > 0) return true;
  return meshes_[si.meshId].horizon == Horizon::Shading && si.shading.z.dot(direction) > 0;
}

bool Scene::visible(const SurfaceInteraction& si, const Vec3& target) const {
  Vec3 dir = target - si.position;
  Vec3 o = spawnOrigin(si, dir);
  Vec3 d = target - o;
  float dist = d.norm();
  if (!(dist > 0)) return true;
  return !occluded(o, d / dist, dist * (1 - 1e-4f));
}

bool Scene::visibleToward(const SurfaceInteraction& si, const Vec3& direction) const {
  return !occluded(spawnOrigin(si, direction), direction);
}

Camera makeLookAtCamera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up,
                        double fovYDegrees, int width, int height) {
  Camera c;
  c.width = width, c.height = height;
  double f = 0.5 * height / std::tan(0.5 * fovYDegrees * M_PI / 180);
  c.K << f, 0, 0.5 * (width - 1), 0, f, 0.5 * (height - 1), 0, 0, 1;
  c.R = lookAtRotation(eye, target, up);
  c.t = -c.R * eye;
  return c;
}

}  // namespace dome::render
