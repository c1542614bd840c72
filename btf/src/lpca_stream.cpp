#include "dome/btf/lpca_stream.h"

#include "dome/btf/codec.h"
#include "dome/datasets/error.h"
#include "seconds_since.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace dome::btf {


std::vector<size_t> strideSample(size_t texels, size_t samples) {
  samples = std::min(samples, texels);
  std::vector<size_t> out(samples);
  for (size_t i = 0; i < samples; ++i) out[i] = size_t((unsigned __int128)i * texels / samples);
  return out;
}

StreamingLpcaReport compressLpcaStreaming(const std::filesystem::path& input, const std::filesystem::path& output,
                                          const StreamingLpcaOptions& options) {
  if (options.chunkTexels == 0 || options.sampleTexels == 0) throw InputError("streaming LPCA: chunk and sample sizes must be positive");
  auto start = std::chrono::steady_clock::now();
  BtfReader reader(input);
  const size_t n = size_t(reader.width()) * size_t(reader.height());
  const size_t d = 3 * reader.lights().size() * reader.views().size();
  StreamingLpcaReport report;
  report.texels = n;
  // Pass 1: the sample, gathered chunk by chunk.
  std::vector<size_t> sample = strideSample(n, options.sampleTexels);
  RowMatrixXf fitRows(Eigen::Index(sample.size()), Eigen::Index(d));
  size_t next = 0;
  for (size_t first = 0; first < n && next < sample.size(); first += options.chunkTexels) {
    size_t count = std::min(options.chunkTexels, n - first);
    if (sample[next] >= first + count) continue;  // nothing sampled here: skip the read
    Btf chunk = reader.readTexels(first, count);
    if (!chunk.usable()) throw InputError(input.string() + ": texels from " + std::to_string(first) + " have missing entries; complete the BTF first");
    for (; next < sample.size() && sample[next] < first + count; ++next)
      for (size_t i = 0; i < d; ++i)
        fitRows(Eigen::Index(next), Eigen::Index(i)) = halfToFloat(chunk.values[(sample[next] - first) * d + i]);
  }
  report.sampled = sample.size();
  LpcaResult fit = fitLpca(fitRows, options.lpca);
  fitRows.resize(0, 0);
  report.fitRmse = fit.rmse;
  report.iterations = fit.iterations;
  report.fitSeconds = secondsSince(start);

  // The model's arrays as the in-memory codec stores them.
  auto start2 = std::chrono::steady_clock::now();
  const int k = fit.model.clusters(), c = fit.model.components();
  CompressedBtf fixed;
  fixed.codec = "lpca";
  fixed.width = reader.width();
  fixed.height = reader.height();
  fixed.lights = reader.lights();
  fixed.views = reader.views();
  fixed.arrays["lpca_means"] = floatArray(fit.model.means);
  std::vector<float> bases;
  for (int i = 0; i < k; ++i) {
    RowMatrixXf bt = fit.model.bases[size_t(i)].transpose();
    bases.insert(bases.end(), bt.data(), bt.data() + bt.size());
  }
  fixed.arrays["lpca_bases"] = NpyArray::fromFloats({k, c, int64_t(d)}, bases.data());
  if (options.half) storeHalf(fixed);
  CompressedStreamWriter writer(output, fixed);
  const std::string coeffType = options.half ? "<f2" : "<f4";
  writer.beginArray("lpca_cluster", "<i4", {int64_t(n)});
  writer.beginArray("lpca_coeffs", coeffType, {int64_t(n), c});
  // Pass 2: encode every texel with the (stored) model.
  LpcaModel model = fit.model;
  if (options.half) {  // encode against the model the decoder will read
    auto round = [](float v) { return roundToHalf(v); };
    model.means = model.means.unaryExpr(round);
    for (Eigen::MatrixXf& basis : model.bases) basis = basis.unaryExpr(round);
  }
  double squared = 0;
  for (size_t first = 0; first < n; first += options.chunkTexels) {
    size_t count = std::min(options.chunkTexels, n - first);
    Btf chunk = reader.readTexels(first, count);
    if (!chunk.usable()) throw InputError(input.string() + ": texels from " + std::to_string(first) + " have missing entries; complete the BTF first");
    RowMatrixXf rows = texelMatrix(chunk);
    std::vector<int32_t> assignment;
    Eigen::MatrixXf coeffs;
    std::vector<double> error = encodeWithModel(model, rows, assignment, coeffs);
    RowMatrixXf rowCoeffs = coeffs;
    if (options.half) {
      std::vector<uint16_t> h(size_t(rowCoeffs.size()));
      for (size_t i = 0; i < h.size(); ++i) h[i] = floatToHalf(rowCoeffs.data()[i]);
      writer.append("lpca_coeffs", h.data(), h.size() * sizeof(uint16_t));
      // The stored coefficients are rounded: measure the error of what is stored.
      for (size_t i = 0; i < h.size(); ++i) rowCoeffs.data()[i] = halfToFloat(h[i]);
      RowMatrixXf decoded = decodeLpca(model, assignment, rowCoeffs);
      squared += double((decoded - rows).cast<double>().squaredNorm());
    } else {
      writer.append("lpca_coeffs", rowCoeffs.data(), size_t(rowCoeffs.size()) * sizeof(float));
      for (double e : error) squared += e;
    }
    writer.append("lpca_cluster", assignment.data(), assignment.size() * sizeof(int32_t));
    ++report.chunks;
  }
  writer.endArray("lpca_cluster");
  writer.endArray("lpca_coeffs");
  report.rmse = std::sqrt(squared / (double(n) * double(d)));
  nlohmann::json params = {{"clusters", k}, {"components", c}, {"max_iterations", options.lpca.maxIterations},
                           {"tolerance", options.lpca.tolerance}, {"seed", options.lpca.seed}, {"half", options.half},
                           {"streamed", true}, {"sample_texels", sample.size()}, {"chunk_texels", options.chunkTexels},
                           {"iterations", fit.iterations}, {"rmse_per_iteration", fit.rmsePerIteration}};
  writer.commit(params);
  report.encodeSeconds = secondsSince(start2);
  report.sizeBytes = 0;
  for (const auto& [name, array] : fixed.arrays) report.sizeBytes += array.bytes.size();
  report.sizeBytes += (fixed.lights.size() + fixed.views.size()) * 3 * sizeof(float) + n * sizeof(int32_t) +
                      n * size_t(c) * (options.half ? 2 : 4);
  return report;
}

}  // namespace dome::btf
