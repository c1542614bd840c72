// The marching-cubes case table (internal to marching_cubes.cpp): built at
// start-up from one face rule, so that neighbouring cubes agree on every
// shared face (see marching_cubes.h).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

namespace dome::recon::mc {

// Cube corners c = x | y << 1 | z << 2; edges by axis, then by the other two
// coordinates (the first of them in the low bit).
constexpr int kEdgeCorners[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                     {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

struct Case {
  // Triangles of local vertex ids: 0-11 edges, 12 + n the centroid of centroid loop n.
  std::vector<std::array<uint8_t, 3>> triangles;
  std::vector<std::vector<uint8_t>> centroidLoops;  // edges averaged into each centroid vertex
  // The same, flat for the cell pass: the crossing edges, and the triangles
  // (at most 12: a loop of n edges gives n - 2 or n triangles, over <= 12 edges).
  uint8_t crossingCount = 0, crossing[12] = {};
  uint8_t triangleCount = 0, flat[12][3] = {};
  uint8_t centroidCount = 0;  // centroidLoops.size()
};

// The 256 cases, by configuration (bit c: corner c inside).
const std::vector<Case>& caseTable();

}  // namespace dome::recon::mc
