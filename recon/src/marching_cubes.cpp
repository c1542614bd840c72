#include "dome/recon/marching_cubes.h"

#include "edge_exit.h"
#include "marching_cubes_table.h"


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

namespace dome::recon {

using namespace mc;

namespace {
// Vertices are refined in bricks of kBrick^3 lower samples: each brick
// classifies the views once (larger: fewer classifications, more candidate views).
constexpr int kBrick = 8;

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

// Bit rows of the padded occupancy: bit i + 1 of row (j, k) is voxel (i, j, k).
// Big scratch arrays: not zeroed unless asked, on huge pages where allowed
// (their page faults were ~10% of a 512^3 run).
template <typename T>
using Scratch = std::vector<T, UninitializedAllocator<T>>;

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
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target("avx2"))) int packRow64Avx2(const uint8_t* in, int nx, uint64_t* out) {
  const __m256i zero = _mm256_setzero_si256();
  int i = 0;
  for (; i + 64 <= nx; i += 64) {
    const uint64_t lo = uint32_t(_mm256_movemask_epi8(
        _mm256_cmpeq_epi8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(in + i)), zero)));
    const uint64_t hi = uint32_t(_mm256_movemask_epi8(
        _mm256_cmpeq_epi8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(in + i + 32)), zero)));
    const uint64_t bits = ~(lo | hi << 32);
    out[i >> 6] |= bits << 1;
    out[(i >> 6) + 1] |= bits >> 63;
  }
  return i;
}
#endif
inline int packRow64(const uint8_t* in, int nx, uint64_t* out) {
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return packRow64Avx2(in, nx, out);
#endif
#if defined(__SSE2__)
  return packRuns(in, nx, out, [](const uint8_t* p) {
    const __m128i zero = _mm_setzero_si128();
    uint64_t outside = 0;
    for (int q = 0; q < 4; ++q)
      outside |= uint64_t(uint32_t(_mm_movemask_epi8(
                     _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * q)), zero))))
                 << (16 * q);
    return ~outside;
  });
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

struct LayerMaps {
  std::vector<int> x[2], y[2], z;
};

