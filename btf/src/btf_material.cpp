#include "dome/btf/btf_material.h"

#include "dome/btf/btf_file.h"
#include "dome/btf/codec.h"
#include "dome/datasets/error.h"
#include "dome/render/scene_file.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace dome::btf {

namespace {
// The renderer's uv has v up from the image's bottom row; the atlas's texel
// rows count v up from 0 as well (btf.h), so uv maps through unchanged.
Eigen::Vector2f atlasUv(const render::ShadingPoint& sp) { return {sp.uv.x(), sp.uv.y()}; }

void checkOptions(const BtfMaterialOptions& o) {
  if (o.grid < 1 || o.grid > 256) throw InputError("BTF material: sampling grid must be in [1, 256]");
  if (o.subsamples < 1) throw InputError("BTF material: subsamples must be positive");
  if (!(o.cosineFraction >= 0 && o.cosineFraction <= 1))
    throw InputError("BTF material: cosine fraction must be in [0, 1]");
}
}  // namespace

BtfMaterial::BtfMaterial(std::shared_ptr<const Btf> btf, BtfMaterialOptions options)
    : options_(options), btf_(std::move(btf)), raw_(std::make_unique<BtfEvaluator>(*btf_, false)),
      views_(btf_->views.directions) {
  checkOptions(options_);
  if (options_.sampling != BtfSampling::Data) return;
  // One prototype: the mean ABRDF over all texels (compress with LPCA for
  // per-cluster tables).
  size_t d = btf_->dimension(), n = btf_->texelCount();
  std::vector<double> sum(d, 0.0);
  for (size_t t = 0; t < n; ++t)
    for (size_t i = 0; i < d; ++i) sum[i] += halfToFloat(btf_->values[t * d + i]);
  Eigen::MatrixXf mean(1, Eigen::Index(d));
  for (size_t i = 0; i < d; ++i) mean(0, Eigen::Index(i)) = float(sum[i] / double(std::max<size_t>(1, n)));
  buildTables(mean, btf_->lights, btf_->views);
}

BtfMaterial::BtfMaterial(std::shared_ptr<const CompressedBtf> lpca, BtfMaterialOptions options)
    : options_(options), compressed_(std::move(lpca)), lpca_(std::make_unique<LpcaEvaluator>(*compressed_)),
      views_(compressed_->views.directions) {
  checkOptions(options_);
  if (options_.sampling == BtfSampling::Data) buildTables(lpca_->means(), compressed_->lights, compressed_->views);
}

void BtfMaterial::buildTables(const Eigen::MatrixXf& prototypes, const DirectionLayout& lights,
                              const DirectionLayout& views) {
  tables_ = std::make_unique<LightSamplingTables>(prototypes, lights, views, options_.grid, options_.subsamples);
}

Eigen::Vector3f BtfMaterial::lookup(const Eigen::Vector2f& uv, const Eigen::Vector3f& light, const Eigen::Vector3f& view,
                                    float u) const {
  return lpca_ ? lpca_->evaluate(uv, light, view, {options_.texelFilter, options_.directionFilter}, u)
               : raw_->evaluate(uv, light, view);
}

int BtfMaterial::prototypeAt(const Eigen::Vector2f& uv) const { return lpca_ ? lpca_->cluster(lpca_->texelAt(uv)) : 0; }

