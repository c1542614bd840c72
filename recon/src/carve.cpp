#include "dome/recon/carve.h"

#include "dome/datasets/error.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace dome::recon {

namespace {

Eigen::AlignedBox3d voxelCube(const VoxelGrid& g, int i, int j, int k) {
  Eigen::Vector3d lo = g.origin + Eigen::Vector3d(i, j, k) * g.voxelSize;
  return {lo, lo + Eigen::Vector3d::Constant(g.voxelSize)};
}

// One voxel against a list of views: inside when at most `tolerance` reject it
// (counting `rejected` views already known to).
template <typename ViewList>
bool voxelInside(const SilhouetteViews& views, const VoxelGrid& g, int i, int j, int k, const ViewList& list,
                 size_t count, int rejected, const CarveOptions& options) {
  if (options.conservative) {
    Eigen::AlignedBox3d cube = voxelCube(g, i, j, k);
    for (size_t n = 0; n < count; ++n)
      if (!views.footprintInside(list[n], cube) && ++rejected > options.tolerance) return false;
  } else {
    Eigen::Vector3d c = g.center(i, j, k);
    for (size_t n = 0; n < count; ++n)
      if (!views.inside(list[n], c) && ++rejected > options.tolerance) return false;
  }
  return true;
}

struct AllViews {
  size_t operator[](size_t n) const { return n; }
};

void checkGrid(const SilhouetteViews& views, const VoxelGrid& grid) {
  if (grid.dims.minCoeff() < 1) throw InputError("voxel grid has no voxels");
  if (views.size() > 65535) throw InputError("more than 65535 views");
}

constexpr int kTopSize = 32;  // top-level octree nodes
constexpr int kLeafSize = 4;  // nodes this small (at most 64 voxels) test their voxels directly
constexpr int kLevels = 4;    // 32, 16, 8, 4
constexpr size_t kChunk = 512;  // nodes per unit of parallel work (at most; fewer on small levels)

// The octree is carved level by level over the whole grid and, within a
// chunk of a level's nodes, view by view: the chunk's nodes are classified
// against view 0, then view 1, ... so that one view's mask pyramid stays in
// cache while it is used (depth first, each node touches every view's data,
// and the look-ups missed the caches). Each node carries the set of views
// still mixed for it (a bitset) and the number that reject it; only mixed
// views reach its children, and leaves test their voxels only against those.
// Nodes are aligned cubes of `size` voxels (32, 16, 8, 4) clipped to the
// grid, so that every node settles whole 4^3 cells (see CarveViewSets).
struct Node {
  int lo[3], hi[3];
  int size;
  int rejected;
  bool alive;
  double c[3], s[3];  // centre and half extents of the box of voxel centres
};

// The order in which views are tried: farthest-point on the viewing
// directions (each next view the one least like those before it), so that a
// point outside the hull meets a view that rejects it early; neighbouring
// views of a dome mostly agree. Verdicts do not depend on the order.
std::vector<uint16_t> spreadViewOrder(const SilhouetteViews& views) {
  const size_t n = views.size();
  std::vector<uint16_t> order;
  if (n == 0) return order;
  std::vector<Eigen::Vector3d> d(n);
  for (size_t v = 0; v < n; ++v) d[v] = views.camera(v).viewDirection().normalized();
  std::vector<double> nearest(n, 3.0);
  std::vector<bool> taken(n, false);
  size_t next = 0;
  for (size_t m = 0; m < n; ++m) {
    order.push_back(uint16_t(next));
    taken[next] = true;
    size_t best = next;
    double bestDistance = -1;
    for (size_t v = 0; v < n; ++v) {
      if (taken[v]) continue;
      nearest[v] = std::min(nearest[v], (d[v] - d[next]).norm());
      if (nearest[v] > bestDistance) bestDistance = nearest[v], best = v;
    }
    next = best;
  }
  return order;
}

struct Carver {
  const SilhouetteViews& views;
  const VoxelGrid& grid;
  const CarveOptions& options;
  Occupancy& out;
  const int words;  // of a view bitset
  const std::vector<uint16_t> order;  // spreadViewOrder
  // With the side output: a node carved away keeps the bit of the view that
  // carved it (tolerance 0: the first view that rejects it), so that its bits
  // hold every view that may reject one of its voxel centres.
  const bool keepKiller;

