#include "surface_refinement.h"

#include "edge_exit.h"

#include <algorithm>

namespace dome::recon::mc {

EdgeBricks groupIntoBricks(const VoxelGrid& grid, const std::vector<std::vector<EdgeVertex>>& layerEdges,
                           const std::vector<size_t>& layerOffset) {
  EdgeBricks eb;
  const int B = EdgeBricks::kSize;
  const int layers = int(layerOffset.size()) - 2;
  const size_t edgeVertexCount = layerOffset[layers];
  const int bdx = eb.bdx = grid.dims.x() / B + 1, bdy = eb.bdy = grid.dims.y() / B + 1;
  const int bdz = eb.bdz = grid.dims.z() / B + 1;
  const size_t bricks = size_t(bdx) * bdy * bdz;
  auto brickOf = [&](const EdgeVertex& v) {
    return (size_t((v.k + 1) / B) * bdy + ((v.j + 1) / B)) * bdx + ((v.i + 1) / B);
  };
  // Layer L's vertices (lower sample k = L - 1) all lie in brick slab L / B,
  // and vertex ids run layer by layer: each slab's counting sort is its own
  // work item (the order is the serial one, whatever the thread count).
  std::vector<uint32_t>& brickStart = eb.start;
  brickStart.assign(bricks + 1, 0);
  eb.order.resize(edgeVertexCount);
  eb.codes.resize(edgeVertexCount);
  const size_t slabBricks = size_t(bdx) * bdy;
  auto slabLayers = [&](int s, int& L0, int& L1) { L0 = std::min(s * B, layers), L1 = std::min(s * B + B, layers); };
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < bdz; ++s) {
    int L0, L1;
    slabLayers(s, L0, L1);
    for (int L = L0; L < L1; ++L)
      for (const EdgeVertex& e : layerEdges[L]) ++brickStart[brickOf(e) + 1];
  }
  for (size_t b = 0; b < bricks; ++b) brickStart[b + 1] += brickStart[b];
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < bdz; ++s) {
    int L0, L1;
    slabLayers(s, L0, L1);
    std::vector<uint32_t> fillPos(brickStart.begin() + s * slabBricks, brickStart.begin() + (s + 1) * slabBricks);
    for (int L = L0; L < L1; ++L)
      for (size_t n = 0; n < layerEdges[L].size(); ++n) {
        const EdgeVertex& e = layerEdges[L][n];
        const uint32_t at = fillPos[brickOf(e) - s * slabBricks]++;
        eb.order[at] = uint32_t(layerOffset[L] + n);
        eb.codes[at] = EdgeBricks::code(e);
      }
  }
  std::vector<uint32_t>& busyBricks = eb.busy;
  for (size_t b = 0; b < bricks; ++b)
    if (brickStart[b + 1] > brickStart[b]) {
      busyBricks.push_back(uint32_t(b));
      eb.maxVertices = std::max<size_t>(eb.maxVertices, brickStart[b + 1] - brickStart[b]);
    }

  // Busy bricks ordered by group of 4^3 bricks, then by group of 2^3.
  std::stable_sort(busyBricks.begin(), busyBricks.end(),
                   [&](uint32_t a, uint32_t b) { return eb.halfOf(a) < eb.halfOf(b); });
  for (uint32_t n = 0; n < busyBricks.size(); ++n)
    if (n == 0 || eb.groupOf(busyBricks[n]) != eb.groupOf(busyBricks[n - 1])) eb.groupStart.push_back(n);
  eb.groupStart.push_back(uint32_t(busyBricks.size()));
  return eb;
}

