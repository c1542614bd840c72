#include "dome/btf/codec.h"

#include "dome/btf/linalg.h"
#include "dome/btf/lpca.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"

#include <Eigen/Dense>

#include <cmath>

using nlohmann::json;

namespace dome::btf {

NpyArray floatArray(const Eigen::MatrixXf& m) {
  RowMatrixXf r = m;
  return NpyArray::fromFloats({int64_t(m.rows()), int64_t(m.cols())}, r.data());
}

Eigen::MatrixXf floatMatrix(const NpyArray& a, Eigen::Index rows, Eigen::Index cols, const std::string& what) {
  if (a.count() != size_t(rows * cols)) throw InputError("compressed array '" + what + "' has the wrong size");
  std::vector<float> f = a.toFloats();
  return Eigen::Map<RowMatrixXf>(f.data(), rows, cols);
}

static const NpyArray& arrayOf(const CompressedBtf& c, const std::string& name) {
  auto it = c.arrays.find(name);
  if (it == c.arrays.end()) throw InputError("compressed BTF (" + c.codec + ") lacks array '" + name + "'");
  return it->second;
}

void storeHalf(CompressedBtf& c) {
  for (auto& [name, array] : c.arrays) {
    if (array.dtype != "<f4") continue;
    std::vector<float> f = array.toFloats();
    std::vector<uint16_t> h(f.size());
    for (size_t i = 0; i < f.size(); ++i) h[i] = floatToHalf(f[i]);
    array = NpyArray::fromHalfs(array.shape, h.data());
  }
}

static CompressedBtf emptyCompressed(const Btf& btf, const std::string& codec, const json& params) {
  CompressedBtf c;
  c.codec = codec;
  c.params = params;
  c.width = btf.width;
  c.height = btf.height;
  c.lights = btf.lights;
  c.views = btf.views;
  return c;
}

static Btf emptyBtf(const CompressedBtf& c) { return makeBtf(c.width, c.height, c.lights, c.views); }

template <typename T>
static T param(const json& p, const char* key, T fallback) {
  if (!p.contains(key)) return fallback;
  try {
    return p.at(key).get<T>();
  } catch (const json::exception&) {
    throw InputError(std::string("codec parameter '") + key + "' has the wrong type");
  }
}

// ---- colour ----

static const Eigen::Matrix3f& yuvToRgbMatrix() {
  static const Eigen::Matrix3f m = (Eigen::Matrix3f() << 1, 0, 1.13983f, 1, -0.39465f, -0.5806f, 1, 2.03211f, 0).finished();
  return m;
}
static const Eigen::Matrix3f& rgbToYuvMatrix() {
  static const Eigen::Matrix3f m = yuvToRgbMatrix().inverse();
  return m;
}

bool colorModelSupported(int model) { return model == 0 || model == 1 || model == 11 || model == 12; }

Eigen::Vector3f decorrelate(int model, const Eigen::Vector3f& rgb, float eps) {
  switch (model) {
    case 0: return rgb;
    case 1: return rgbToYuvMatrix() * rgb;
    case 11: {
      Eigen::Vector3f yuv = rgbToYuvMatrix() * rgb;
      float y = std::max(yuv[0], 0.0f) + eps;
      return {std::log(y), yuv[1] / y, yuv[2] / y};
    }
    case 12: return {std::log(std::max(rgb[0], 0.0f) + eps), std::log(std::max(rgb[1], 0.0f) + eps), std::log(std::max(rgb[2], 0.0f) + eps)};
  }
  throw InputError("unsupported colour model " + std::to_string(model));
}

Eigen::Vector3f undecorrelate(int model, const Eigen::Vector3f& v, float eps) {
  switch (model) {
    case 0: return v;
    case 1: return yuvToRgbMatrix() * v;
    case 11: {
      float y = std::exp(v[0]);  // = Y + eps
      return yuvToRgbMatrix() * Eigen::Vector3f(y - eps, v[1] * y, v[2] * y);
    }
    case 12: return {std::exp(v[0]) - eps, std::exp(v[1]) - eps, std::exp(v[2]) - eps};
  }
  throw InputError("unsupported colour model " + std::to_string(model));
}

namespace {

// Rows of texels in chunks, to keep float copies bounded.
template <typename F>
void decodeTexels(Btf& btf, F rowsOf) {
  const size_t chunk = 4096;
  for (size_t first = 0; first < btf.texelCount(); first += chunk) {
    size_t count = std::min(chunk, btf.texelCount() - first);
    setTexels(btf, rowsOf(first, count), first);
  }
}

// ---- lpca ----

class LpcaCodec : public Codec {
 public:
  explicit LpcaCodec(json p) : params_(std::move(p)) {
    options_.clusters = param(params_, "clusters", 16);
    options_.components = param(params_, "components", 8);
    options_.maxIterations = param(params_, "max_iterations", 40);
    options_.tolerance = param(params_, "tolerance", 1e-4);
    options_.reducedRank = param(params_, "reduced_rank", 0);
    options_.powerIterations = param(params_, "power_iterations", 0);
    options_.seed = param<uint64_t>(params_, "seed", 1);
  }
  std::string name() const override { return "lpca"; }
  CompressedBtf encode(const Btf& btf) const override {
    LpcaOptions options = options_;
    options.progress = progress;
    LpcaResult r = fitLpca(texelMatrix(btf), options);
    json p = params_;
    p["clusters"] = options_.clusters;
    p["components"] = options_.components;
    p["rmse_per_iteration"] = r.rmsePerIteration;
    p["iterations"] = r.iterations;
    CompressedBtf c = emptyCompressed(btf, name(), p);
    int k = options_.clusters, cc = options_.components;
    int64_t d = int64_t(btf.dimension());
    c.arrays["lpca_means"] = floatArray(r.model.means);
    std::vector<float> bases;
    for (int i = 0; i < k; ++i) {
      RowMatrixXf bt = r.model.bases[size_t(i)].transpose();  // C x D
      bases.insert(bases.end(), bt.data(), bt.data() + bt.size());
    }
    c.arrays["lpca_bases"] = NpyArray::fromFloats({k, cc, d}, bases.data());
    c.arrays["lpca_cluster"] = NpyArray::fromInts({int64_t(r.assignment.size())}, r.assignment.data());
    c.arrays["lpca_coeffs"] = floatArray(r.coefficients);
    return c;
  }
  Btf decode(const CompressedBtf& c) const override {
    Btf btf = emptyBtf(c);
    LpcaCompressed l = lpcaFromCompressed(c);
    const LpcaModel& model = l.model;
    const std::vector<int32_t>& assignment = l.assignment;
    const Eigen::MatrixXf& coeffs = l.coefficients;
    decodeTexels(btf, [&](size_t first, size_t count) {
      std::vector<int32_t> a(assignment.begin() + long(first), assignment.begin() + long(first + count));
      return decodeLpca(model, a, coeffs.middleRows(Eigen::Index(first), Eigen::Index(count)));
    });
    return btf;
  }

