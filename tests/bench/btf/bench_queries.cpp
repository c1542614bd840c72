#include "bench_queries.h"

#include "dome/btf/synthetic.h"
#include "dome/datasets/random.h"

#ifdef DOME_BTF_BENCH_WITH_RENDER
#include "dome/btf/btf_material.h"
#include "dome/btf/codec.h"
#include "dome/datasets/mesh.h"
#include "dome/render/environment.h"
#include "dome/render/integrator.h"
#include "dome/render/materials.h"
#include "dome/render/scene.h"

#include <filesystem>
#endif

#include <cmath>

namespace dome::btf::bench {

std::vector<Eigen::Vector3f> directions(int n, uint64_t seed) {
  dome::Rng rng(seed);
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < n; ++i) {
    float z = 0.1f + 0.9f * rng.uniformFloat(), phi = 6.2831853f * rng.uniformFloat(), r = std::sqrt(1 - z * z);
    out.push_back({r * std::cos(phi), r * std::sin(phi), z});
  }
  return out;
}

#ifdef DOME_BTF_BENCH_WITH_RENDER
std::shared_ptr<const CompressedBtf> lpcaBtf(int rings, int size) {
  SyntheticBtfSpec spec;
  spec.width = spec.height = size;
  spec.lights = spec.views = bonnLayout(rings);
  return std::make_shared<const CompressedBtf>(
      makeCodec("lpca", {{"clusters", 16}, {"components", 8}, {"max_iterations", 5}})->encode(syntheticBtf(spec)));
}
const std::shared_ptr<const CompressedBtf>& lpca151() {
  static const auto c = lpcaBtf(10);
  return c;
}
const std::shared_ptr<const CompressedBtf>& lpca151Atlas128() {
  static const auto c = lpcaBtf(10, 128);
  return c;
}

const QuerySet& randomQueries() {
  static const QuerySet q = [] {
    QuerySet q;
    auto wi = directions(4096, 1), wo = directions(4096, 2);
    dome::Rng rng(5);
    for (int i = 0; i < 4096; ++i) {
      Query query;
      query.sp.uv = {rng.uniformFloat(), rng.uniformFloat()};
      query.sp.filterSample = rng.uniformFloat();
      query.wo = wo[size_t(i)], query.wi = wi[size_t(i)];
      q.push_back(query);
    }
    return q;
  }();
  return q;
}

