#include "dome/eval/point_mesh_distance.h"

#include <embree3/rtcore.h>

#include <cmath>

namespace dome::eval {

Eigen::Vector3d closestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;  // vertex region a

  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;  // vertex region b

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;  // edge ab

  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;  // vertex region c

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;  // edge ac

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)  // edge bc
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);

  const double sum = va + vb + vc;
  if (!(sum > 0)) return a;  // degenerate triangle: every region test failed
  return a + ab * (vb / sum) + ac * (vc / sum);  // face region
}

namespace {

void tryTriangle(const TriangleMesh& mesh, int triangle, const Eigen::Vector3d& p, ClosestPoint& best) {
  const Eigen::Vector3i& t = mesh.triangles[size_t(triangle)];
  Eigen::Vector3d q = closestPointOnTriangle(p, mesh.positions[size_t(t[0])].cast<double>(),
                                             mesh.positions[size_t(t[1])].cast<double>(),
                                             mesh.positions[size_t(t[2])].cast<double>());
  double d = (q - p).norm();
  // Ties go to the lower triangle index, so the answer does not depend on traversal order.
  if (d < best.distance || (d == best.distance && triangle < best.triangle)) {
    best.distance = d;
    best.point = q;
    best.triangle = triangle;
  }
}

struct QueryState {
  const TriangleMesh* mesh;
  Eigen::Vector3d p;
  ClosestPoint best;
};

bool pointQueryCallback(RTCPointQueryFunctionArguments* args) {
  auto* state = static_cast<QueryState*>(args->userPtr);
  double before = state->best.distance;
  tryTriangle(*state->mesh, int(args->primID), state->p, state->best);
  if (state->best.distance < before) {
    // Shrink the search sphere, with slack for the float rounding of the query
    // point and radius, so Embree never culls a triangle as close as the best.
    const double slack = 1e-6 * (state->best.distance + state->p.cwiseAbs().maxCoeff());
    args->query->radius = float(state->best.distance + slack);
    return true;
  }
  return false;
}

}  // namespace

ClosestPoint closestPointBruteForce(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  ClosestPoint best;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) tryTriangle(mesh, int(i), p, best);
  return best;
}

PointMeshDistance::PointMeshDistance(const TriangleMesh& mesh) : mesh_(mesh), scene_(mesh) {}

ClosestPoint PointMeshDistance::closest(const Eigen::Vector3d& p) const {
  QueryState state{&mesh_, p, {}};
  RTCPointQuery query;
  query.x = float(p.x()), query.y = float(p.y()), query.z = float(p.z());
  query.time = 0.f;
  query.radius = std::numeric_limits<float>::infinity();
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(static_cast<RTCScene>(scene_.embreeScene()), &query, &context, pointQueryCallback, &state);
  return state.best;
}

}  // namespace dome::eval