  Node makeNode(const int lo[3], const int hi[3], int size, int rejected) const {
    Node n{{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}, size, rejected, true, {}, {}};
    boxCenterAndHalfExtent(Eigen::AlignedBox3d(grid.center(lo[0], lo[1], lo[2]),
                                               grid.center(hi[0] - 1, hi[1] - 1, hi[2] - 1)), n.c, n.s);
    return n;
  }

  void fill(const int lo[3], const int hi[3], uint8_t value) const {
    // Rows of a node's usual widths with a fixed length (stores inlined, not a
    // memset call per row: there are ~10^6 rows per 256^3 carving).
    auto rows = [&](auto width) {
      for (int k = lo[2]; k < hi[2]; ++k)
        for (int j = lo[1]; j < hi[1]; ++j) std::memset(&out.inside[grid.index(lo[0], j, k)], value, width);
    };
    switch (hi[0] - lo[0]) {
      case 32: rows(std::integral_constant<size_t, 32>{}); break;
      case 16: rows(std::integral_constant<size_t, 16>{}); break;
      case 8: rows(std::integral_constant<size_t, 8>{}); break;
      case 4: rows(std::integral_constant<size_t, 4>{}); break;
      default: rows(size_t(hi[0] - lo[0]));
    }
  }

  // Per view, the nodes of a chunk whose bit is set (one pass over the
  // chunk's node/view pairs into a slot of `count` entries per view), so that
  // the view-by-view passes visit only those instead of scanning every node
  // for every view.
  struct ViewLists {
    std::vector<uint16_t> nodes;  // view v's list: nodes[v * stride, v * stride + length[v])
    std::vector<uint32_t> length;
    size_t stride = 0;
    void build(const uint64_t* bits, size_t count, int words, size_t views) {
      stride = count;
      if (nodes.size() < views * count) nodes.resize(views * count);
      length.assign(views, 0);
      for (size_t n = 0; n < count; ++n)
        for (int w = 0; w < words; ++w)
          for (uint64_t b = bits[n * words + w]; b; b &= b - 1) {
            const size_t v = 64 * w + __builtin_ctzll(b);
            nodes[v * stride + length[v]++] = uint16_t(n);
          }
    }
    const uint16_t* begin(size_t v) const { return &nodes[v * stride]; }
    const uint16_t* end(size_t v) const { return &nodes[v * stride] + length[v]; }
  };

  struct Scratch {
    ViewLists lists;
    std::vector<uint16_t> idx;      // the nodes of one view's pass
    std::vector<Coverage> coverage;  // their classification
    std::vector<double> boxes;       // per node: centre x, y, z, half extent x, y, z (arrays of `count`)
    std::vector<uint64_t> alive;     // per leaf: voxels still inside (bit = local index)
    std::vector<uint8_t> rejected;   // per leaf voxel, with tolerance
    std::vector<double> centers;     // per leaf: 64 x, then 64 y, then 64 z
  };

