// The analytic baseline: per texel, Lambert kd (RGB) + one anisotropic GGX
// lobe ks (RGB), alpha_x, alpha_y along the texel's tangent frame, fitted by
// Ceres (Levenberg-Marquardt, automatic derivatives) to the stored values
// f_r * cos(theta_l) in the least-squares sense. Stored: 8 floats per texel.
#include "dome/btf/analytic_brdf.h"
#include "dome/btf/codec.h"
#include "dome/datasets/error.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

using nlohmann::json;

namespace dome::btf {

namespace {

struct TexelResidual {
  // Entries to fit: light, view, value (3) each.
  const std::vector<Eigen::Vector3d>* lights;
  const std::vector<Eigen::Vector3d>* views;
  const std::vector<std::pair<int, int>>* entries;  // (view, light)
  const std::vector<Eigen::Vector3d>* values;

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    const T* p = parameters[0];
    for (size_t i = 0; i < entries->size(); ++i) {
      const Eigen::Vector3d& l = (*lights)[size_t((*entries)[i].second)];
      const Eigen::Vector3d& v = (*views)[size_t((*entries)[i].first)];
      T lt[3] = {T(l.x()), T(l.y()), T(l.z())}, vt[3] = {T(v.x()), T(v.y()), T(v.z())};
      T lobe = ggxLobeCos(lt, vt, p[6], p[7]);
      T diffuse = T(M_1_PI) * lt[2];
      for (int c = 0; c < 3; ++c) residuals[3 * i + size_t(c)] = p[c] * diffuse + p[3 + c] * lobe - T((*values)[i][c]);
    }
    return true;
  }
};

class AnalyticCodec : public Codec {
 public:
  explicit AnalyticCodec(json p) : params_(std::move(p)) {
    maxEntries_ = params_.value("max_entries", 2048);
    iterations_ = params_.value("iterations", 50);
    if (maxEntries_ < 8) throw InputError("analytic: max_entries must be at least 8");
  }
  std::string name() const override { return "analytic"; }

  CompressedBtf encode(const Btf& btf) const override {
    std::vector<Eigen::Vector3d> lights, views;
    for (const auto& d : btf.lights.directions) lights.push_back(d.cast<double>());
    for (const auto& d : btf.views.directions) views.push_back(d.cast<double>());
    // A fixed, evenly strided subset of the (view, light) pairs above the horizon.
    std::vector<std::pair<int, int>> all;
    for (size_t v = 0; v < views.size(); ++v)
      for (size_t l = 0; l < lights.size(); ++l)
        if (views[v].z() > 0 && lights[l].z() > 0) all.push_back({int(v), int(l)});
    std::vector<std::pair<int, int>> entries;
    size_t stride = std::max<size_t>(1, (all.size() + size_t(maxEntries_) - 1) / size_t(maxEntries_));
    for (size_t i = 0; i < all.size(); i += stride) entries.push_back(all[i]);
    size_t n = btf.texelCount();
    std::vector<float> params(n * 8);
#pragma omp parallel for schedule(dynamic, 4)
    for (long long t = 0; t < (long long)n; ++t) {
      std::vector<Eigen::Vector3d> values;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto& [v, l] : entries) {
        values.push_back(btf.rgb(size_t(t), size_t(v), size_t(l)).cast<double>());
        mean += values.back() / (M_1_PI * lights[size_t(l)].z());
      }
      mean /= double(entries.size());
      double p[8] = {0.7 * mean.x(), 0.7 * mean.y(), 0.7 * mean.z(), 0.1, 0.1, 0.1, 0.3, 0.3};
      ceres::Problem problem;
      auto* cost = new ceres::DynamicAutoDiffCostFunction<TexelResidual, 8>(new TexelResidual{&lights, &views, &entries, &values});
      cost->AddParameterBlock(8);
      cost->SetNumResiduals(int(3 * entries.size()));
      problem.AddResidualBlock(cost, nullptr, p);
      for (int i = 0; i < 6; ++i) problem.SetParameterLowerBound(p, i, 0.0);
      for (int i = 6; i < 8; ++i) {
        problem.SetParameterLowerBound(p, i, 0.02);
        problem.SetParameterUpperBound(p, i, 2.0);
      }
      ceres::Solver::Options options;
      options.max_num_iterations = iterations_;
      options.num_threads = 1;
      options.logging_type = ceres::SILENT;
      options.linear_solver_type = ceres::DENSE_QR;
      ceres::Solver::Summary summary;
      ceres::Solve(options, &problem, &summary);
      for (int i = 0; i < 8; ++i) params[size_t(t) * 8 + size_t(i)] = float(p[i]);
    }
    CompressedBtf c;
    c.codec = name();
    c.params = params_;
    c.params["fitted_entries"] = entries.size();
    c.width = btf.width;
    c.height = btf.height;
    c.lights = btf.lights;
    c.views = btf.views;
    c.arrays["analytic_params"] = NpyArray::fromFloats({int64_t(n), 8}, params.data());
    return c;
  }

  Btf decode(const CompressedBtf& c) const override {
    Btf btf = makeBtf(c.width, c.height, c.lights, c.views);
    auto it = c.arrays.find("analytic_params");
    if (it == c.arrays.end()) throw InputError("compressed BTF (analytic) lacks array 'analytic_params'");
    std::vector<float> p = it->second.toFloats();
    if (p.size() != btf.texelCount() * 8) throw InputError("analytic_params has the wrong size");
#pragma omp parallel for schedule(static)
    for (long long t = 0; t < (long long)btf.texelCount(); ++t) {
      const float* q = &p[size_t(t) * 8];
      AnalyticMaterial m;
      m.kd = {q[0], q[1], q[2]};
      m.ks = {q[3], q[4], q[5]};
      m.alphaX = q[6];
      m.alphaY = q[7];
      for (size_t v = 0; v < btf.viewCount(); ++v)
        for (size_t l = 0; l < btf.lightCount(); ++l)
          btf.setRgb(size_t(t), v, l, evaluateAnalytic(m, btf.lights.directions[l], btf.views.directions[v]));
    }
    return btf;
  }

 private:
  json params_;
  int maxEntries_, iterations_;
};

}  // namespace

std::unique_ptr<Codec> makeAnalyticCodec(const json& params) { return std::make_unique<AnalyticCodec>(params); }

}  // namespace dome::btf