class Extractor {
 public:
  Extractor(const Occupancy& occ) : occ_(occ) {
    const VoxelGrid& g = occ.grid;
    vol_.nx = g.dims.x(), vol_.ny = g.dims.y(), vol_.nz = g.dims.z();
    vol_.words = (vol_.nx + 2 + 63) / 64;
    vol_.bits.assign(size_t(vol_.ny) * vol_.nz * vol_.words, 0);
    vol_.zero.assign(vol_.words, 0);
    stride_ = vol_.nx + 2;
#pragma omp parallel for schedule(static)
    for (int row = 0; row < vol_.ny * vol_.nz; ++row) {
      const uint8_t* in = &occ.inside[size_t(row) * vol_.nx];
      uint64_t* out = &vol_.bits[size_t(row) * vol_.words];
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

  size_t countLayer(int k) const {
    size_t n = 0;
    enumerateXY(k, [&](int, int, int, int) { ++n; });
    enumerateZ(k, [&](int, int, int, int) { ++n; });
    return n;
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
  Extractor ex(occ);
  const BitVolume& vol = ex.volume();
  const int nz = vol.nz, ny = vol.ny, words = vol.words, stride = ex.stride();
  const int layers = nz + 1;  // sample layers -1 .. nz - 1 own vertices

  std::vector<size_t> layerCount(layers + 1, 0);
#pragma omp parallel for schedule(dynamic, 4)
  for (int L = 0; L < layers; ++L) layerCount[L] = ex.countLayer(L - 1);
  std::vector<size_t> layerOffset(layers + 2, 0);
  for (int L = 0; L <= layers; ++L) layerOffset[L + 1] = layerOffset[L] + layerCount[L];
  const size_t edgeVertexCount = layerOffset[layers];

  Scratch<EdgeVertex> edgeVertices(edgeVertexCount);
  std::vector<std::vector<Eigen::Vector3i>> layerTriangles(layers);
  std::vector<std::vector<int>> layerCentroids(layers);  // per centroid: count, then vertex ids
  std::vector<size_t> layerCentroidCount(layers, 0), layerActive(layers, 0);

#pragma omp parallel
  {
    LayerMaps maps;
    const size_t mapSize = size_t(ny + 2) * stride;
    for (int s = 0; s < 2; ++s) maps.x[s].resize(mapSize), maps.y[s].resize(mapSize);
    maps.z.resize(mapSize);
#pragma omp for schedule(dynamic, 1)
    for (int L = 0; L < layers; ++L) {
      const int ck = L - 1;
      // Own vertices (sample layer ck) get their records; layer ck + 1's x/y
      // vertices are only indexed (they belong to the next work item).
      size_t id = layerOffset[L];
      ex.enumerateXY(ck, [&](int axis, int c, int j, int insideLow) {
        (axis == 0 ? maps.x[0] : maps.y[0])[size_t(j + 1) * stride + c] = int(id);
        edgeVertices[id++] = {axis == 0 ? c - 1 : c - 1, j, ck, uint8_t(axis), uint8_t(insideLow)};
      });
      ex.enumerateZ(ck, [&](int axis, int c, int j, int insideLow) {
        maps.z[size_t(j + 1) * stride + c] = int(id);
        edgeVertices[id++] = {c - 1, j, ck, uint8_t(axis), uint8_t(insideLow)};
      });
      size_t nextId = layerOffset[L + 1];
      ex.enumerateXY(ck + 1, [&](int axis, int c, int j, int) {
        (axis == 0 ? maps.x[1] : maps.y[1])[size_t(j + 1) * stride + c] = int(nextId++);
      });

      const int* mapOf[5] = {maps.x[0].data(), maps.x[1].data(), maps.y[0].data(), maps.y[1].data(), maps.z.data()};
      std::vector<Eigen::Vector3i>& tris = layerTriangles[L];
      tris.reserve(2 * (layerOffset[L + 1] - layerOffset[L]) + 64);  // a closed mesh has ~2 triangles per vertex
      std::vector<int>& centroids = layerCentroids[L];
      size_t centroidCount = 0, active = 0;
      for (int cj = -1; cj < ny; ++cj) {
        const uint64_t *r00 = vol.row(cj, ck), *r10 = vol.row(cj + 1, ck), *r01 = vol.row(cj, ck + 1),
                       *r11 = vol.row(cj + 1, ck + 1);
        for (int w = 0; w < words; ++w) {
          uint64_t any = r00[w] | r10[w] | r01[w] | r11[w];
          uint64_t all = r00[w] & r10[w] & r01[w] & r11[w];
          uint64_t anyNext = shiftedWord(r00, w, words) | shiftedWord(r10, w, words) | shiftedWord(r01, w, words) |
                             shiftedWord(r11, w, words);
          uint64_t allNext = shiftedWord(r00, w, words) & shiftedWord(r10, w, words) & shiftedWord(r01, w, words) &
                             shiftedWord(r11, w, words);
          uint64_t activeBits = (any | anyNext) & ~(all & allNext);
          forEachBit(activeBits, w, [&](int c) {
            if (c > vol.nx) return;
            int config = bitAt(r00, c) | bitAt(r00, c + 1) << 1 | bitAt(r10, c) << 2 | bitAt(r10, c + 1) << 3 |
                         bitAt(r01, c) << 4 | bitAt(r01, c + 1) << 5 | bitAt(r11, c) << 6 | bitAt(r11, c + 1) << 7;
            const Case& cs = table[config];
            ++active;
            int local[16];
            for (int n = 0; n < cs.crossingCount; ++n) {
              const int e = cs.crossing[n];
              const EdgeMap& em = kEdgeMap[e];
              local[e] = mapOf[em.map][size_t(cj + 1 + em.row) * stride + c + em.column];
            }
            for (size_t n = 0; n < cs.centroidLoops.size(); ++n) {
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
      layerCentroidCount[L] = centroidCount;
      layerActive[L] = active;
      advance(progress);
    }
  }

  endPhase(0);
  // Refine the edge vertices, grouped by 8^3 bricks of lower samples so that
  // each brick classifies the views once and each vertex tests only the
  // views that can reject a point of its brick.
  TriangleMesh mesh;
  std::vector<size_t> centroidOffset(layers + 1, 0);
  for (int L = 0; L < layers; ++L) centroidOffset[L + 1] = centroidOffset[L] + layerCentroidCount[L];
  const size_t centroidTotal = centroidOffset[layers];
  mesh.positions.resize(edgeVertexCount + centroidTotal);

  const int B = kBrick;
  const int bdx = grid.dims.x() / B + 1, bdy = grid.dims.y() / B + 1, bdz = grid.dims.z() / B + 1;
  const size_t bricks = size_t(bdx) * bdy * bdz;
  auto brickOf = [&](const EdgeVertex& v) {
    return (size_t((v.k + 1) / B) * bdy + ((v.j + 1) / B)) * bdx + ((v.i + 1) / B);
  };
  // Layer L's vertices (lower sample k = L - 1) all lie in brick slab L / B,
  // and vertex ids run layer by layer: each slab's counting sort is its own
  // work item (the order is the serial one, whatever the thread count).
  std::vector<uint32_t> brickStart(bricks + 1, 0);
  Scratch<uint32_t> order(edgeVertexCount);
  const size_t slabBricks = size_t(bdx) * bdy;
  auto slabVertices = [&](int s, size_t& first, size_t& last) {
    const int L0 = std::min(s * B, layers), L1 = std::min(s * B + B, layers);
    first = layerOffset[L0], last = layerOffset[L1];
  };
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < bdz; ++s) {
    size_t first, last;
    slabVertices(s, first, last);
    for (size_t n = first; n < last; ++n) ++brickStart[brickOf(edgeVertices[n]) + 1];
  }
  for (size_t b = 0; b < bricks; ++b) brickStart[b + 1] += brickStart[b];
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < bdz; ++s) {
    size_t first, last;
    slabVertices(s, first, last);
    std::vector<uint32_t> fillPos(brickStart.begin() + s * slabBricks, brickStart.begin() + (s + 1) * slabBricks);
    for (size_t n = first; n < last; ++n) order[fillPos[brickOf(edgeVertices[n]) - s * slabBricks]++] = uint32_t(n);
  }
  std::vector<uint32_t> busyBricks;
  size_t maxBrickVertices = 0;
  for (size_t b = 0; b < bricks; ++b)
    if (brickStart[b + 1] > brickStart[b]) {
      busyBricks.push_back(uint32_t(b));
      maxBrickVertices = std::max<size_t>(maxBrickVertices, brickStart[b + 1] - brickStart[b]);
    }

  // Busy bricks ordered by group of 4^3 bricks, then by group of 2^3.
  auto groupOf = [&](uint32_t b) {
    const int bi = int(b % bdx), bj = int((b / bdx) % bdy), bk = int(b / (size_t(bdx) * bdy));
    return (size_t(bk >> 2) * ((bdy + 3) >> 2) + (bj >> 2)) * ((bdx + 3) >> 2) + (bi >> 2);
  };
  auto halfOf = [&](uint32_t b) {
    const int bi = int(b % bdx), bj = int((b / bdx) % bdy), bk = int(b / (size_t(bdx) * bdy));
    return groupOf(b) * 8 + ((bk >> 1) & 1) * 4 + ((bj >> 1) & 1) * 2 + ((bi >> 1) & 1);
  };
  std::stable_sort(busyBricks.begin(), busyBricks.end(), [&](uint32_t a, uint32_t b) { return halfOf(a) < halfOf(b); });
  std::vector<uint32_t> groupStart;
  for (uint32_t n = 0; n < busyBricks.size(); ++n)
    if (n == 0 || groupOf(busyBricks[n]) != groupOf(busyBricks[n - 1])) groupStart.push_back(n);
  groupStart.push_back(uint32_t(busyBricks.size()));

  endPhase(1);
  const bool refine = views && views->size() > 0 && options.refineSteps > 0;
  // The carver's view sets, when they belong to this grid and these views
  // (tolerance 0 only; the fast path below is for tolerance 0).
  const bool fromSets = refine && viewSets && !viewSets->empty() && carve.tolerance == 0 &&
                        viewSets->dims == grid.dims && viewSets->views == views->size() &&
                        viewSets->words == int((views->size() + 63) / 64);
  const Eigen::AlignedBox3d gridBox = grid.box();
  size_t refined = 0, refinedBricks = 0, derivedBricks = 0, candidateViews = 0;
#pragma omp parallel reduction(+ : refined, refinedBricks, derivedBricks, candidateViews)
  {
    std::vector<uint16_t> candidates;
    std::vector<double> exits;
    std::vector<int> slot(size_t(B + 1) * (B + 1) * (B + 1), -1);
    std::vector<uint16_t> usedSlots;
    std::vector<double> px, py, pz;
    std::vector<uint64_t> rejected, candidateLanes, setLanes, unionBits;
    std::vector<uint32_t> vertexPoint(maxBrickVertices), pointEdgeStart, fillAt;
    std::vector<uint32_t> pointEdges(maxBrickVertices), list(maxBrickVertices);
    std::vector<uint32_t> setIds;  // distinct view sets of the brick's outside ends
    std::vector<uint16_t> viewCandidate(fromSets ? views->size() : 0);  // view -> its place in candidates
    std::vector<uint8_t> pointSet;  // per point: its set's place in setIds
    std::vector<double> ends[6], seg[6], proj[6], best(maxBrickVertices);
    for (int d = 0; d < 6; ++d)
      ends[d].resize(maxBrickVertices), seg[d].resize(maxBrickVertices), proj[d].resize(maxBrickVertices);
    std::vector<uint8_t> hit(maxBrickVertices);
    // Views classified per group of 4^3 bricks, then per 2^3 bricks, then
    // per brick, each level testing only the views mixed for the one above.
    std::vector<uint16_t> groupViews, halfViews;
    int groupRejected = 0, halfRejected = 0;
    size_t groupDone = ~size_t(0), halfDone = ~size_t(0);  // which group / half the lists are for
    auto classify = [&](int i0, int j0, int k0, int size, const std::vector<uint16_t>* parent,
                        std::vector<uint16_t>& mixed, int& rejected) {
      mixed.clear();
      rejected = 0;
      Eigen::AlignedBox3d box(grid.center(B * i0 - 1, B * j0 - 1, B * k0 - 1),
                              grid.center(B * (i0 + size) - 1, B * (j0 + size) - 1, B * (k0 + size) - 1));
      const size_t count = parent ? parent->size() : views->size();
      for (size_t n = 0; n < count; ++n) {
        const uint16_t v = parent ? (*parent)[n] : uint16_t(n);
        Coverage c = views->classifyCenters(v, box);
        if (c == Coverage::Outside) ++rejected;
        else if (c == Coverage::Mixed) mixed.push_back(v);
      }
    };
#pragma omp for schedule(dynamic, 1)
    for (size_t gn = 0; gn < groupStart.size() - 1; ++gn)
    for (uint32_t n = groupStart[gn]; n < groupStart[gn + 1]; ++n) {
      const uint32_t b = busyBricks[n];
      const int bi = int(b % bdx), bj = int((b / bdx) % bdy), bk = int(b / (size_t(bdx) * bdy));
      candidates.clear();
      int preRejected = 0;
      // The brick's candidate views, classified from the groups down.
      auto derive = [&] {
        ++derivedBricks;
        if (groupDone != groupOf(b)) {
          classify(bi & ~3, bj & ~3, bk & ~3, 4, nullptr, groupViews, groupRejected);
          groupDone = groupOf(b), halfDone = ~size_t(0);
        }
        if (halfDone != halfOf(b)) {
          classify(bi & ~1, bj & ~1, bk & ~1, 2, &groupViews, halfViews, halfRejected);
          halfDone = halfOf(b);
        }
        classify(bi, bj, bk, 1, &halfViews, candidates, preRejected);
        preRejected += groupRejected + halfRejected;
      };
      if (refine && carve.tolerance != 0) derive();
      // Fast path (no tolerance): the outside ends of the brick's edges, each
      // tested once against every candidate view in batches of 64 (an
      // outside voxel ends up to six edges); per end, the views rejecting it.
      bool fast = refine && carve.tolerance == 0;
      size_t points = 0, groups = 0;
      bool sets = fromSets;  // candidates from the carver's sets (every outside end in the grid)
      if (fast) {
        for (const uint16_t at : usedSlots) slot[at] = -1;  // only those the last brick set
        usedSlots.clear();
        px.clear(), py.clear(), pz.clear();
        setIds.clear(), pointSet.clear();
        for (uint32_t o = brickStart[b]; o < brickStart[b + 1]; ++o) {
          const EdgeVertex& ev = edgeVertices[order[o]];
          const int oi = ev.i + (ev.insideLow && ev.axis == 0), oj = ev.j + (ev.insideLow && ev.axis == 1),
                    ok = ev.k + (ev.insideLow && ev.axis == 2);
          const size_t at = (size_t(ok + 1 - B * bk) * (B + 1) + (oj + 1 - B * bj)) * (B + 1) + (oi + 1 - B * bi);
          if (slot[at] < 0) {
            slot[at] = int(px.size());
            usedSlots.push_back(uint16_t(at));
            const Eigen::Vector3d c = grid.center(oi, oj, ok);
            px.push_back(c.x()), py.push_back(c.y()), pz.push_back(c.z());
            if (sets) {
              if (oi < 0 || oj < 0 || ok < 0 || oi >= grid.dims.x() || oj >= grid.dims.y() || ok >= grid.dims.z()) {
                sets = false;  // an end in the padding: no cell, derive the brick's views
              } else {
                const uint32_t id = viewSets->setOfVoxel(oi, oj, ok);
                size_t q = 0;
                while (q < setIds.size() && setIds[q] != id) ++q;
                if (q == setIds.size()) setIds.push_back(id);
                pointSet.push_back(uint8_t(q));
              }
            }
          }
          vertexPoint[o - brickStart[b]] = uint32_t(slot[at]);
        }
        points = px.size(), groups = (points + 63) / 64;
        px.resize(groups * 64, 0.0), py.resize(groups * 64, 0.0), pz.resize(groups * 64, 0.0);
        // (at most 27 cells, so at most 27 distinct sets)
        if (sets) {
          // Candidates: the union of the ends' sets; each view is asked only
          // about the ends whose set holds it (the others it accepts).
          const int words = viewSets->words;
          const size_t S = setIds.size();
          setLanes.assign(S * groups, 0);
          for (size_t q = 0; q < points; ++q) setLanes[pointSet[q] * groups + q / 64] |= uint64_t(1) << (q % 64);
          unionBits.assign(words, 0);
          for (size_t q = 0; q < S; ++q)
            if (setIds[q] != CarveViewSets::kNone) {
              const uint64_t* bits = viewSets->set(setIds[q]);
              for (int w = 0; w < words; ++w) unionBits[w] |= bits[w];
            }
          // Each view's candidate number, then every set's ends ORed into
          // the lanes of the views it holds (one pass over each set's bits).
          for (int w = 0; w < words; ++w)
            for (uint64_t m = unionBits[w]; m; m &= m - 1) {
              const int v = 64 * w + __builtin_ctzll(m);
              viewCandidate[v] = uint16_t(candidates.size());
              candidates.push_back(uint16_t(v));
            }
          candidateLanes.assign(candidates.size() * groups, 0);
          for (size_t q = 0; q < S; ++q) {
            if (setIds[q] == CarveViewSets::kNone) continue;
            const uint64_t* bits = viewSets->set(setIds[q]);
            const uint64_t* from = &setLanes[q * groups];
            for (int w = 0; w < words; ++w)
              for (uint64_t m = bits[w]; m; m &= m - 1) {
                uint64_t* lanes = &candidateLanes[size_t(viewCandidate[64 * w + __builtin_ctzll(m)]) * groups];
                for (size_t g = 0; g < groups; ++g) lanes[g] |= from[g];
              }
          }
        } else {
          derive();
          fast = preRejected == 0;
        }
      }
      if (refine) ++refinedBricks, candidateViews += candidates.size();
      if (fast) {
        const size_t C = candidates.size();
        rejected.assign(groups * C, 0);
        for (size_t c = 0; c < C; ++c)
          for (size_t g = 0; g < groups; ++g) {
            uint64_t valid;
            if (sets) {
              valid = candidateLanes[c * groups + g];
              if (!valid) continue;
            } else {
              const int count = int(std::min<size_t>(64, points - 64 * g));
              valid = count == 64 ? ~uint64_t(0) : (uint64_t(1) << count) - 1;
            }
            rejected[g * C + c] =
                ~views->insideBatch(candidates[c], &px[64 * g], &py[64 * g], &pz[64 * g], valid) & valid;
          }
        // Per point, the brick's edges ending in it (local vertex numbers, in order).
        const size_t nv = brickStart[b + 1] - brickStart[b];
        pointEdgeStart.assign(points + 1, 0);
        for (size_t lo = 0; lo < nv; ++lo) ++pointEdgeStart[vertexPoint[lo] + 1];
        for (size_t q = 0; q < points; ++q) pointEdgeStart[q + 1] += pointEdgeStart[q];
        fillAt.assign(pointEdgeStart.begin(), pointEdgeStart.end() - 1);
        for (size_t lo = 0; lo < nv; ++lo) pointEdges[fillAt[vertexPoint[lo]]++] = uint32_t(lo);
        for (size_t lo = 0; lo < nv; ++lo) {
          const EdgeVertex& ev = edgeVertices[order[brickStart[b] + lo]];
          const Eigen::Vector3d lowEnd = grid.center(ev.i, ev.j, ev.k);
          const Eigen::Vector3d highEnd =
              grid.center(ev.i + (ev.axis == 0), ev.j + (ev.axis == 1), ev.k + (ev.axis == 2));
          const Eigen::Vector3d& pin = ev.insideLow ? lowEnd : highEnd;
          const Eigen::Vector3d& pout = ev.insideLow ? highEnd : lowEnd;
          for (int d = 0; d < 3; ++d) ends[d][lo] = pin[d], ends[3 + d][lo] = pout[d];
          best[lo] = 1.0;
          hit[lo] = 0;
        }
        // View by view, the first exit of every edge whose outside end the
        // view rejects: the projections of the view's edges in one batch,
        // then the pixel walks. The minimum over the views does not depend
        // on their order: the result equals exitAlong per edge and view.
        for (size_t c = 0; c < C; ++c) {
          const size_t v = candidates[c];
          size_t K = 0;
          for (size_t g = 0; g < groups; ++g)
            for (uint64_t m = rejected[g * C + c]; m; m &= m - 1) {
              const size_t q = 64 * g + __builtin_ctzll(m);
              for (uint32_t r = pointEdgeStart[q]; r < pointEdgeStart[q + 1]; ++r) list[K++] = pointEdges[r];
            }
          if (K == 0) continue;
          const ViewProjection& p = views->projection(v);
          for (size_t k = 0; k < K; ++k)
            for (int d = 0; d < 6; ++d) seg[d][k] = ends[d][list[k]];
          if (!p.distorted)
            projectSegments(p.P, int(K), seg[0].data(), seg[1].data(), seg[2].data(), seg[3].data(), seg[4].data(),
                            seg[5].data(), proj[0].data(), proj[1].data(), proj[2].data(), proj[3].data(),
                            proj[4].data(), proj[5].data());
          for (size_t k = 0; k < K; ++k) {
            const uint32_t lo = list[k];
            double t;
            if (p.distorted || !(proj[0][k] > 0 && proj[1][k] > 0) ||
                !walkExit(*views, v, proj[2][k], proj[3][k], proj[4][k], proj[5][k], proj[0][k], proj[1][k], t))
              t = bisectExit(*views, v, Eigen::Vector3d(seg[0][k], seg[1][k], seg[2][k]),
                             Eigen::Vector3d(seg[3][k], seg[4][k], seg[5][k]), options.refineSteps);
            best[lo] = std::min(best[lo], t);
            hit[lo] = 1;
          }
        }
      }
      for (uint32_t o = brickStart[b]; o < brickStart[b + 1]; ++o) {
        const uint32_t id = order[o];
        const EdgeVertex& ev = edgeVertices[id];
        Eigen::Vector3d lo = grid.center(ev.i, ev.j, ev.k);
        Eigen::Vector3d hi = grid.center(ev.i + (ev.axis == 0), ev.j + (ev.axis == 1), ev.k + (ev.axis == 2));
        Eigen::Vector3d pin = ev.insideLow ? lo : hi, pout = ev.insideLow ? hi : lo;
        double t = 0.5;
        if (fast) {
          // The first exit over the views that reject the outside end.
          const size_t lo = o - brickStart[b];
          if (hit[lo]) t = best[lo], ++refined;
          if (!gridBox.contains(pout)) t = std::min(t, 0.5);
          t = std::clamp(t, 1e-3, 1 - 1e-3);
        } else if (refine) {
          exits.assign(preRejected, 0.0);
          for (uint16_t v : candidates) {
            if (views->inside(v, pout)) continue;
            if (!views->inside(v, pin)) {
              exits.push_back(0.0);
              continue;
            }
            exits.push_back(exitAlong(*views, v, pin, pout, options.refineSteps));
          }
          const size_t needed = size_t(carve.tolerance) + 1;
          if (exits.size() >= needed) {
            std::nth_element(exits.begin(), exits.begin() + (needed - 1), exits.end());
            t = exits[needed - 1];
            ++refined;
          }
          if (!gridBox.contains(pout)) t = std::min(t, 0.5);  // the box face lies halfway
          // Never on a sample itself: vertices of neighbouring edges would meet.
          t = std::clamp(t, 1e-3, 1 - 1e-3);
        }
        mesh.positions[id] = (pin + t * (pout - pin)).cast<float>();
      }
    }
  }

  endPhase(2);
  // Centroids, then triangles with centroid ids resolved, in layer order.
  size_t triangleTotal = 0;
  for (const auto& t : layerTriangles) triangleTotal += t.size();
  mesh.triangles.reserve(triangleTotal);
  std::vector<size_t> triangleOffset(layers + 1, 0);
  for (int L = 0; L < layers; ++L) triangleOffset[L + 1] = triangleOffset[L] + layerTriangles[L].size();
  mesh.triangles.resize(triangleTotal);
#pragma omp parallel for schedule(dynamic, 4)
  for (int L = 0; L < layers; ++L) {
    const std::vector<int>& cents = layerCentroids[L];
    size_t local = 0;
    for (size_t p = 0; p < cents.size(); ++local) {
      int count = cents[p++];
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (int m = 0; m < count; ++m) sum += mesh.positions[cents[p++]];
      mesh.positions[edgeVertexCount + centroidOffset[L] + local] = sum / float(count);
    }
    auto resolve = [&](int id) { return id >= 0 ? id : int(edgeVertexCount + centroidOffset[L]) + (-1 - id); };
    for (size_t n = 0; n < layerTriangles[L].size(); ++n) {
      const Eigen::Vector3i& t = layerTriangles[L][n];
      mesh.triangles[triangleOffset[L] + n] = {resolve(t[0]), resolve(t[1]), resolve(t[2])};
    }
  }
  endPhase(3);
  mesh.normals = computeVertexNormals(mesh);
  endPhase(4);
  if (stats) {
    stats->extractSeconds = phase[0], stats->groupSeconds = phase[1], stats->refineSeconds = phase[2];
    stats->finishSeconds = phase[3], stats->normalSeconds = phase[4];
    stats->activeCells = 0;
    for (size_t a : layerActive) stats->activeCells += a;
    stats->edgeVertices = edgeVertexCount;
    stats->centroidVertices = centroidTotal;
    stats->refinedVertices = refined;
    stats->refinedBricks = refinedBricks, stats->derivedBricks = derivedBricks, stats->candidateViews = candidateViews;
  }
  return mesh;
}

}  // namespace dome::recon