 private:
  json params_;
  LpcaOptions options_;
};

// ---- global PCA ----

class PcaCodec : public Codec {
 public:
  explicit PcaCodec(json p) : params_(std::move(p)) {
    components_ = param(params_, "components", 16);
    power_ = param(params_, "power_iterations", 2);
    seed_ = param<uint64_t>(params_, "seed", 1);
  }
  std::string name() const override { return "pca"; }
  CompressedBtf encode(const Btf& btf) const override {
    RowMatrixXf x = texelMatrix(btf);
    Eigen::VectorXf mean = columnMeans(x);
    int c = int(std::min<Eigen::Index>(components_, std::min(x.rows(), x.cols())));
    TruncatedSvd svd = randomizedSvd(x, c, 16, power_, seed_, mean);
    json p = params_;
    p["components"] = c;
    CompressedBtf out = emptyCompressed(btf, name(), p);
    out.arrays["pca_mean"] = NpyArray::fromFloats({int64_t(mean.size())}, mean.data());
    out.arrays["pca_basis"] = floatArray(svd.basis.transpose());
    out.arrays["pca_coeffs"] = floatArray(svd.coords);
    return out;
  }
  Btf decode(const CompressedBtf& c) const override {
    Btf btf = emptyBtf(c);
    Eigen::Index d = Eigen::Index(btf.dimension()), n = Eigen::Index(btf.texelCount());
    const NpyArray& basis = arrayOf(c, "pca_basis");
    if (basis.shape.size() != 2 || basis.shape[1] != d) throw InputError("pca_basis has the wrong shape");
    Eigen::Index cc = basis.shape[0];
    Eigen::MatrixXf b = floatMatrix(basis, cc, d, "pca_basis");
    Eigen::RowVectorXf mean = floatMatrix(arrayOf(c, "pca_mean"), 1, d, "pca_mean");
    Eigen::MatrixXf coeffs = floatMatrix(arrayOf(c, "pca_coeffs"), n, cc, "pca_coeffs");
    decodeTexels(btf, [&](size_t first, size_t count) {
      RowMatrixXf rows = coeffs.middleRows(Eigen::Index(first), Eigen::Index(count)) * b;
      rows.rowwise() += mean;
      return rows;
    });
    return btf;
  }

