// Marching cubes (Lorensen & Cline 1987) over a binary occupancy padded with
// one layer of outside voxels, so the surface is always closed. Ambiguous
// faces are always resolved the same way, by the face alone (the inside
// corners of a face with a diagonal pair are kept apart, as in Montani et
// al.'s "modified look-up table" of 1994): neighbouring cubes agree on every
// shared face, which makes the mesh watertight, 2-manifold and consistently
// oriented by construction. The case table is derived from that face rule.
//
// Vertices sit on the edges between an inside and an outside voxel centre.
// With silhouettes given, each is moved to where the edge leaves the hull
// (the first point a view, or k+1 views with tolerance k, rejects): exactly,
// by a pixel walk along the projected edge, in undistorted views; by
// bisection in distorted ones. Vertices then lie on the hull's surface
// instead of at edge midpoints. The output does not depend on the thread count.
#pragma once
#include "dome/datasets/mesh.h"
#include "dome/datasets/progress.h"
#include "dome/recon/carve.h"
#include "dome/recon/silhouette_views.h"
#include "dome/recon/voxel_grid.h"

namespace dome::recon {

struct MarchingCubesOptions {
  int refineSteps = 10;  // bisection steps per vertex in distorted views (edge length / 2^steps); 0: midpoints
};

struct MarchingCubesStats {
  size_t activeCells = 0;
  size_t edgeVertices = 0, centroidVertices = 0;
  size_t refinedVertices = 0;  // vertices some view moved off the midpoint
  size_t refinedBricks = 0, derivedBricks = 0;  // 16^3 bricks refined; of them, candidate views classified here
  size_t candidateViews = 0;                    // summed over the bricks
  // Batched refinement (no tolerance): outside-end tests (end, view), those
  // that rejected, pixel walks (edge, view) and the bisections among them.
  size_t endTests = 0, endRejections = 0, walks = 0, bisections = 0;
  // Wall seconds per phase: bit packing and cells, grouping edges into
  // bricks, refinement, centroids and triangles, normals.
  double extractSeconds = 0, groupSeconds = 0, refineSeconds = 0, finishSeconds = 0, normalSeconds = 0;
};

// `views` may be null: vertices stay at edge midpoints. `carve` must be the
// options the occupancy was carved with (the tolerance picks the k+1-th exit).
// `viewSets`, when given, must be carveHierarchical's side output for this
// occupancy and these views: refinement then takes each brick's candidate
// views from it instead of classifying them (same mesh, bit for bit; it is
// ignored when it does not fit the grid, the views or the tolerance).
TriangleMesh marchingCubes(const Occupancy& occupancy, const SilhouetteViews* views, const CarveOptions& carve = {},
                           const MarchingCubesOptions& options = {}, MarchingCubesStats* stats = nullptr,
                           ProgressBar* progress = nullptr, const CarveViewSets* viewSets = nullptr);

// For tests: the number of triangles and centroid vertices the case table
// gives a configuration of the 8 corners (bit c: corner (c & 1, c >> 1 & 1, c >> 2 & 1)).
struct CaseInfo {
  int triangles = 0;
  int centroids = 0;
};
CaseInfo marchingCubesCase(int configuration);

}  // namespace dome::recon
