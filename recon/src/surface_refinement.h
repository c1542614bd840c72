// Refinement of marching-cubes vertices against the silhouettes (internal to
// marching_cubes.cpp; see marching_cubes.h and recon/README.md): each vertex
// moves along its edge to where the edge leaves the hull.
#pragma once
#include "dome/recon/marching_cubes.h"

#include <cstdint>
#include <vector>

namespace dome::recon::mc {

// Big scratch arrays: not zeroed unless asked, on huge pages where allowed.
template <typename T>
using Scratch = std::vector<T, UninitializedAllocator<T>>;

struct EdgeVertex {
  // Left uninitialised: the cell pass writes every record (in parallel),
  // so the serial zeroing of a value-initialised vector would be wasted.
  EdgeVertex() {}
  EdgeVertex(int i_, int j_, int k_, uint8_t axis_, uint8_t insideLow_)
      : i(i_), j(j_), k(k_), axis(axis_), insideLow(insideLow_) {}
  int i, j, k;  // the lower sample (padded grid: -1 .. n)
  uint8_t axis;
  uint8_t insideLow;
};

// The edge vertices grouped by bricks of kSize^3 lower samples, so that each
// brick finds its candidate views once.
struct EdgeBricks {
  static constexpr int kSize = 8;
  int bdx = 0, bdy = 0, bdz = 0;
  std::vector<uint32_t> start;  // per brick, its first entry of `order` (bricks + 1 entries)
  Scratch<uint32_t> order;      // vertex ids, brick by brick, in id order within a brick
  Scratch<EdgeVertex> records;  // their records, in the same order (read in sequence, not scattered)
  std::vector<uint32_t> busy;   // bricks with a vertex, by group of 4^3 bricks, then of 2^3
  std::vector<uint32_t> groupStart;  // per group of 4^3 bricks, its first entry of `busy` (+ end)
  size_t maxVertices = 0;            // in one brick
};

// Vertex ids run layer by layer (layerOffset[L]: the first of sample layer L - 1).
EdgeBricks groupIntoBricks(const VoxelGrid& grid, const EdgeVertex* edges, const std::vector<size_t>& layerOffset);

// positions[id] for every edge vertex: refined when `views` are given and
// options.refineSteps > 0, else the edge midpoint. Fills the refinement
// counters of `stats`.
void refineEdgeVertices(const VoxelGrid& grid, const EdgeBricks& bricks,
                        const SilhouetteViews* views, const CarveOptions& carve, const MarchingCubesOptions& options,
                        const CarveViewSets* viewSets, Eigen::Vector3f* positions, MarchingCubesStats& stats);

}  // namespace dome::recon::mc