void refineEdgeVertices(const VoxelGrid& grid, const EdgeBricks& eb,
                        const SilhouetteViews* views, const CarveOptions& carve, const MarchingCubesOptions& options,
                        const CarveViewSets* viewSets, Eigen::Vector3f* positions, MarchingCubesStats& stats) {
  const int B = EdgeBricks::kSize;
  const int bdx = eb.bdx, bdy = eb.bdy;
  const std::vector<uint32_t>& brickStart = eb.start;
  const Scratch<uint32_t>& order = eb.order;
  const Scratch<uint16_t>& codes = eb.codes;
  const std::vector<uint32_t>& busyBricks = eb.busy;
  const std::vector<uint32_t>& groupStart = eb.groupStart;
  const size_t maxBrickVertices = eb.maxVertices;

  const bool refine = views && views->size() > 0 && options.refineSteps > 0;
  // The carver's view sets, when they belong to this grid and these views
  // (tolerance 0 only; the fast path below is for tolerance 0).
  const bool fromSets = refine && viewSets && !viewSets->empty() && carve.tolerance == 0 &&
                        viewSets->dims == grid.dims && viewSets->views == views->size() &&
                        viewSets->words == int((views->size() + 63) / 64);
  const Eigen::AlignedBox3d gridBox = grid.box();
  size_t refined = 0, refinedBricks = 0, derivedBricks = 0, candidateViews = 0;
  size_t endTests = 0, endRejections = 0, walks = 0, bisections = 0;
#pragma omp parallel reduction(+ : refined, refinedBricks, derivedBricks, candidateViews, endTests, endRejections, \
                                   walks, bisections)
  {
    std::vector<uint16_t> candidates;
    std::vector<double> exits;
    std::vector<int> slot(size_t(B + 1) * (B + 1) * (B + 1), -1);
    std::vector<uint16_t> usedSlots;
    std::vector<double> px, py, pz;
    std::vector<uint64_t> candidateLanes, setLanes, unionBits;
    std::vector<uint32_t> vertexPoint(maxBrickVertices), pointEdgeStart, fillAt;
    // (pointEdges and list: one entry of slack for the two-at-once copy below)
    std::vector<uint32_t> pointEdges(maxBrickVertices + 1), list(maxBrickVertices + 1), undecided(maxBrickVertices);
    std::vector<uint32_t> setIds;  // distinct view sets of the brick's outside ends
    std::vector<uint16_t> viewCandidate(fromSets ? views->size() : 0);  // view -> its place in candidates
    std::vector<uint8_t> pointSet;  // per point: its set's place in setIds
    std::vector<double> ends[6], best(maxBrickVertices);
    // The brick's voxel centres per axis, indices B b - 1 .. B b + B (grid.center's own values).
    double centre[3][B + 2];
    for (int d = 0; d < 6; ++d) ends[d].resize(maxBrickVertices);
    const double* const endPtrs[6] = {ends[0].data(), ends[1].data(), ends[2].data(),
                                      ends[3].data(), ends[4].data(), ends[5].data()};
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
      for (int l = 0; l < B + 2; ++l) {
        const Eigen::Vector3d c = grid.center(B * bi - 1 + l, B * bj - 1 + l, B * bk - 1 + l);
        for (int d = 0; d < 3; ++d) centre[d][l] = c[d];
      }
      // Local indices (0 .. B + 1) of an edge's ends.
      auto endsOf = [&](const EdgeVertex& ev, int lin[3], int lout[3]) {
        const int low[3] = {ev.i + 1 - B * bi, ev.j + 1 - B * bj, ev.k + 1 - B * bk};
        for (int d = 0; d < 3; ++d) {
          const int high = low[d] + (ev.axis == d);
          lin[d] = ev.insideLow ? low[d] : high, lout[d] = ev.insideLow ? high : low[d];
        }
      };
      // The brick's candidate views, classified from the groups down.
      auto derive = [&] {
        ++derivedBricks;
        if (groupDone != eb.groupOf(b)) {
          classify(bi & ~3, bj & ~3, bk & ~3, 4, nullptr, groupViews, groupRejected);
          groupDone = eb.groupOf(b), halfDone = ~size_t(0);
        }
        if (halfDone != eb.halfOf(b)) {
          classify(bi & ~1, bj & ~1, bk & ~1, 2, &groupViews, halfViews, halfRejected);
          halfDone = eb.halfOf(b);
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
      const size_t nv = brickStart[b + 1] - brickStart[b];
      if (fast) {
        for (const uint16_t at : usedSlots) slot[at] = -1;  // only those the last brick set
        usedSlots.clear();
        px.clear(), py.clear(), pz.clear();
        setIds.clear(), pointSet.clear();
        for (uint32_t o = brickStart[b]; o < brickStart[b + 1]; ++o) {
          const EdgeVertex ev = EdgeBricks::local(codes[o], bi, bj, bk);
          int lin[3], lout[3];
          endsOf(ev, lin, lout);
          const size_t lo = o - brickStart[b];
          for (int d = 0; d < 3; ++d) ends[d][lo] = centre[d][lin[d]], ends[3 + d][lo] = centre[d][lout[d]];
          best[lo] = 2.0;  // no view yet (every exit is <= 1)
          const int oi = B * bi - 1 + lout[0], oj = B * bj - 1 + lout[1], ok = B * bk - 1 + lout[2];
          // (outside ends have local indices 0 .. B: an edge's lower sample is in the brick)
          const size_t at = (size_t(lout[2]) * (B + 1) + lout[1]) * (B + 1) + lout[0];
          if (slot[at] < 0) {
            slot[at] = int(px.size());
            usedSlots.push_back(uint16_t(at));
            px.push_back(ends[3][lo]), py.push_back(ends[4][lo]), pz.push_back(ends[5][lo]);
            if (sets) {
              if (oi < 0 || oj < 0 || ok < 0 || oi >= grid.dims.x() || oj >= grid.dims.y() || ok >= grid.dims.z()) {
                sets = false;  // an end in the padding: no cell, derive the brick's views
              } else {
                const uint32_t id = viewSets->setOfVoxel(oi, oj, ok);
                size_t q = pointSet.empty() ? 0 : pointSet.back();  // mostly the last end's
                if (q >= setIds.size() || setIds[q] != id) {
                  q = 0;
                  while (q < setIds.size() && setIds[q] != id) ++q;
                  if (q == setIds.size()) setIds.push_back(id);
                }
                pointSet.push_back(uint8_t(q));
              }
            }
          }
          vertexPoint[lo] = uint32_t(slot[at]);
        }
        points = px.size(), groups = (points + 63) / 64;
        px.resize(groups * 64, 0.0), py.resize(groups * 64, 0.0), pz.resize(groups * 64, 0.0);
        // (the ends span at most 18 voxels, so 6 cells, per axis: at most 216 distinct sets)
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
        // Per point, the brick's edges ending in it (local vertex numbers, in order).
        pointEdgeStart.assign(points + 1, 0);
        for (size_t lo = 0; lo < nv; ++lo) ++pointEdgeStart[vertexPoint[lo] + 1];
        for (size_t q = 0; q < points; ++q) pointEdgeStart[q + 1] += pointEdgeStart[q];
        fillAt.assign(pointEdgeStart.begin(), pointEdgeStart.end() - 1);
        for (size_t lo = 0; lo < nv; ++lo) pointEdges[fillAt[vertexPoint[lo]]++] = uint32_t(lo);
        // View by view: the outside ends it rejects (batches of 64), then the
        // first exit of every edge ending in one of them, walked in one
        // batch (bisected where the walk cannot decide). Each edge keeps the
        // minimum, which does not depend on the order of the views: the
        // result equals exitAlong per edge and view.
        for (size_t c = 0; c < candidates.size(); ++c) {
          const size_t v = candidates[c];
          int K = 0;
          for (size_t g = 0; g < groups; ++g) {
            uint64_t valid;
            if (sets) {
              valid = candidateLanes[c * groups + g];
              if (!valid) continue;
            } else {
              const int count = int(std::min<size_t>(64, points - 64 * g));
              valid = count == 64 ? ~uint64_t(0) : (uint64_t(1) << count) - 1;
            }
            const uint64_t rejected = ~views->insideBatch(v, &px[64 * g], &py[64 * g], &pz[64 * g], valid) & valid;
            endTests += size_t(__builtin_popcountll(valid)), endRejections += size_t(__builtin_popcountll(rejected));
            for (uint64_t m = rejected; m; m &= m - 1) {
              const size_t q = 64 * g + __builtin_ctzll(m);
              // Most ends have one or two edges (never none): two copied
              // without a branch on the count, any others in the loop.
              const uint32_t r0 = pointEdgeStart[q], count = pointEdgeStart[q + 1] - r0;
              list[K] = pointEdges[r0], list[K + 1] = pointEdges[r0 + 1];
              for (uint32_t r = 2; r < count; ++r) list[K + r] = pointEdges[r0 + r];
              K += int(count);
            }
          }
          if (K == 0) continue;
          walks += size_t(K);
          const ViewProjection& p = views->projection(v);
          int nu = K;
          const uint32_t* bisect = list.data();
          if (!p.distorted) {
            nu = walkSegments(p, views->maskBits(v), list.data(), K, endPtrs, best.data(), undecided.data());
            bisect = undecided.data();
          }
          bisections += size_t(nu);
          for (int k = 0; k < nu; ++k) {
            const uint32_t lo = bisect[k];
            const double t = bisectExit(*views, v, Eigen::Vector3d(ends[0][lo], ends[1][lo], ends[2][lo]),
                                        Eigen::Vector3d(ends[3][lo], ends[4][lo], ends[5][lo]), options.refineSteps);
            best[lo] = std::min(best[lo], t);
          }
        }
      }
      // A refined vertex at exit t: edges into the padding stop at the box
      // face (halfway), and never on a sample itself (vertices of
      // neighbouring edges would meet).
      auto refinedAt = [&](const Eigen::Vector3d& pin, const Eigen::Vector3d& pout, double t) {
        if (!gridBox.contains(pout)) t = std::min(t, 0.5);
        t = std::clamp(t, 1e-3, 1 - 1e-3);
        return Eigen::Vector3f((pin + t * (pout - pin)).cast<float>());
      };
      if (fast) {
        // The first exit over the views that reject the outside end, from
        // the ends stored above.
        for (size_t lo = 0; lo < nv; ++lo) {
          double t = 0.5;
          if (best[lo] <= 1) t = best[lo], ++refined;
          positions[order[brickStart[b] + lo]] = refinedAt(Eigen::Vector3d(ends[0][lo], ends[1][lo], ends[2][lo]),
                                                            Eigen::Vector3d(ends[3][lo], ends[4][lo], ends[5][lo]), t);
        }
        continue;
      }
      for (uint32_t o = brickStart[b]; o < brickStart[b + 1]; ++o) {
        const uint32_t id = order[o];
        int lin[3], lout[3];
        endsOf(EdgeBricks::local(codes[o], bi, bj, bk), lin, lout);
        const Eigen::Vector3d pin(centre[0][lin[0]], centre[1][lin[1]], centre[2][lin[2]]);
        const Eigen::Vector3d pout(centre[0][lout[0]], centre[1][lout[1]], centre[2][lout[2]]);
        if (!refine) {
          positions[id] = (pin + 0.5 * (pout - pin)).cast<float>();  // the edge midpoint
          continue;
        }
        exits.assign(preRejected, 0.0);
        for (uint16_t v : candidates) {
          if (views->inside(v, pout)) continue;
          if (!views->inside(v, pin)) {
            exits.push_back(0.0);
            continue;
          }
          exits.push_back(exitAlong(*views, v, pin, pout, options.refineSteps));
        }
        double t = 0.5;
        const size_t needed = size_t(carve.tolerance) + 1;
        if (exits.size() >= needed) {
          std::nth_element(exits.begin(), exits.begin() + (needed - 1), exits.end());
          t = exits[needed - 1];
          ++refined;
        }
        positions[id] = refinedAt(pin, pout, t);
      }
    }
  }
  stats.refinedVertices = refined;
  stats.refinedBricks = refinedBricks, stats.derivedBricks = derivedBricks, stats.candidateViews = candidateViews;
  stats.endTests = endTests, stats.endRejections = endRejections, stats.walks = walks, stats.bisections = bisections;
}

}  // namespace dome::recon::mc
