#include "dome/recon/marching_cubes.h"

#include "byte_bits.h"
#include "marching_cubes_table.h"
#include "surface_refinement.h"


#include <algorithm>
#include <array>
#include <chrono>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <stdexcept>
#include <string>

namespace dome::recon {

using namespace mc;

namespace {
// Bit rows of the padded occupancy: bit i + 1 of row (j, k) is voxel (i, j, k).
// (Scratch arrays: not zeroed; see UninitializedAllocator.)
struct BitVolume {
  int nx, ny, nz, words;
  Scratch<uint64_t> bits;
  std::vector<uint64_t> zero;
  const uint64_t* row(int j, int k) const {
    if (j < 0 || k < 0 || j >= ny || k >= nz) return zero.data();
    return &bits[(size_t(k) * ny + j) * words];
  }
};

// Whole 64-voxel runs of an occupancy row into its padded bit row (voxel i
// at bit i + 1; `out` zeroed), from 64 bits of "inside" per run; returns the
// voxels done. packRow64 takes 32 bytes per compare where the CPU has AVX2
// (chosen at run time), else 16 (SSE2).
template <typename Word64>
inline int packRuns(const uint8_t* in, int nx, uint64_t* out, Word64 word64) {
  int i = 0;
  for (; i + 64 <= nx; i += 64) {
    const uint64_t bits = word64(in + i);
    out[i >> 6] |= bits << 1;
    out[(i >> 6) + 1] |= bits >> 63;
  }
  return i;
}
#if defined(DOME_RECON_BYTE_BITS_AVX2)
__attribute__((target("avx2"))) int packRow64Avx2(const uint8_t* in, int nx, uint64_t* out) {
  int i = 0;
  for (; i + 64 <= nx; i += 64) {
    const uint64_t bits = detail::nonzeroBits64Avx2(in + i);
    out[i >> 6] |= bits << 1;
    out[(i >> 6) + 1] |= bits >> 63;
  }
  return i;
}
#endif
inline int packRow64(const uint8_t* in, int nx, uint64_t* out) {
#if defined(DOME_RECON_BYTE_BITS_AVX2)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return packRow64Avx2(in, nx, out);
#endif
#if defined(__SSE2__)
  return packRuns(in, nx, out, detail::nonzeroBits64Sse2);
#else
  return 0;
#endif
}

inline uint64_t shiftedWord(const uint64_t* r, int w, int words) {  // word w of (r >> 1)
  return (r[w] >> 1) | (w + 1 < words ? r[w + 1] << 63 : 0);
}
inline int bitAt(const uint64_t* r, int b) { return int((r[b >> 6] >> (b & 63)) & 1); }

template <typename F>
void forEachBit(uint64_t word, int w, F f) {
  while (word) {
    int b = __builtin_ctzll(word);
    f(w * 64 + b);
    word &= word - 1;
  }
}

// Where an edge's vertex id is found for the cell at (c, cj): map (x edges
// of the cell's lower / upper sample layer, y edges likewise, z edges), row
// cj + 1 + row, column c + column.
struct EdgeMap {
  int map, row, column;
};
constexpr EdgeMap kEdgeMap[12] = {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 1, 0}, {2, 0, 0}, {2, 0, 1},
                                  {3, 0, 0}, {3, 0, 1}, {4, 0, 0}, {4, 0, 1}, {4, 1, 0}, {4, 1, 1}};
// Vertex ids of layer ck + 1's x and y edges (maps 1 and 3) carry this flag;
// the maps keep them without it, so that they serve as the next layer's own.
constexpr int kNextLayer = 1 << 30;
constexpr std::array<int, 12> kEdgeFlag = [] {
  std::array<int, 12> flag{};
  for (int e = 0; e < 12; ++e) flag[size_t(e)] = kEdgeMap[e].map == 1 || kEdgeMap[e].map == 3 ? kNextLayer : 0;
  return flag;
}();

struct LayerMaps {
  std::vector<int> x[2], y[2], z;
};

class Extractor {
 public:
  Extractor(const Occupancy& occ) : occ_(occ) {
    const VoxelGrid& g = occ.grid;
    vol_.nx = g.dims.x(), vol_.ny = g.dims.y(), vol_.nz = g.dims.z();
    vol_.words = (vol_.nx + 2 + 63) / 64;
    vol_.bits.resize(size_t(vol_.ny) * vol_.nz * vol_.words);  // rows zeroed by their thread below
    vol_.zero.assign(vol_.words, 0);
    stride_ = vol_.nx + 2;
#pragma omp parallel for schedule(static)
    for (int row = 0; row < vol_.ny * vol_.nz; ++row) {
      const uint8_t* in = &occ.inside[size_t(row) * vol_.nx];
      uint64_t* out = &vol_.bits[size_t(row) * vol_.words];
      std::fill(out, out + vol_.words, uint64_t(0));
      int i = packRow64(in, vol_.nx, out);
#if defined(__SSE2__)
      // 16 voxels at a time: a byte compare and movemask.
      const __m128i zero = _mm_setzero_si128();
      for (; i + 16 <= vol_.nx; i += 16) {
        __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i));
        uint64_t bits = ~uint64_t(_mm_movemask_epi8(_mm_cmpeq_epi8(bytes, zero))) & 0xffffu;
        const int at = i + 1;  // bit of voxel i in the padded row
        out[at >> 6] |= bits << (at & 63);
        if ((at & 63) > 48) out[(at >> 6) + 1] |= bits >> (64 - (at & 63));
      }
#endif
      for (; i < vol_.nx; ++i)
        if (in[i]) out[(i + 1) >> 6] |= uint64_t(1) << ((i + 1) & 63);
    }
  }

  // Vertices owned by sample layer k: x and y edges in the layer, z edges to layer k + 1.
  template <typename Visit>
  void enumerateXY(int k, Visit visit) const {
    if (k < 0 || k >= vol_.nz) return;
    for (int j = 0; j < vol_.ny; ++j) {
      const uint64_t* r = vol_.row(j, k);
      for (int w = 0; w < vol_.words; ++w)
        forEachBit(r[w] ^ shiftedWord(r, w, vol_.words), w, [&](int c) { visit(0, c, j, bitAt(r, c)); });
    }
    for (int j = -1; j < vol_.ny; ++j) {
      const uint64_t *a = vol_.row(j, k), *b = vol_.row(j + 1, k);
      for (int w = 0; w < vol_.words; ++w) forEachBit(a[w] ^ b[w], w, [&](int c) { visit(1, c, j, bitAt(a, c)); });
    }
  }
  template <typename Visit>
  void enumerateZ(int k, Visit visit) const {
    for (int j = 0; j < vol_.ny; ++j) {
      const uint64_t *a = vol_.row(j, k), *b = vol_.row(j, k + 1);
      for (int w = 0; w < vol_.words; ++w) forEachBit(a[w] ^ b[w], w, [&](int c) { visit(2, c, j, bitAt(a, c)); });
    }
  }


  const BitVolume& volume() const { return vol_; }
  int stride() const { return stride_; }

 private:
  const Occupancy& occ_;
  BitVolume vol_;
  int stride_;
};

}  // namespace