  size_t classify(Node* nodes, uint64_t* bits, size_t count, Scratch& sc) const {
    const double h = grid.voxelSize;
    size_t tests = 0;
    sc.lists.build(bits, count, words, views.size());
    const double* c[3];
    const double* s[3];
    if (!options.conservative) {
      sc.boxes.resize(6 * count);
      for (int a = 0; a < 3; ++a) {
        double* ca = &sc.boxes[a * count];
        double* sa = &sc.boxes[(3 + a) * count];
        for (size_t n = 0; n < count; ++n) ca[n] = nodes[n].c[a], sa[n] = nodes[n].s[a];
        c[a] = ca, s[a] = sa;
      }
    }
    sc.idx.resize(count);
    sc.coverage.resize(count);
    for (const size_t v : order) {
      const size_t w = v >> 6;
      const uint64_t bit = uint64_t(1) << (v & 63);
      size_t m = 0;
      for (const uint16_t* e = sc.lists.begin(v); e != sc.lists.end(v); ++e) {
        const uint16_t n = *e;
        sc.idx[m] = n;
        m += nodes[n].alive;
      }
      if (m == 0) continue;
      tests += m;
      if (options.conservative) {
        for (size_t k = 0; k < m; ++k) {
          const int *lo = nodes[sc.idx[k]].lo, *hi = nodes[sc.idx[k]].hi;
          Eigen::AlignedBox3d centers(grid.center(lo[0], lo[1], lo[2]), grid.center(hi[0] - 1, hi[1] - 1, hi[2] - 1));
          Eigen::AlignedBox3d cubes(grid.origin + Eigen::Vector3d(lo[0], lo[1], lo[2]) * h,
                                    grid.origin + Eigen::Vector3d(hi[0], hi[1], hi[2]) * h);
          sc.coverage[k] = views.classifyFootprints(v, centers, cubes);
        }
      } else {
        views.classifyCentersBatch(v, c, s, sc.idx.data(), m, sc.coverage.data());
      }
      for (size_t k = 0; k < m; ++k) {
        const Coverage cov = sc.coverage[k];
        if (cov == Coverage::Mixed) continue;
        const size_t n = sc.idx[k];
        Node& node = nodes[n];
        if (cov == Coverage::Outside && ++node.rejected > options.tolerance) {
          node.alive = false;
          if (keepKiller) continue;
        }
        bits[n * words + w] &= ~bit;
      }
    }
    return tests;
  }

  static bool fullLeaf(const Node& node) {
    return node.hi[0] - node.lo[0] == kLeafSize && node.hi[1] - node.lo[1] == kLeafSize &&
           node.hi[2] - node.lo[2] == kLeafSize;
  }

  // Leaves: every voxel against the views still mixed for its leaf, again
  // view by view; a 64-bit mask per leaf holds the voxels still inside.
  size_t carveLeaves(const Node* leaves, const uint64_t* bits, size_t count, Scratch& sc) const {
    size_t tests = 0;
    sc.alive.assign(count, 0);
    for (size_t n = 0; n < count; ++n) {
      const Node& node = leaves[n];
      int voxels = (node.hi[0] - node.lo[0]) * (node.hi[1] - node.lo[1]) * (node.hi[2] - node.lo[2]);
      sc.alive[n] = voxels == 64 ? ~uint64_t(0) : (uint64_t(1) << voxels) - 1;
    }
    const bool counting = options.tolerance > 0;
    if (counting) sc.rejected.assign(count * 64, 0);
    const bool batch = !options.conservative && !counting;
    if (batch) {
      // Not zeroed: insideBatch reads the lanes up to the highest one asked
      // for rounded up to 8, so a leaf of fewer than 64 voxels repeats its
      // first centre there (finite values; their verdicts are not used).
      if (sc.centers.size() < count * 192) sc.centers.resize(count * 192);
      for (size_t n = 0; n < count; ++n) {
        const Node& node = leaves[n];
        double* c = &sc.centers[n * 192];
        if (fullLeaf(node)) {
          // Its 4 x, 4 y and 4 z coordinates (SilhouetteViews::insideBlock).
          for (int a = 0; a < 4; ++a) {
            const Eigen::Vector3d x = grid.center(node.lo[0] + a, node.lo[1] + a, node.lo[2] + a);
            c[a] = x.x(), c[64 + a] = x.y(), c[128 + a] = x.z();
          }
          continue;
        }
        int l = 0;
        for (int k = node.lo[2]; k < node.hi[2]; ++k)
          for (int j = node.lo[1]; j < node.hi[1]; ++j)
            for (int i = node.lo[0]; i < node.hi[0]; ++i, ++l) {
              const Eigen::Vector3d x = grid.center(i, j, k);
              c[l] = x.x(), c[64 + l] = x.y(), c[128 + l] = x.z();
            }
        for (const int end = (l + 7) & ~7; l < end; ++l) c[l] = c[0], c[64 + l] = c[64], c[128 + l] = c[128];
      }
    }
    sc.lists.build(bits, count, words, views.size());
    for (const size_t v : order) {
      const bool batchView = batch;
      for (const uint16_t* e = sc.lists.begin(v); e != sc.lists.end(v); ++e) {
        const size_t n = *e;
        if (!sc.alive[n]) continue;
        const Node& node = leaves[n];
        const int nx = node.hi[0] - node.lo[0], ny = node.hi[1] - node.lo[1];
        uint64_t alive = sc.alive[n];
        if (batchView) {
          const double* c = &sc.centers[n * 192];
          tests += __builtin_popcountll(alive);
          sc.alive[n] = fullLeaf(node) ? views.insideBlock(v, c, c + 64, c + 128, alive)
                                       : views.insideBatch(v, c, c + 64, c + 128, alive);
          continue;
        }
        for (uint64_t todo = alive; todo; todo &= todo - 1) {
          const int l = __builtin_ctzll(todo);
          const int i = node.lo[0] + l % nx, j = node.lo[1] + (l / nx) % ny, k = node.lo[2] + l / (nx * ny);
          ++tests;
          bool kept;
          if (options.conservative) {
            Eigen::Vector3d lo = grid.origin + Eigen::Vector3d(i, j, k) * grid.voxelSize;
            kept = views.footprintInside(v, Eigen::AlignedBox3d(lo, lo + Eigen::Vector3d::Constant(grid.voxelSize)));
          } else {
            kept = views.inside(v, grid.center(i, j, k));
          }
          if (kept) continue;
          if (counting && node.rejected + ++sc.rejected[n * 64 + l] <= options.tolerance) continue;
          alive &= ~(uint64_t(1) << l);
        }
        sc.alive[n] = alive;
      }
    }
    for (size_t n = 0; n < count; ++n) {
      const Node& node = leaves[n];
      if (fullLeaf(node)) {
        // A row of 4 voxels at a time: bits 4 r .. 4 r + 3 of the mask as 4 bytes.
        for (int r = 0; r < 16; ++r) {
          const unsigned nibble = unsigned(sc.alive[n] >> (4 * r));
          const uint8_t bytes[4] = {uint8_t(nibble & 1), uint8_t((nibble >> 1) & 1), uint8_t((nibble >> 2) & 1),
                                    uint8_t((nibble >> 3) & 1)};
          std::memcpy(&out.inside[grid.index(node.lo[0], node.lo[1] + (r & 3), node.lo[2] + (r >> 2))], bytes, 4);
        }
        continue;
      }
      int l = 0;
      for (int k = node.lo[2]; k < node.hi[2]; ++k)
        for (int j = node.lo[1]; j < node.hi[1]; ++j)
          for (int i = node.lo[0]; i < node.hi[0]; ++i, ++l) out.inside[grid.index(i, j, k)] = (sc.alive[n] >> l) & 1;
    }
    return tests;
  }
};

}  // namespace

