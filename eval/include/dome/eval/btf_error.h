// Per-stage appearance error of the BTF stages, "to see where error comes
// from": the ground-truth BTF (the ground-truth material resampled onto the
// hull's texels) and error measures between BTFs over chosen entries.
//
// Ground-truth BTF: for each texel of an atlas (its point p and frame t, b, n
// from btf::TexelSurface), the closest point q of the ground-truth surface;
// there, for every (light, view) pair of the layouts (directions in the
// texel's frame, turned to world by t, b, n), the ground-truth material
// evaluated in the surface's own shading frame at q (the renderer's frame:
// interpolated vertex normal, tangent along dp/du of the surface's uvs), as
// the quantity a BTF stores (btf/README.md): f_r cos(theta_l), theta_l
// measured from the true surface normal at q, because that is what a
// measurement divides out (radiance per irradiance at normal incidence). A
// direction below q's tangent plane (shading or geometric) gives 0: q is not
// seen or not lit from there. With `visibility`, so does a direction whose
// ray from q meets the ground-truth surface (the mesostructure's own
// shadowing and masking, which a BTF contains). Empty texels are missing.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/texel_surface.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/mesostructure.h"
#include "dome/datasets/progress.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <vector>

namespace dome::eval {

// The texel surface of a uv mesh as `dome-btf fit --uv-mesh` writes it: its
// charts are the connected components of its triangles (the mesh's vertices
// are split along chart seams, so no two charts share a vertex).
std::vector<int> chartsFromUvMesh(const TriangleMesh& uvMesh);
btf::TexelSurface texelSurfaceFromUvMesh(const TriangleMesh& uvMesh, int width, int height, int gutter);

struct GroundTruthBtfOptions {
  bool visibility = true;
  float rayOffset = 2e-5f;  // m: visibility rays start this far off the ground-truth surface
};

class GroundTruthBtf {
 public:
  // `surface`: the ground-truth mesh (groundtruth/surface.ply, with uvs for
  // the material's u direction); copied.
  GroundTruthBtf(const TriangleMesh& surface, MesoMaterial material, GroundTruthBtfOptions options = {});
  ~GroundTruthBtf();
  GroundTruthBtf(const GroundTruthBtf&) = delete;
  GroundTruthBtf& operator=(const GroundTruthBtf&) = delete;

  // Texels [first, first + count) of `texels` as a Btf `count` wide and 1
  // high (values [view][light] in the layouts given). Thread-parallel over
  // texels, deterministic.
  btf::Btf texelRange(const btf::TexelSurface& texels, size_t first, size_t count, const btf::DirectionLayout& lights,
                      const btf::DirectionLayout& views) const;
  // The whole atlas.
  btf::Btf atlas(const btf::TexelSurface& texels, const btf::DirectionLayout& lights,
                 const btf::DirectionLayout& views) const;
  // Distance from the texel's point to the ground-truth surface.
  double distanceTo(const Eigen::Vector3f& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Error of `test` against `reference` over a set of (texel, view, light)
// entries, on all three channels of each: RMSE, the relative error
// ||test - reference|| / ||reference|| (L2 over the entries), PSNR =
// 20 log10(peak / RMSE) with peak the largest reference value there, and
// both means (a bias shows as their difference).
struct EntryError {
  size_t entries = 0;  // (texel, view, light) entries; values = 3 x entries
  double rmse = 0, relative = 0, psnr = 0, peak = 0;
  double meanReference = 0, meanTest = 0;
};
nlohmann::json toJson(const EntryError& e);

// Accumulates EntryError chunk by chunk (sums in double, in call order: the
// same chunks in the same order give bit-identical figures).
class EntryErrorSum {
 public:
  void add(float reference, float test) {
    double d = double(test) - double(reference);
    sumSquaredError_ += d * d;
    sumSquaredReference_ += double(reference) * double(reference);
    sumReference_ += reference;
    sumTest_ += test;
    if (reference > peak_) peak_ = reference;
    ++values_;
  }
  void merge(const EntryErrorSum& other);
  EntryError result() const;
  size_t count() const { return values_; }  // values added (3 per entry)

 private:
  double sumSquaredError_ = 0, sumSquaredReference_ = 0, sumReference_ = 0, sumTest_ = 0;
  float peak_ = 0;
  size_t values_ = 0;
};

// Which entries of a texel range an error is taken over.
enum class EntrySet { All, Present, Missing };
// The entries of chunk texels [0, count) selected by `set` under `missing`
// (one byte per entry of the chunk, 1 = missing; empty: nothing missing) on
// texels where `texelUsed` (per chunk texel; empty: all) is nonzero.
std::vector<uint8_t> selectEntries(size_t texels, size_t entriesPerTexel, const std::vector<uint8_t>& missing,
                                   const std::vector<uint8_t>& texelUsed, EntrySet set);
// Adds the selected entries (all three channels) of two equally shaped
// chunks to `sum`.
void accumulate(const btf::Btf& reference, const btf::Btf& test, const std::vector<uint8_t>& selected,
                EntryErrorSum& sum);

// Whole-BTF convenience (tests): error of `test` against `reference` on the
// entries `set` selects by `maskSource`'s missing mask, over texels `texelUsed`.
EntryError compareEntries(const btf::Btf& reference, const btf::Btf& test, const btf::Btf& maskSource, EntrySet set,
                          const std::vector<uint8_t>& texelUsed = {});

// What `dome-eval btf` computes: every stage's error, streamed texel chunk by
// texel chunk (the BTFs never need to be in memory whole).
struct BtfStageInputs {
  std::filesystem::path measured;               // raw BTF (required)
  std::filesystem::path completed, compressed;  // optional; compressed: raw (decoded) or compressed (any codec)
  std::filesystem::path truthOut;               // optional: write the ground-truth BTF here
  bool includeGutter = false;                   // gutter texels repeat chart texels: left out by default
  size_t chunkTexels = 256;
};
// Figures as JSON blocks: "truth" (texel counts, surface distance),
// "measured_vs_truth" (present entries), "completed_vs_truth_missing" (split
// into "completed_vs_truth_missing_seen": texels with some present entry, and
// "completed_vs_truth_unseen": texels with none), "completed_vs_truth_present", "completed_vs_truth", "compressed_vs_measured"
// (present entries), "compressed_vs_truth" (all entries).
nlohmann::json evaluateBtfStages(const GroundTruthBtf& truth, const btf::TexelSurface& texels,
                                 const BtfStageInputs& inputs, ProgressBar* progress = nullptr);

// The measured BTF's complete texels (Interior or Edge, nothing missing) as
// one row (width = their count, height 1), for benchmarks that hide known
// entries and complete them (`dome-btf bench --what completion --input`).
btf::Btf completeTexels(const std::filesystem::path& measured, const btf::TexelSurface& texels);

}  // namespace dome::eval