CaseInfo marchingCubesCase(int configuration) {
  const Case& c = caseTable().at(configuration);
  return {int(c.triangles.size()), int(c.centroidLoops.size())};
}

TriangleMesh marchingCubes(const Occupancy& occ, const SilhouetteViews* views, const CarveOptions& carve,
                           const MarchingCubesOptions& options, MarchingCubesStats* stats, ProgressBar* progress,
                           const CarveViewSets* viewSets) {
  const std::vector<Case>& table = caseTable();
  const VoxelGrid& grid = occ.grid;
  using Clock = std::chrono::steady_clock;
  Clock::time_point phaseStart = Clock::now();
  double phase[5] = {};
  auto endPhase = [&](int n) {
    const Clock::time_point now = Clock::now();
    phase[n] = std::chrono::duration<double>(now - phaseStart).count();
    phaseStart = now;
  };
  if (grid.dims.maxCoeff() > EdgeVertex::kMaxSide)
    throw std::invalid_argument("marchingCubes: grids are limited to " + std::to_string(EdgeVertex::kMaxSide) +
                                " voxels per side");
  Extractor ex(occ);
  const BitVolume& vol = ex.volume();
  const int nz = vol.nz, ny = vol.ny, words = vol.words, stride = ex.stride();
  const int layers = nz + 1;  // sample layers -1 .. nz - 1 own vertices

  // Each layer numbers its own vertices from 0 (x and y edges, then z
  // edges) and the next layer's x and y vertices likewise, flagged by
  // kNextLayer; centroids are -1 - n. The layer offsets, known after the
  // pass, make them global (vertex ids run layer by layer).
  std::vector<std::vector<EdgeVertex>> layerEdges(layers);
  std::vector<std::vector<Eigen::Vector3i>> layerTriangles(layers);
  std::vector<std::vector<int>> layerCentroids(layers);  // per centroid: count, then vertex ids
  std::vector<size_t> layerCentroidCount(layers, 0), layerActive(layers, 0);

#pragma omp parallel
  {
    LayerMaps maps;
    const size_t mapSize = size_t(ny + 2) * stride;
    for (int s = 0; s < 2; ++s) maps.x[s].resize(mapSize), maps.y[s].resize(mapSize);
    maps.z.resize(mapSize);
    size_t lastLayerEdges = 0;
    // Layer L + 1's x/y records, made while indexing them for layer L: when
    // this thread's next layer is L + 1 it takes them and the next-layer
    // maps instead of enumerating that sample layer again. Work items are
    // runs of 8 layers for that.
    std::vector<EdgeVertex> nextEdges;
    int lastLayer = -2;
#pragma omp for schedule(dynamic, 8)
    for (int L = 0; L < layers; ++L) {
      const int ck = L - 1;
      // Own vertices (sample layer ck) get their records; layer ck + 1's x/y
      // vertices are only indexed here (they belong to the next layer).
      std::vector<EdgeVertex>& edges = layerEdges[L];
      // Layers change slowly: room for a quarter more than this thread's
      // last layer (reallocations were ~1% of a 512^3 run).
      const size_t room = lastLayerEdges + lastLayerEdges / 4 + 256;
      int id = 0;
      if (lastLayer == L - 1) {
        std::swap(maps.x[0], maps.x[1]), std::swap(maps.y[0], maps.y[1]);
        edges.swap(nextEdges);
        id = int(edges.size());
      } else {
        edges.reserve(room);
        ex.enumerateXY(ck, [&](int axis, int c, int j, int insideLow) {
          (axis == 0 ? maps.x[0] : maps.y[0])[size_t(j + 1) * stride + c] = id++;
          edges.emplace_back(c - 1, j, ck, uint8_t(axis), uint8_t(insideLow));
        });
      }
      lastLayer = L;
      ex.enumerateZ(ck, [&](int axis, int c, int j, int insideLow) {
        maps.z[size_t(j + 1) * stride + c] = id++;
        edges.emplace_back(c - 1, j, ck, uint8_t(axis), uint8_t(insideLow));
      });
      int nextId = 0;  // without kNextLayer (added when read)
      nextEdges.clear();
      nextEdges.reserve(room);
      ex.enumerateXY(ck + 1, [&](int axis, int c, int j, int insideLow) {
        (axis == 0 ? maps.x[1] : maps.y[1])[size_t(j + 1) * stride + c] = nextId++;
        nextEdges.emplace_back(c - 1, j, ck + 1, uint8_t(axis), uint8_t(insideLow));
      });

      const int* mapOf[5] = {maps.x[0].data(), maps.x[1].data(), maps.y[0].data(), maps.y[1].data(), maps.z.data()};
      std::vector<Eigen::Vector3i>& tris = layerTriangles[L];
      // A closed mesh has ~2 triangles per vertex; the room left over is
      // address space, not memory, until written.
      tris.reserve(2 * edges.size() + edges.size() / 8 + 64);
      std::vector<int>& centroids = layerCentroids[L];
      size_t centroidCount = 0, active = 0;
      for (int cj = -1; cj < ny; ++cj) {
        const uint64_t *r00 = vol.row(cj, ck), *r10 = vol.row(cj + 1, ck), *r01 = vol.row(cj, ck + 1),
                       *r11 = vol.row(cj + 1, ck + 1);
        // Per edge of a cell in this row, its map entry for column 0.
        const int* edgeMap[12];
        for (int e = 0; e < 12; ++e)
          edgeMap[e] = mapOf[kEdgeMap[e].map] + size_t(cj + 1 + kEdgeMap[e].row) * stride + kEdgeMap[e].column;
        for (int w = 0; w < words; ++w) {
          const uint64_t s00 = shiftedWord(r00, w, words), s10 = shiftedWord(r10, w, words),
                         s01 = shiftedWord(r01, w, words), s11 = shiftedWord(r11, w, words);
          const uint64_t any = r00[w] | r10[w] | r01[w] | r11[w] | s00 | s10 | s01 | s11;
          const uint64_t all = r00[w] & r10[w] & r01[w] & r11[w] & s00 & s10 & s01 & s11;
          forEachBit(any & ~all, w, [&](int c) {
            if (c > vol.nx) return;
            int config = bitAt(r00, c) | bitAt(r00, c + 1) << 1 | bitAt(r10, c) << 2 | bitAt(r10, c + 1) << 3 |
                         bitAt(r01, c) << 4 | bitAt(r01, c + 1) << 5 | bitAt(r11, c) << 6 | bitAt(r11, c + 1) << 7;
            const Case& cs = table[config];
            ++active;
            int local[16];
            for (int n = 0; n < cs.crossingCount; ++n) {
              const int e = cs.crossing[n];
              local[e] = edgeMap[e][c] + kEdgeFlag[size_t(e)];
            }
            for (int n = 0; n < cs.centroidCount; ++n) {
              // Layer-local centroid ids are encoded as -1 - id until offsets are known.
              local[12 + n] = -1 - int(centroidCount++);
              centroids.push_back(int(cs.centroidLoops[n].size()));
              for (uint8_t e : cs.centroidLoops[n]) centroids.push_back(local[e]);
            }
            for (int n = 0; n < cs.triangleCount; ++n)
              tris.emplace_back(local[cs.flat[n][0]], local[cs.flat[n][1]], local[cs.flat[n][2]]);
          });
        }
      }
      lastLayerEdges = edges.size();
      layerCentroidCount[L] = centroidCount;
      layerActive[L] = active;
      advance(progress);
    }
  }

  std::vector<size_t> layerOffset(layers + 2, 0);
  for (int L = 0; L < layers; ++L) layerOffset[L + 1] = layerOffset[L] + layerEdges[L].size();
  layerOffset[layers + 1] = layerOffset[layers];
  const size_t edgeVertexCount = layerOffset[layers];
  endPhase(0);
  // Refine the edge vertices, grouped by 16^3 bricks of lower samples so that
  // each brick classifies the views once and each vertex tests only the
  // views that can reject a point of its brick.
  TriangleMesh mesh;
  std::vector<size_t> centroidOffset(layers + 1, 0);
  for (int L = 0; L < layers; ++L) centroidOffset[L + 1] = centroidOffset[L] + layerCentroidCount[L];
  const size_t centroidTotal = centroidOffset[layers];
  mesh.positions.resize(edgeVertexCount + centroidTotal);

  const EdgeBricks bricks = groupIntoBricks(grid, layerEdges, layerOffset);
  endPhase(1);
  MarchingCubesStats refineStats;
  refineEdgeVertices(grid, bricks, views, carve, options, viewSets, mesh.positions.data(),
                     refineStats);
  endPhase(2);
  // Centroids, then triangles with centroid ids resolved, in layer order,
  // and the area-weighted vertex normals. Layer L's triangles touch only its
  // own vertices and layer L + 1's x and y edge vertices, so the even layers
  // run in parallel, then the odd ones: no two threads add to one vertex,
  // and each vertex sums its terms in an order fixed by the mesh alone (not
  // the thread count). The serial computeVertexNormals sums the same terms
  // in triangle order: equal up to rounding.
  size_t triangleTotal = 0;
  for (const auto& t : layerTriangles) triangleTotal += t.size();
  std::vector<size_t> triangleOffset(layers + 1, 0);
  for (int L = 0; L < layers; ++L) triangleOffset[L + 1] = triangleOffset[L] + layerTriangles[L].size();
  mesh.triangles.resize(triangleTotal);
  mesh.normals.resize(mesh.positions.size());  // Eigen vectors: not initialised
  const size_t vertexTotal = mesh.positions.size();
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (size_t v = 0; v < vertexTotal; ++v) mesh.normals[v].setZero();
    for (int parity = 0; parity < 2; ++parity) {
#pragma omp for schedule(dynamic, 2)
      for (int half = 0; half < (layers + 1 - parity) / 2; ++half) {
        const int L = 2 * half + parity;
        const std::vector<int>& cents = layerCentroids[L];
        auto resolveEdge = [&](int id) {
          return id >= kNextLayer ? int(layerOffset[L + 1]) + (id - kNextLayer) : int(layerOffset[L]) + id;
        };
        size_t local = 0;
        for (size_t p = 0; p < cents.size(); ++local) {
          int count = cents[p++];
          Eigen::Vector3f sum = Eigen::Vector3f::Zero();
          for (int m = 0; m < count; ++m) sum += mesh.positions[resolveEdge(cents[p++])];
          mesh.positions[edgeVertexCount + centroidOffset[L] + local] = sum / float(count);
        }
        auto resolve = [&](int id) {
          return id >= 0 ? resolveEdge(id) : int(edgeVertexCount + centroidOffset[L]) + (-1 - id);
        };
        for (size_t n = 0; n < layerTriangles[L].size(); ++n) {
          const Eigen::Vector3i& t = layerTriangles[L][n];
          const int a = resolve(t[0]), b = resolve(t[1]), c = resolve(t[2]);
          mesh.triangles[triangleOffset[L] + n] = {a, b, c};
          // The cross product's length is twice the area: area weighting for free.
          const Eigen::Vector3f normal =
              (mesh.positions[b] - mesh.positions[a]).cross(mesh.positions[c] - mesh.positions[a]);
          mesh.normals[a] += normal, mesh.normals[b] += normal, mesh.normals[c] += normal;
        }
      }
    }
  }
  endPhase(3);
#pragma omp parallel for schedule(static)
  for (size_t v = 0; v < vertexTotal; ++v) mesh.normals[v] = unitVertexNormal(mesh.normals[v]);
  endPhase(4);
  if (stats) {
    stats->extractSeconds = phase[0], stats->groupSeconds = phase[1], stats->refineSeconds = phase[2];
    stats->finishSeconds = phase[3], stats->normalSeconds = phase[4];
    stats->activeCells = 0;
    for (size_t a : layerActive) stats->activeCells += a;
    stats->edgeVertices = edgeVertexCount;
    stats->centroidVertices = centroidTotal;
    stats->refinedVertices = refineStats.refinedVertices;
    stats->refinedBricks = refineStats.refinedBricks, stats->derivedBricks = refineStats.derivedBricks;
    stats->candidateViews = refineStats.candidateViews;
    stats->endTests = refineStats.endTests, stats->endRejections = refineStats.endRejections;
    stats->walks = refineStats.walks, stats->bisections = refineStats.bisections;
  }
  return mesh;
}

}  // namespace dome::recon
