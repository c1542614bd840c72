// Refinement of marching-cubes vertices against the silhouettes (internal to
// marching_cubes.cpp; see marching_cubes.h and recon/README.md): each vertex
// moves along its edge to where the edge leaves the hull.
#pragma once
#include "dome/recon/marching_cubes.h"

#include <cstdint>
#include <vector>

namespace dome::recon::mc {

// Big scratch arrays: not zeroed unless asked (UninitializedAllocator).
template <typename T>
using Scratch = std::vector<T, UninitializedAllocator<T>>;

struct EdgeVertex {
  EdgeVertex() {}  // uninitialised
  EdgeVertex(int i_, int j_, int k_, uint8_t axis_, uint8_t insideLow_)
      : i(int16_t(i_)), j(int16_t(j_)), k(int16_t(k_)), axis(axis_), insideLow(insideLow_) {}
  // The lower sample (padded grid: -1 .. n; marchingCubes takes grids up to
  // kMaxSide per side). 8 bytes: there is one per vertex, written fresh
  // each run.
  int16_t i, j, k;
  uint8_t axis;
  uint8_t insideLow;
  static constexpr int kMaxSide = 32000;
};

// The edge vertices grouped by bricks of kSize^3 lower samples, so that each
// brick finds its candidate views once.
struct EdgeBricks {
  // 16^3: 8^3 bricks made ~10% more work per vertex (more calls and
  // fewer lanes per batch test for the same tests).
  static constexpr int kBits = 4, kSize = 1 << kBits;
  static_assert(3 * kBits + 3 <= 16, "the codes below: kBits per local coordinate, axis and side in 16 bits");
  int bdx = 0, bdy = 0, bdz = 0;
  std::vector<uint32_t> start;  // per brick, its first entry of `order` (bricks + 1 entries)
  Scratch<uint32_t> order;      // vertex ids, brick by brick, in id order within a brick
  // Their records relative to the brick, in the same order (read in
  // sequence, not scattered, and 2 bytes instead of 8): see local().
  Scratch<uint16_t> codes;
  static uint16_t code(const EdgeVertex& v) {
    return uint16_t(((v.i + 1) & (kSize - 1)) | ((v.j + 1) & (kSize - 1)) << kBits |
                    ((v.k + 1) & (kSize - 1)) << 2 * kBits | v.axis << 3 * kBits | v.insideLow << (3 * kBits + 2));
  }
  // The record of entry `code` of brick (bi, bj, bk).
  static EdgeVertex local(uint16_t code, int bi, int bj, int bk) {
    const int m = kSize - 1;
    return {kSize * bi - 1 + (code & m), kSize * bj - 1 + (code >> kBits & m), kSize * bk - 1 + (code >> 2 * kBits & m),
            uint8_t(code >> 3 * kBits & 3), uint8_t(code >> (3 * kBits + 2) & 1)};
  }
  // Brick b's group of 4^3 bricks, and its group of 2^3 within that (as
  // group * 8 + octant): the orders of `busy` and of the refinement.
  size_t groupOf(uint32_t b) const {
    const int bi = int(b % uint32_t(bdx)), bj = int((b / uint32_t(bdx)) % uint32_t(bdy)),
              bk = int(b / (uint32_t(bdx) * uint32_t(bdy)));
    return (size_t(bk >> 2) * size_t((bdy + 3) >> 2) + size_t(bj >> 2)) * size_t((bdx + 3) >> 2) + size_t(bi >> 2);
  }
  size_t halfOf(uint32_t b) const {
    const int bi = int(b % uint32_t(bdx)), bj = int((b / uint32_t(bdx)) % uint32_t(bdy)),
              bk = int(b / (uint32_t(bdx) * uint32_t(bdy)));
    return groupOf(b) * 8 + size_t(((bk >> 1) & 1) * 4 + ((bj >> 1) & 1) * 2 + ((bi >> 1) & 1));
  }
  std::vector<uint32_t> busy;   // bricks with a vertex, by group of 4^3 bricks, then of 2^3
  std::vector<uint32_t> groupStart;  // per group of 4^3 bricks, its first entry of `busy` (+ end)
  size_t maxVertices = 0;            // in one brick
};

// Vertex ids run layer by layer (layerOffset[L]: the first of sample layer L - 1).
// Layer L's records are layerEdges[L], vertex ids layerOffset[L] + n.
EdgeBricks groupIntoBricks(const VoxelGrid& grid, const std::vector<std::vector<EdgeVertex>>& layerEdges,
                           const std::vector<size_t>& layerOffset);

// positions[id] for every edge vertex: refined when `views` are given and
// options.refineSteps > 0, else the edge midpoint. Fills the refinement
// counters of `stats`.
void refineEdgeVertices(const VoxelGrid& grid, const EdgeBricks& bricks,
                        const SilhouetteViews* views, const CarveOptions& carve, const MarchingCubesOptions& options,
                        const CarveViewSets* viewSets, Eigen::Vector3f* positions, MarchingCubesStats& stats);

}  // namespace dome::recon::mc
