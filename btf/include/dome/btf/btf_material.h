// The BTF as a material of the renderer: evaluate() looks the BTF up at the
// shading point's uv with wi as light and wo as view direction (the stored
// quantity f_r cos(theta_l) is exactly what the material interface returns),
// from a raw BTF (BtfEvaluator) or straight from its LPCA-compressed form
// (LpcaEvaluator, decoded per lookup).
//
// Sampling (BtfSampling):
//   cosine  wi from the cosine-weighted hemisphere, pdf cos / pi.
//   data    a mixture: with probability cosineFraction the cosine density,
//           otherwise the tabulated density of light_sampling.h of the
//           texel's prototype (LPCA: its cluster mean; raw: the BTF's mean
//           ABRDF) for the view directions around wo, mixed with the view
//           interpolation weights: pdf = a cos / pi + (1 - a) sum_i w_i(wo)
//           p_{k, v_i}(wi). The texel is the one under uv (no blending), so
//           sample() and pdf() agree exactly; the cosine part keeps every
//           direction reachable whatever the tables missed.
//
// Scene file: {"type": "btf", "file": "object.btf", "sampling": "data" |
// "cosine", "sampling_grid": 16, "cosine_fraction": 0.2, "texel_filter":
// "exact" | "dominant" | "stochastic", "direction_filter": "interpolate" |
// "stochastic"}. The stochastic filters (LPCA only; a raw BTF is always
// blended) draw one texel / one (view, light) sample with the shading
// point's filterSample instead of blending them: unbiased, fewer blocks read
// per lookup, some added variance (lpca_evaluator.h, btf/README.md). The file is a raw BTF that is complete or
// completed (header "completed", see btf/README.md), or a compressed one:
// "lpca" is evaluated compressed, the other codecs are decoded at load.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/btf_eval.h"
#include "dome/btf/btf_file.h"
#include "dome/btf/light_sampling.h"
#include "dome/btf/lpca_evaluator.h"
#include "dome/render/material.h"

#include <array>
#include <filesystem>
#include <memory>

namespace dome::btf {

enum class BtfSampling { Cosine, Data };

struct BtfMaterialOptions {
  BtfSampling sampling = BtfSampling::Data;
  int grid = 16;                // cells per side of the equal-area square (grid^2 cells)
  int subsamples = 2;           // per cell side, for the cell's tabulated value
  float cosineFraction = 0.2f;  // share of the cosine density in the data mixture
  // LPCA: decode every cluster among the 4 bilinear texels (exact bilinear,
  // the default) or only the dominant one (the bounded approximation of
  // lpca_evaluator.h: faster, but 10% RMS off on the benchmark's BTF, whose
  // clusters are not spatially coherent; see btf/README.md).
  LpcaEvaluator::TexelFilter texelFilter = LpcaEvaluator::TexelFilter::Exact;
  LpcaEvaluator::DirectionFilter directionFilter = LpcaEvaluator::DirectionFilter::Interpolate;
};

class BtfMaterial final : public render::Material {
 public:
  explicit BtfMaterial(std::shared_ptr<const Btf> btf, BtfMaterialOptions options = {});
  // An "lpca" compressed BTF, evaluated without decoding (InputError for another codec).
  explicit BtfMaterial(std::shared_ptr<const CompressedBtf> lpca, BtfMaterialOptions options = {});

  render::RGB evaluate(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override;
  std::optional<render::BsdfSample> sample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                           const render::Vec2& u2, float uc) const override;
  float pdf(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override;
  // evaluate(wi), pdf(wi) and sample(u2, uc), bit for bit, with the two
  // lookups decoded together (LpcaEvaluator::evaluatePair).
  render::EvaluatedAndSampled evaluatePdfSample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                                const render::Vec3& wi, const render::Vec2& u2,
                                                float uc) const override;
  // evaluate() at two light directions (as evaluatePdfSample decodes them).
  std::array<render::RGB, 2> evaluatePair(const render::ShadingPoint& sp, const render::Vec3& wo,
                                          const render::Vec3& wi0, const render::Vec3& wi1) const;
  // pi times the value at normal light and view: a Lambert surface's albedo.
  render::RGB albedo(const render::ShadingPoint& sp) const override;
  uint8_t flags() const override { return render::kBsdfDiffuse | render::kBsdfGlossy; }

  const BtfMaterialOptions& options() const { return options_; }
  const LightSamplingTables* samplingTables() const { return tables_.get(); }

 private:
  Eigen::Vector3f lookup(const Eigen::Vector2f& uv, const Eigen::Vector3f& light, const Eigen::Vector3f& view,
                         float u) const;
  int prototypeAt(const Eigen::Vector2f& uv) const;
  // What data sampling looks up at one shading point and wo, once for the
  // pdfs and the draw of a vertex: the view tables' weights around wo and
  // the texel's prototype. Nothing without tables or for wo below the surface.
  struct TableSite {
    DirectionWeights views;
    int prototype = 0;
  };
  std::optional<TableSite> tableSite(const render::ShadingPoint& sp, const render::Vec3& wo) const;
  float pdf(const std::optional<TableSite>& site, const render::Vec3& wo, const render::Vec3& wi) const;
  // sample()'s direction and its pdf, before the lookup; nothing when lost.
  struct Drawn {
    render::Vec3 wi;
    float pdf;
  };
  std::optional<Drawn> draw(const std::optional<TableSite>& site, const render::Vec3& wo, const render::Vec2& u2,
                            float uc) const;
  void buildTables(const Eigen::MatrixXf& prototypes, const DirectionLayout& lights, const DirectionLayout& views);

  BtfMaterialOptions options_;
  std::shared_ptr<const Btf> btf_;
  std::shared_ptr<const CompressedBtf> compressed_;
  std::unique_ptr<BtfEvaluator> raw_;
  std::unique_ptr<LpcaEvaluator> lpca_;
  HemisphereTriangulation views_;
  std::unique_ptr<LightSamplingTables> tables_;
};

// The material of a BTF file, as the scene files load it: a compressed file
// ("lpca" evaluated compressed, other codecs decoded), or a raw one that is
// complete or completed (`dome-btf complete`); a raw file with missing
// entries that was not completed is refused (InputError naming the file).
std::shared_ptr<const render::Material> loadBtfMaterial(const std::filesystem::path& path, BtfMaterialOptions options = {});

// Make "btf" a material type of the renderer's scene files.
void registerBtfMaterialType();

}  // namespace dome::btf
