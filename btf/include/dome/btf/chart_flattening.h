// Flattening of one disc-shaped chart to the plane: least-squares conformal
// maps (Lévy et al. 2002) with two pinned boundary vertices, refined by the
// local/global as-rigid-as-possible iteration (Liu et al. 2008), which brings
// the map to the surface's own scale. Both are solved with Eigen's sparse
// Cholesky (SimplicialLDLT) on the normal equations. The result is checked
// for flipped triangles and for boundary self-overlap.
#pragma once
#include "dome/datasets/mesh.h"

#include <Eigen/Core>

#include <vector>

namespace dome::btf {

struct ChartFlatteningOptions {
  int arapIterations = 15;  // 0 keeps the LSCM map (conformal, scale set by the pins)
};

// LSCM of a disc (triangles over local vertices, counter-clockwise seen from
// the outside). Pins the two boundary vertices farthest apart at their 3D
// distance, so a planar chart is reproduced exactly up to a rigid motion.
// The uv map is orientation preserving (counter-clockwise in uv).
std::vector<Eigen::Vector2d> flattenLscm(const std::vector<Eigen::Vector3d>& positions,
                                         const std::vector<Eigen::Vector3i>& triangles);

// ARAP refinement of uv in place, with one vertex fixed; iterations local/global steps.
void refineArap(const std::vector<Eigen::Vector3d>& positions, const std::vector<Eigen::Vector3i>& triangles,
                std::vector<Eigen::Vector2d>& uv, int iterations);

// Triangles whose uv signed area is not positive.
int countFlippedTriangles(const std::vector<Eigen::Vector3i>& triangles, const std::vector<Eigen::Vector2d>& uv);
// Whether two boundary edges that share no vertex cross in uv (with no flips
// and no crossing the map is injective).
bool boundaryOverlaps(const std::vector<Eigen::Vector3i>& triangles, const std::vector<Eigen::Vector2d>& uv);

// A chart cut out of a mesh, with its own vertex numbering, and its flattening.
struct FlatChart {
  std::vector<int> faces;                  // mesh faces
  std::vector<int> meshVertex;             // local vertex -> mesh vertex
  std::vector<Eigen::Vector3i> triangles;  // local vertex indices, one per face
  std::vector<Eigen::Vector3d> positions;  // per local vertex
  std::vector<Eigen::Vector2d> uv;         // per local vertex, in mesh units
  bool arap = false;                       // the ARAP refinement was kept
  int flipped = 0;                         // flipped triangles of the result
  bool overlaps = false;                   // boundary self-overlap of the result
  bool valid() const { return flipped == 0 && !overlaps; }
};

// Flattens a chart: LSCM, then ARAP when that keeps the map free of flips and
// overlaps (else the LSCM map is kept; valid() says whether that one is).
FlatChart flattenChart(const TriangleMesh& mesh, const std::vector<int>& faces, const ChartFlatteningOptions& options);

}  // namespace dome::btf