 private:
  json params_;
  int components_, power_;
  uint64_t seed_;
};

// ---- per-view PCA ----

class PerViewCodec : public Codec {
 public:
  explicit PerViewCodec(json p) : params_(std::move(p)) {
    components_ = param(params_, "components", 8);
    seed_ = param<uint64_t>(params_, "seed", 1);
  }
  std::string name() const override { return "perview"; }
  CompressedBtf encode(const Btf& btf) const override {
    Eigen::Index n = Eigen::Index(btf.texelCount()), w = Eigen::Index(3 * btf.lightCount());
    int64_t views = int64_t(btf.viewCount());
    int c = int(std::min<Eigen::Index>(components_, std::min(n, w)));
    std::vector<float> means, bases, coeffs(size_t(views) * size_t(n) * size_t(c));
    RowMatrixXf x = texelMatrix(btf);
    for (int64_t v = 0; v < views; ++v) {
      RowMatrixXf block = x.middleCols(Eigen::Index(v) * w, w);
      Eigen::VectorXf mean = columnMeans(block);
      TruncatedSvd svd = randomizedSvd(block, c, 8, 2, hashSeed(seed_, uint64_t(v)), mean);
      means.insert(means.end(), mean.data(), mean.data() + mean.size());
      RowMatrixXf bt = svd.basis.transpose();
      bases.insert(bases.end(), bt.data(), bt.data() + bt.size());
      RowMatrixXf co = svd.coords;
      std::copy(co.data(), co.data() + co.size(), coeffs.begin() + long(size_t(v) * size_t(n) * size_t(c)));
    }
    json p = params_;
    p["components"] = c;
    CompressedBtf out = emptyCompressed(btf, name(), p);
    out.arrays["perview_means"] = NpyArray::fromFloats({views, int64_t(w)}, means.data());
    out.arrays["perview_bases"] = NpyArray::fromFloats({views, c, int64_t(w)}, bases.data());
    out.arrays["perview_coeffs"] = NpyArray::fromFloats({views, int64_t(n), c}, coeffs.data());
    return out;
  }
  Btf decode(const CompressedBtf& c) const override {
    Btf btf = emptyBtf(c);
    Eigen::Index n = Eigen::Index(btf.texelCount()), w = Eigen::Index(3 * btf.lightCount());
    Eigen::Index views = Eigen::Index(btf.viewCount());
    const NpyArray& basesArray = arrayOf(c, "perview_bases");
    if (basesArray.shape.size() != 3 || basesArray.shape[0] != views || basesArray.shape[2] != w)
      throw InputError("perview_bases has the wrong shape");
    Eigen::Index cc = basesArray.shape[1];
    std::vector<float> bases = basesArray.toFloats(), means = arrayOf(c, "perview_means").toFloats(),
                       coeffs = arrayOf(c, "perview_coeffs").toFloats();
    if (means.size() != size_t(views * w) || coeffs.size() != size_t(views * n * cc)) throw InputError("perview arrays have the wrong size");
    RowMatrixXf x(n, Eigen::Index(btf.dimension()));
    for (Eigen::Index v = 0; v < views; ++v) {
      Eigen::Map<RowMatrixXf> b(bases.data() + v * cc * w, cc, w), co(coeffs.data() + v * n * cc, n, cc);
      Eigen::Map<Eigen::RowVectorXf> mean(means.data() + v * w, w);
      x.middleCols(v * w, w) = (co * b).rowwise() + mean;
    }
    setTexels(btf, x);
    return btf;
  }