render::RGB BtfMaterial::evaluate(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const {
  if (wo.z() <= 0 || wi.z() <= 0) return render::RGB::Zero();
  return lookup(atlasUv(sp), wi, wo, sp.filterSample).cwiseMax(0.f).array();
}

std::optional<BtfMaterial::TableSite> BtfMaterial::tableSite(const render::ShadingPoint& sp,
                                                             const render::Vec3& wo) const {
  if (!tables_ || !(wo.z() > 0)) return std::nullopt;
  return TableSite{views_.weights(wo), prototypeAt(atlasUv(sp))};
}

std::optional<BtfMaterial::Drawn> BtfMaterial::draw(const std::optional<TableSite>& site, const render::Vec3& wo,
                                                    const render::Vec2& u2, float uc) const {
  if (wo.z() <= 0) return std::nullopt;
  render::Vec3 wi;
  const float a = options_.cosineFraction;
  if (!site || uc < a) {
    wi = render::sampleCosineHemisphere(u2);
  } else {
    // The remainder of uc picks one of the view tables around wo by its weight.
    float t = std::min((uc - a) / (1 - a), std::nextafter(1.f, 0.f));
    const DirectionWeights& vw = site->views;
    int pick = 0;
    float cumulative = 0;
    for (int i = 0; i < 3; ++i) {
      if (vw.weight[size_t(i)] == 0) continue;
      pick = i;
      cumulative += vw.weight[size_t(i)];
      if (t < cumulative) break;
    }
    wi = tables_->sample(site->prototype, vw.index[size_t(pick)], u2, nullptr);
  }
  if (!(wi.z() > 0)) return std::nullopt;
  float p = pdf(site, wo, wi);
  if (!(p > 0)) return std::nullopt;
  return Drawn{wi, p};
}

namespace {
render::BsdfSample bsdfSample(const render::Vec3& wi, float pdf, const render::RGB& f, bool tables) {
  render::BsdfSample s;
  s.wi = wi;
  s.pdf = pdf;
  s.value = f / pdf;
  s.flags = tables ? render::kBsdfGlossy : render::kBsdfDiffuse;
  return s;
}
}  // namespace

std::optional<render::BsdfSample> BtfMaterial::sample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                                      const render::Vec2& u2, float uc) const {
  const std::optional<Drawn> d = draw(tableSite(sp, wo), wo, u2, uc);
  if (!d) return std::nullopt;
  return bsdfSample(d->wi, d->pdf, evaluate(sp, wo, d->wi), tables_ != nullptr);
}

std::array<render::RGB, 2> BtfMaterial::evaluatePair(const render::ShadingPoint& sp, const render::Vec3& wo,
                                                     const render::Vec3& wi0, const render::Vec3& wi1) const {
  // evaluate()'s test per direction; the pair decode when both pass.
  const bool first = !(wo.z() <= 0 || wi0.z() <= 0), second = !(wo.z() <= 0 || wi1.z() <= 0);
  if (!(first && second && lpca_)) return {evaluate(sp, wo, wi0), evaluate(sp, wo, wi1)};
  const std::array<Eigen::Vector3f, 2> v =
      lpca_->evaluatePair(atlasUv(sp), wi0, wi1, wo, {options_.texelFilter, options_.directionFilter}, sp.filterSample);
  return {v[0].cwiseMax(0.f).array(), v[1].cwiseMax(0.f).array()};
}

render::EvaluatedAndSampled BtfMaterial::evaluatePdfSample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                                           const render::Vec3& wi, const render::Vec2& u2,
                                                           float uc) const {
  // The two directions' pdfs share the table lookups at (sp, wo).
  const std::optional<TableSite> site = tableSite(sp, wo);
  render::EvaluatedAndSampled r;
  r.pdf = pdf(site, wo, wi);
  const std::optional<Drawn> d = draw(site, wo, u2, uc);
  if (!d) {
    r.f = evaluate(sp, wo, wi);
    return r;
  }
  const std::array<render::RGB, 2> f = evaluatePair(sp, wo, wi, d->wi);
  r.f = f[0];
  r.sample = bsdfSample(d->wi, d->pdf, f[1], tables_ != nullptr);
  return r;
}