Occupancy carvePerVoxel(const SilhouetteViews& views, const VoxelGrid& grid, const CarveOptions& options,
                        ProgressBar* progress) {
  checkGrid(views, grid);
  Occupancy out{grid, {}};
  out.inside.resize(grid.count());  // not zeroed: every voxel is written below
  const int rows = grid.dims.y() * grid.dims.z();
#pragma omp parallel for schedule(dynamic, 16)
  for (int row = 0; row < rows; ++row) {
    int j = row % grid.dims.y(), k = row / grid.dims.y();
    for (int i = 0; i < grid.dims.x(); ++i)
      out.inside[grid.index(i, j, k)] = voxelInside(views, grid, i, j, k, AllViews{}, views.size(), 0, options);
    if (j == grid.dims.y() - 1) advance(progress);
  }
  return out;
}

Occupancy carveHierarchical(const SilhouetteViews& views, const VoxelGrid& grid, const CarveOptions& options,
                            ProgressBar* progress, CarveStats* stats, CarveViewSets* viewSets) {
  auto start = std::chrono::steady_clock::now();
  checkGrid(views, grid);
  Occupancy out{grid, {}};
  out.inside.resize(grid.count());  // not zeroed: every voxel is written below
  const int words = int((views.size() + 63) / 64);
  const bool sideOutput = viewSets && options.tolerance == 0;
  const Carver carver{views, grid, options, out, words, spreadViewOrder(views), sideOutput};
  if (viewSets) *viewSets = CarveViewSets{};
  constexpr int C = CarveViewSets::kCell;
  if (sideOutput) {
    viewSets->dims = grid.dims;
    viewSets->cells = (grid.dims.array() + (C - 1)) / C;
    viewSets->views = views.size();
    viewSets->words = words;
    // Every cell is written once, by the node that settles it.
    viewSets->cellSet.resize(size_t(viewSets->cells.prod()));
  }
  // The cells of a settled node get its set id or kNone.
  auto markCells = [&](const Node& node, uint32_t id) {
    const Eigen::Vector3i& cells = viewSets->cells;
    for (int ck = node.lo[2] / C; ck <= (node.hi[2] - 1) / C; ++ck)
      for (int cj = node.lo[1] / C; cj <= (node.hi[1] - 1) / C; ++cj) {
        uint32_t* row = &viewSets->cellSet[(size_t(ck) * cells.y() + cj) * cells.x()];
        std::fill(row + node.lo[0] / C, row + (node.hi[0] - 1) / C + 1, id);
      }
  };
  // A level's nodes lie in blocks of at most 4096 (the children of one work
  // item of the level above, or 512 top blocks), so no level is copied
  // into one array (a serial pass and one more fork-join per level); a set
  // id is (block number over all levels) << 12 | index in the block.
  std::vector<std::vector<Node>> blockNodes(1);
  std::vector<std::vector<uint64_t>> blockBits(1);
  std::vector<uint64_t> all(words, 0);
  for (size_t v = 0; v < views.size(); ++v) all[v >> 6] |= uint64_t(1) << (v & 63);
  for (int k = 0; k < grid.dims.z(); k += kTopSize)
    for (int j = 0; j < grid.dims.y(); j += kTopSize)
      for (int i = 0; i < grid.dims.x(); i += kTopSize) {
        if (blockNodes.back().size() == kChunk) blockNodes.emplace_back(), blockBits.emplace_back();
        int lo[3] = {i, j, k}, hi[3];
        for (int a = 0; a < 3; ++a) hi[a] = std::min(lo[a] + kTopSize, grid.dims[a]);
        blockNodes.back().push_back(carver.makeNode(lo, hi, kTopSize, 0));
        blockBits.back().insert(blockBits.back().end(), all.begin(), all.end());
      }
  size_t nodeTests = 0, voxelTests = 0;
  const size_t threads = size_t(std::max(1, omp_get_max_threads()));
  size_t blocksBefore = 0;  // blocks of the levels above
  int level = 0;
  struct Item {
    uint32_t block, begin, count;
  };
  for (;;) {
    size_t total = 0;
    for (const auto& b : blockNodes) total += b.size();
    if (total == 0) break;
    if (sideOutput && blocksBefore + blockNodes.size() >= (size_t(1) << 20))
      throw std::logic_error("carveHierarchical: too many octree blocks for the view sets");
    // Work items small enough that every thread gets several on small
    // levels (the top level of a 256^3 grid has 512 nodes), at most kChunk.
    const size_t chunk = std::clamp(total / (8 * threads), size_t(32), kChunk);
    std::vector<Item> items;
    for (size_t b = 0; b < blockNodes.size(); ++b)
      for (size_t at = 0; at < blockNodes[b].size(); at += chunk)
        items.push_back({uint32_t(b), uint32_t(at), uint32_t(std::min(chunk, blockNodes[b].size() - at))});
    std::vector<std::vector<Node>> nextNodes(items.size());
    std::vector<std::vector<uint64_t>> nextBits(items.size());
#pragma omp parallel reduction(+ : nodeTests, voxelTests)
    {
      Carver::Scratch scratch;
      std::vector<Node> leaves;
      std::vector<uint64_t> leafBits;
#pragma omp for schedule(dynamic, 1)
      for (size_t it = 0; it < items.size(); ++it) {
        const Item item = items[it];
        const size_t count = item.count;
        Node* chunkNodes = &blockNodes[item.block][item.begin];
        uint64_t* chunkBits = &blockBits[item.block][size_t(item.begin) * words];
        nodeTests += carver.classify(chunkNodes, chunkBits, count, scratch);
        // Settle decided nodes; split the others, collect the leaves.
        leaves.clear();
        leafBits.clear();
        for (size_t n = 0; n < count; ++n) {
          const Node& node = chunkNodes[n];
          const uint64_t* b = &chunkBits[n * words];
          const uint32_t id = uint32_t((blocksBefore + item.block) << 12) | uint32_t(item.begin + n);
          bool mixed = false;
          for (int w = 0; w < words; ++w) mixed |= b[w] != 0;
          if (!node.alive || !mixed) {
            carver.fill(node.lo, node.hi, node.alive ? 1 : 0);
            if (sideOutput) markCells(node, node.alive ? CarveViewSets::kNone : id);
            continue;
          }
          int extent = std::max({node.hi[0] - node.lo[0], node.hi[1] - node.lo[1], node.hi[2] - node.lo[2]});
          if (extent <= kLeafSize) {
            if (sideOutput) markCells(node, id);
            leaves.push_back(node);
            leafBits.insert(leafBits.end(), b, b + words);
            continue;
          }
          // Split at the aligned middle; a node that fits in one half (at the
          // grid's far faces) skips to the size it fits.
          int half = node.size / 2;
          while (half > kLeafSize && extent <= half) half /= 2;
          for (int c = 0; c < 8; ++c) {
            int clo[3], chi[3];
            bool empty = false;
            for (int a = 0; a < 3; ++a) {
              const int mid = node.lo[a] + half;
              const bool upper = (c >> a) & 1;
              clo[a] = upper ? mid : node.lo[a];
              chi[a] = upper ? node.hi[a] : std::min(mid, node.hi[a]);
              empty |= clo[a] >= chi[a];
            }
            if (empty) continue;
            nextNodes[it].push_back(carver.makeNode(clo, chi, half, node.rejected));
            nextBits[it].insert(nextBits[it].end(), b, b + words);
          }
        }
        if (!leaves.empty()) voxelTests += carver.carveLeaves(leaves.data(), leafBits.data(), leaves.size(), scratch);
      }
    }
    // The next level: one block per work item (deterministic order).
    blocksBefore += blockBits.size();
    if (sideOutput)
      for (auto& b : blockBits) viewSets->blocks.push_back(std::move(b));
    blockNodes = std::move(nextNodes);
    blockBits = std::move(nextBits);
    if (level++ < kLevels) advance(progress);
  }
  for (; level < kLevels; ++level) advance(progress);
  if (stats) {
    stats->nodeViewTests = nodeTests;
    stats->voxelViewTests = voxelTests;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return out;
}

size_t hierarchicalCarveSteps() { return kLevels; }

Eigen::AlignedBox3d hullBounds(const SilhouetteViews& views, const CarveOptions& options, int coarseResolution) {
  if (views.size() == 0) throw InputError("no views to bound the hull");
  Eigen::AlignedBox3d box;
  for (size_t v = 0; v < views.size(); ++v) box.extend(views.camera(v).center());
  box.min().z() = 0.0;  // the object rests on z = 0, below the cameras
  if (!(box.max().z() > box.min().z())) throw InputError("the cameras are not above z = 0: give the grid box");
  CarveOptions conservative = options;
  conservative.conservative = true;
  for (int pass = 0; pass < 2; ++pass) {
    VoxelGrid grid = gridForBox(box, coarseResolution);
    Occupancy occ = carveHierarchical(views, grid, conservative);
    Eigen::AlignedBox3d kept;
    for (int k = 0; k < grid.dims.z(); ++k)
      for (int j = 0; j < grid.dims.y(); ++j)
        for (int i = 0; i < grid.dims.x(); ++i)
          if (occ.at(i, j, k)) {
            Eigen::Vector3d lo = grid.origin + Eigen::Vector3d(i, j, k) * grid.voxelSize;
            kept.extend(lo);
            kept.extend(lo + Eigen::Vector3d::Constant(grid.voxelSize));
          }
    if (kept.isEmpty()) throw InputError("the silhouettes have no common point: the hull is empty");
    // One coarse voxel of slack on every side, but never beyond the previous box.
    kept.min() -= Eigen::Vector3d::Constant(grid.voxelSize);
    kept.max() += Eigen::Vector3d::Constant(grid.voxelSize);
    box = kept.intersection(box);
  }
  return box;
}

}  // namespace dome::recon