 private:
  json params_;
  int components_;
  uint64_t seed_;
};

// ---- decorrelated full matrix factorisation ----

class FmfCodec : public Codec {
 public:
  explicit FmfCodec(json p) : params_(std::move(p)) {
    components_ = param(params_, "components", 16);
    chroma_ = param(params_, "chroma_components", components_);
    model_ = param(params_, "color_model", 11);
    eps_ = param(params_, "eps", 1e-5f);
    seed_ = param<uint64_t>(params_, "seed", 1);
    if (!colorModelSupported(model_)) throw InputError("fmf: unsupported colour model " + std::to_string(model_));
  }
  std::string name() const override { return "fmf"; }
  CompressedBtf encode(const Btf& btf) const override {
    Eigen::Index n = Eigen::Index(btf.texelCount()), e = Eigen::Index(btf.entriesPerTexel());
    std::vector<RowMatrixXf> channels(3, RowMatrixXf(n, e));
#pragma omp parallel for schedule(static)
    for (Eigen::Index t = 0; t < n; ++t)
      for (Eigen::Index i = 0; i < e; ++i) {
        const uint16_t* v = &btf.values[size_t(3 * (t * e + i))];
        Eigen::Vector3f d = decorrelate(model_, {halfToFloat(v[0]), halfToFloat(v[1]), halfToFloat(v[2])}, eps_);
        for (int c = 0; c < 3; ++c) channels[size_t(c)](t, i) = d[c];
      }
    json p = params_;
    p["layout"] = "dfmf";
    p["color_model"] = model_;
    p["eps"] = eps_;
    CompressedBtf out = emptyCompressed(btf, name(), p);
    std::vector<int> used;
    for (int c = 0; c < 3; ++c) {
      int k = int(std::min<Eigen::Index>(c == 0 ? components_ : chroma_, std::min(n, e)));
      used.push_back(k);
      TruncatedSvd svd = randomizedSvd(channels[size_t(c)], k, 16, 2, hashSeed(seed_, uint64_t(c)));
      std::string s = std::to_string(c);
      out.arrays["fmf_S_" + s] = NpyArray::fromFloats({k}, svd.singular.data());
      out.arrays["fmf_U_" + s] = floatArray(svd.basis);    // entries x k
      out.arrays["fmf_SxV_" + s] = floatArray(svd.coords);  // texels x k
    }
    out.params["components_per_channel"] = used;
    return out;
  }
  Btf decode(const CompressedBtf& c) const override {
    Btf btf = emptyBtf(c);
    Eigen::Index n = Eigen::Index(btf.texelCount()), e = Eigen::Index(btf.entriesPerTexel());
    std::string layout = param<std::string>(c.params, "layout", "dfmf");
    bool logData = param(c.params, "log_data", false);  // FMF files with dynamic range reduction
    if (layout == "fmf") {  // one matrix, rows = (entry, channel) with channel fastest
      const NpyArray& u = arrayOf(c, "fmf_U_0");
      if (u.shape.size() != 2 || u.shape[0] != 3 * e) throw InputError("fmf_U_0 must have 3 * views * lights rows");
      Eigen::Index k = u.shape[1];
      Eigen::MatrixXf um = floatMatrix(u, 3 * e, k, "fmf_U_0"), sv = floatMatrix(arrayOf(c, "fmf_SxV_0"), n, k, "fmf_SxV_0");
      decodeTexels(btf, [&](size_t first, size_t count) {
        RowMatrixXf rows = sv.middleRows(Eigen::Index(first), Eigen::Index(count)) * um.transpose();
        if (logData) rows = (rows.array().exp() - eps_).matrix();
        return rows;
      });
      return btf;
    }
    if (layout != "dfmf") throw InputError("fmf: unknown layout '" + layout + "'");
    std::vector<Eigen::MatrixXf> u(3), sv(3);
    for (int ch = 0; ch < 3; ++ch) {
      std::string s = std::to_string(ch);
      const NpyArray& ua = arrayOf(c, "fmf_U_" + s);
      if (ua.shape.size() != 2 || ua.shape[0] != e) throw InputError("fmf_U_" + s + " must have views * lights rows");
      u[size_t(ch)] = floatMatrix(ua, e, ua.shape[1], "fmf_U_" + s);
      sv[size_t(ch)] = floatMatrix(arrayOf(c, "fmf_SxV_" + s), n, ua.shape[1], "fmf_SxV_" + s);
    }
    int model = param(c.params, "color_model", 11);
    float eps = param(c.params, "eps", 1e-5f);
    decodeTexels(btf, [&](size_t first, size_t count) {
      std::vector<RowMatrixXf> d(3);
      for (int ch = 0; ch < 3; ++ch)
        d[size_t(ch)] = sv[size_t(ch)].middleRows(Eigen::Index(first), Eigen::Index(count)) * u[size_t(ch)].transpose();
      RowMatrixXf rows(Eigen::Index(count), 3 * e);
      for (Eigen::Index t = 0; t < Eigen::Index(count); ++t)
        for (Eigen::Index i = 0; i < e; ++i) {
          Eigen::Vector3f rgb = undecorrelate(model, {d[0](t, i), d[1](t, i), d[2](t, i)}, eps);
          rows.row(t).segment<3>(3 * i) = rgb.transpose();
        }
      return rows;
    });
    return btf;
  }