namespace {

// Logs every evaluate() and sample() of the material it wraps (one thread),
// one by one and per path vertex.
class RecordingMaterial final : public render::Material {
 public:
  RecordingMaterial(std::shared_ptr<const render::Material> inner, QuerySet* log, VertexSet* vertices)
      : inner_(std::move(inner)), log_(log), vertices_(vertices) {}
  render::RGB evaluate(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override {
    log_->push_back({sp, wo, wi});
    vertices_->push_back({sp, wo, {wi, wi}, 1});
    return inner_->evaluate(sp, wo, wi);
  }
  std::optional<render::BsdfSample> sample(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec2& u2,
                                           float uc) const override {
    auto s = inner_->sample(sp, wo, u2, uc);
    if (s) {  // sample() evaluates the BTF at its wi
      log_->push_back({sp, wo, s->wi});
      vertices_->push_back({sp, wo, {s->wi, s->wi}, 1});
    }
    return s;
  }
  render::EvaluatedAndSampled evaluatePdfSample(const render::ShadingPoint& sp, const render::Vec3& wo,
                                                const render::Vec3& wi, const render::Vec2& u2,
                                                float uc) const override {
    auto r = inner_->evaluatePdfSample(sp, wo, wi, u2, uc);
    log_->push_back({sp, wo, wi});
    if (r.sample) log_->push_back({sp, wo, r.sample->wi});
    vertices_->push_back({sp, wo, {wi, r.sample ? r.sample->wi : wi}, r.sample ? 2 : 1});
    return r;
  }
  float pdf(const render::ShadingPoint& sp, const render::Vec3& wo, const render::Vec3& wi) const override {
    return inner_->pdf(sp, wo, wi);
  }
  render::RGB albedo(const render::ShadingPoint& sp) const override { return inner_->albedo(sp); }
  uint8_t flags() const override { return inner_->flags(); }

 private:
  std::shared_ptr<const render::Material> inner_;
  QuerySet* log_;
  VertexSet* vertices_;
};

dome::TriangleMesh uvSphere(int rings, int segments) {  // radius 1, u = phi / 2 pi, v = 1 - theta / pi
  dome::TriangleMesh m;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j <= segments; ++j) {
      float theta = float(M_PI) * float(i) / float(rings), phi = 2 * float(M_PI) * float(j) / float(segments);
      Eigen::Vector3f p(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      m.positions.push_back(p);
      m.normals.push_back(p);
      m.uvs.push_back({float(j) / float(segments), 1 - float(i) / float(rings)});
    }
  const int w = segments + 1;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      int a = i * w + j, b = a + 1, c = (i + 1) * w + j + 1, d = (i + 1) * w + j;
      if (i > 0) m.triangles.push_back({a, d, b});
      if (i < rings - 1) m.triangles.push_back({b, d, c});
    }
  return m;
}

struct Recording {
  QuerySet queries;
  VertexSet vertices;
};

const Recording& recording() {
  static const Recording r = [] {
    Recording log;
    BtfMaterialOptions o;  // data sampling, as the renderer's default
    auto btf = std::make_shared<const BtfMaterial>(lpca151(), o);
    render::Scene scene;
    scene.addMesh(uvSphere(48, 96), std::make_shared<const RecordingMaterial>(btf, &log.queries, &log.vertices));
    const std::filesystem::path map = "/usr/share/blender/datafiles/studiolights/world/sunset.exr";
    if (std::filesystem::exists(map))
      scene.setEnvironment(render::ImageEnvironment::load(map));
    else
      scene.setEnvironment(std::make_shared<const render::ConstantEnvironment>(render::RGB(1, 1, 1)));
    scene.commit();
    render::RenderSettings settings;
    settings.maxDepth = 3;
    const int size = 48, spp = 4;
    const render::Vec3 eye(0, -3.2f, 0.8f);
    const render::Vec3 forward = (-eye).normalized(), right = forward.cross(render::Vec3::UnitZ()).normalized(),
                       up = right.cross(forward);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x)
        for (int s = 0; s < spp; ++s) {
          render::IndependentSampler sampler(7, uint64_t(y * size + x), uint64_t(s));
          render::Vec2 jitter = sampler.get2D();
          float px = (float(x) + jitter.x()) / size * 2 - 1, py = 1 - (float(y) + jitter.y()) / size * 2;
          render::Vec3 dir = (forward + 0.42f * (px * right + py * up)).normalized();
          render::pathRadiance(scene, eye, dir, sampler, settings);
        }
    return log;
  }();
  return r;
}

}  // namespace

const QuerySet& renderQueries() { return recording().queries; }
const VertexSet& renderVertices() { return recording().vertices; }

std::shared_ptr<const render::Material> ggx() {
  return std::make_shared<const render::ConductorMaterial>(
      render::GgxDistribution(0.2f, 0.3f), render::ConductorFresnel::fromIor({0.2f, 0.9f, 1.1f}, {3.9f, 2.4f, 2.1f}));
}
std::shared_ptr<const render::Material> lpcaMaterial(const std::shared_ptr<const CompressedBtf>& c,
                                                     LpcaEvaluator::TexelFilter filter,
                                                     LpcaEvaluator::DirectionFilter directions) {
  BtfMaterialOptions o;
  o.sampling = BtfSampling::Cosine;  // evaluate() does not use the tables
  o.texelFilter = filter;
  o.directionFilter = directions;
  return std::make_shared<const BtfMaterial>(c, o);
}
#endif

}  // namespace dome::btf::bench
