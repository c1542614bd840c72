// Exact distance from points to a triangle mesh: Embree's BVH point queries
// (rtcPointQuery) with an exact closest-point-on-triangle callback, and the
// brute-force scan over all triangles that tests and benchmarks compare with.
#pragma once
#include "dome/datasets/mesh.h"
#include "dome/datasets/ray_caster.h"

#include <Eigen/Core>
#include <limits>

namespace dome::eval {

struct ClosestPoint {
  double distance = std::numeric_limits<double>::infinity();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  int triangle = -1;
  bool valid() const { return triangle >= 0; }
};

// Closest point to p on triangle (a, b, c), by the Voronoi regions of its
// vertices, edges and face (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d closestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// Every triangle tried: O(triangles) per query; the reference for tests.
ClosestPoint closestPointBruteForce(const TriangleMesh& mesh, const Eigen::Vector3d& p);

// Point-to-mesh queries through Embree's BVH. Thread-safe once built.
class PointMeshDistance {
 public:
  explicit PointMeshDistance(const TriangleMesh& mesh);  // the mesh is copied
  ClosestPoint closest(const Eigen::Vector3d& p) const;
  const TriangleMesh& mesh() const { return mesh_; }

 private:
  TriangleMesh mesh_;
  RayCaster scene_;
};

}  // namespace dome::eval