 private:
  json params_;
  int components_, chroma_, model_;
  float eps_;
  uint64_t seed_;
};

// Applies "half" after encoding.
class HalfWrapper : public Codec {
 public:
  explicit HalfWrapper(std::unique_ptr<Codec> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  CompressedBtf encode(const Btf& btf) const override {
    inner_->progress = progress;
    CompressedBtf c = inner_->encode(btf);
    storeHalf(c);
    c.params["half"] = true;
    return c;
  }
  Btf decode(const CompressedBtf& c) const override { return inner_->decode(c); }

 private:
  std::unique_ptr<Codec> inner_;
};

}  // namespace

const std::vector<std::string>& codecNames() {
  static const std::vector<std::string> names = {"lpca", "pca", "perview", "fmf", "analytic"};
  return names;
}

std::unique_ptr<Codec> makeCodec(const std::string& name, const json& params) {
  std::unique_ptr<Codec> codec;
  if (name == "lpca") codec = std::make_unique<LpcaCodec>(params);
  else if (name == "pca") codec = std::make_unique<PcaCodec>(params);
  else if (name == "perview") codec = std::make_unique<PerViewCodec>(params);
  else if (name == "fmf") codec = std::make_unique<FmfCodec>(params);
  else if (name == "analytic") codec = makeAnalyticCodec(params);
  else throw InputError("unknown codec '" + name + "' (lpca, pca, perview, fmf, analytic)");
  if (params.contains("half") && params["half"].is_boolean() && params["half"].get<bool>())
    codec = std::make_unique<HalfWrapper>(std::move(codec));
  return codec;
}

Btf decodeCompressed(const CompressedBtf& compressed) { return makeCodec(compressed.codec, compressed.params)->decode(compressed); }


LpcaCompressed lpcaFromCompressed(const CompressedBtf& c) {
  if (c.codec != "lpca") throw InputError("compressed BTF is '" + c.codec + "', not 'lpca'");
  Eigen::Index d = Eigen::Index(3 * c.lights.size() * c.views.size()), n = Eigen::Index(c.width) * c.height;
  const NpyArray& means = arrayOf(c, "lpca_means");
  if (means.shape.size() != 2 || means.shape[1] != d) throw InputError("lpca_means has the wrong shape");
  int k = int(means.shape[0]);
  const NpyArray& basesArray = arrayOf(c, "lpca_bases");
  if (basesArray.shape.size() != 3 || basesArray.shape[0] != k || basesArray.shape[2] != d)
    throw InputError("lpca_bases has the wrong shape");
  int cc = int(basesArray.shape[1]);
  LpcaModel model;
  model.means = floatMatrix(means, k, d, "lpca_means");
  std::vector<float> b = basesArray.toFloats();
  for (int i = 0; i < k; ++i)
    model.bases.push_back(Eigen::Map<RowMatrixXf>(b.data() + size_t(i) * size_t(cc) * size_t(d), cc, d).transpose());
  std::vector<int32_t> assignment = arrayOf(c, "lpca_cluster").toInts();
  if (Eigen::Index(assignment.size()) != n) throw InputError("lpca_cluster has the wrong size");
  for (int32_t a : assignment)
    if (a < 0 || a >= k) throw InputError("lpca_cluster holds a cluster id out of range");
  Eigen::MatrixXf coeffs = floatMatrix(arrayOf(c, "lpca_coeffs"), n, cc, "lpca_coeffs");
  return {std::move(model), std::move(assignment), std::move(coeffs)};
}

}  // namespace dome::btf