float BtfMaterial::pdf(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const {
  if (!(wo.z() > 0 && wi.z() > 0)) return 0.f;  // before the table lookups
  return pdf(tableSite(sp, wo), wo, wi);
}

float BtfMaterial::pdf(const std::optional<TableSite>& site, const render::Vec3& wo, const render::Vec3& wi) const {
  if (!(wo.z() > 0 && wi.z() > 0)) return 0.f;
  float cosine = wi.z() / render::kPi;
  if (!site) return cosine;
  const float a = options_.cosineFraction;
  const DirectionWeights& vw = site->views;
  float data = 0;
  for (int i = 0; i < 3; ++i)
    if (vw.weight[size_t(i)] > 0)
      data += vw.weight[size_t(i)] * tables_->pdf(site->prototype, vw.index[size_t(i)], wi);
  return a * cosine + (1 - a) * data;
}

render::RGB BtfMaterial::albedo(const render::ShadingPoint& sp) const {
  Eigen::Vector3f up = Eigen::Vector3f::UnitZ();
  // Blended whatever the filters (an AOV for denoisers: no added noise).
  const Eigen::Vector3f value = lpca_ ? lpca_->evaluate(atlasUv(sp), up, up) : raw_->evaluate(atlasUv(sp), up, up);
  return (render::kPi * value).cwiseMax(0.f).array();
}

namespace {
template <typename T>
T optionalKey(const nlohmann::json& j, const char* key, T fallback, const std::string& where) {
  auto it = j.find(key);
  if (it == j.end()) return fallback;
  try {
    return it->get<T>();
  } catch (const nlohmann::json::exception&) {
    throw InputError(where + ": key '" + key + "' has the wrong type");
  }
}
}  // namespace

std::shared_ptr<const render::Material> loadBtfMaterial(const std::filesystem::path& path, BtfMaterialOptions options) {
  if (btfFileKind(path) == "compressed") {
    auto compressed = std::make_shared<const CompressedBtf>(readCompressedBtf(path));
    if (compressed->codec == "lpca") return std::make_shared<const BtfMaterial>(compressed, options);
    return std::make_shared<const BtfMaterial>(std::make_shared<const Btf>(decodeCompressed(*compressed)), options);
  }
  Btf raw = readBtf(path);
  if (!raw.usable())
    throw InputError(path.string() + ": the raw BTF has missing entries and is not completed; run `dome-btf complete` first");
  // A completed BTF's mask is provenance only: rendering never reads it.
  raw.missing = {};
  return std::make_shared<const BtfMaterial>(std::make_shared<const Btf>(std::move(raw)), options);
}

void registerBtfMaterialType() {
  render::registerMaterialType(
      "btf", {"file", "sampling", "sampling_grid", "cosine_fraction", "texel_filter", "direction_filter"},
      [](const nlohmann::json& j, const std::filesystem::path& baseDir, const std::string& where) {
        auto it = j.find("file");
        if (it == j.end() || !it->is_string()) throw InputError(where + ": key 'file': missing or not a string");
        std::filesystem::path path = it->get<std::string>();
        if (path.is_relative()) path = baseDir / path;
        BtfMaterialOptions options;
        std::string sampling = optionalKey<std::string>(j, "sampling", "data", where);
        if (sampling == "cosine")
          options.sampling = BtfSampling::Cosine;
        else if (sampling != "data")
          throw InputError(where + ": key 'sampling': '" + sampling + "' is neither 'data' nor 'cosine'");
        options.grid = optionalKey<int>(j, "sampling_grid", options.grid, where);
        options.cosineFraction = optionalKey<float>(j, "cosine_fraction", options.cosineFraction, where);
        std::string filter = optionalKey<std::string>(j, "texel_filter", "exact", where);
        if (filter == "dominant")
          options.texelFilter = LpcaEvaluator::TexelFilter::Dominant;
        else if (filter == "stochastic")
          options.texelFilter = LpcaEvaluator::TexelFilter::Stochastic;
        else if (filter != "exact")
          throw InputError(where + ": key 'texel_filter': '" + filter +
                           "' is none of 'exact', 'dominant', 'stochastic'");
        std::string directions = optionalKey<std::string>(j, "direction_filter", "interpolate", where);
        if (directions == "stochastic")
          options.directionFilter = LpcaEvaluator::DirectionFilter::Stochastic;
        else if (directions != "interpolate")
          throw InputError(where + ": key 'direction_filter': '" + directions +
                           "' is neither 'interpolate' nor 'stochastic'");
        try {
          checkOptions(options);
        } catch (const InputError& e) {
          throw InputError(where + ": " + e.what());
        }
        return loadBtfMaterial(path, options);
      });
}

}  // namespace dome::btf
