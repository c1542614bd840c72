// LPCA compression of a BTF file larger than memory: fit the model on a
// sample of texels, then assign and project every texel chunk by chunk,
// streaming the per-texel arrays (cluster ids, coefficients) into the output
// file as they are computed. Memory: the sample (S x D floats), one chunk
// and the model, whatever the atlas size.
//
// Sample: S texels evenly strided over the atlas (t_i = floor(i N / S)), read
// in one pass of chunks. The model is fitLpca's on the sample; every texel
// (the sampled ones included) is then encoded by encodeWithModel, i.e. the
// cluster of least reconstruction error and its projection. With S >= N the
// result is that of fitting on all texels and re-encoding them.
#pragma once
#include "dome/btf/btf_file.h"
#include "dome/btf/lpca.h"

#include <filesystem>

namespace dome::btf {

struct StreamingLpcaOptions {
  LpcaOptions lpca;
  size_t sampleTexels = 16384;  // fit on at most this many texels
  size_t chunkTexels = 1024;    // texels read, encoded and written at a time
  bool half = false;            // store factors as half floats
};

struct StreamingLpcaReport {
  size_t texels = 0, sampled = 0, chunks = 0;
  double rmse = 0;         // over every entry of every texel, against the input
  double fitRmse = 0;      // LPCA's own RMSE on the sample
  int iterations = 0;
  size_t sizeBytes = 0;
  double fitSeconds = 0, encodeSeconds = 0;
};

// The sampled texel indices (sorted) for N texels and at most S samples.
std::vector<size_t> strideSample(size_t texels, size_t samples);

// Reads a raw BTF file (complete), writes an "lpca" compressed BTF file.
StreamingLpcaReport compressLpcaStreaming(const std::filesystem::path& input, const std::filesystem::path& output,
                                          const StreamingLpcaOptions& options);

}  // namespace dome::btf
