// Correction throughput: decode a 3-megapixel JPEG, linearise, undistort,
// colour-correct and write linear EXR, on a pool of 2 workers (the CI
// machine's cores), against the paper's dome rate of 22801 images in 40
// minutes (9.5 images/s). The goal is at least 3x that, so correction never
// holds a capture back. The JPEGs are generated here.
#include "dome/acquire/correction.h"
#include "dome/datasets/random.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <sys/resource.h>
#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace dome;
using namespace dome::acquire;

namespace {

constexpr int kWidth = 2048, kHeight = 1536;  // 3.1 megapixels
constexpr int kImages = 8;
constexpr double kDomeImagesPerSecond = 22801.0 / (40 * 60);

Camera benchCamera() {
  Camera c;
  c.width = kWidth;
  c.height = kHeight;
  c.K << 2400, 0, (kWidth - 1) / 2.0, 0, 2400, (kHeight - 1) / 2.0, 0, 0, 1;
  c.distortion = {-0.12, 0.04, 0.0005, -0.0003, 0.0};
  return c;
}

struct Inputs {
  fs::path folder = fs::temp_directory_path() / ("dome-acquire-bench-" + std::to_string(getpid()));
  std::vector<fs::path> jpegs;
  Inputs() {
    fs::create_directories(folder);
    // Smooth shading plus per-pixel noise, like a lit object: JPEGs of a realistic size.
    for (int i = 0; i < kImages; ++i) {
      Image image(kWidth, kHeight);
      Rng rng(hashSeed(7, uint64_t(i)));
      for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
          float shade = 0.5f + 0.4f * std::sin(0.004f * float(x + 37 * i)) * std::cos(0.003f * float(y));
          for (int c = 0; c < 3; ++c)
            image.at(x, y)[c] = std::clamp(shade * (0.6f + 0.2f * float(c)) + 0.03f * (rng.uniformFloat() - 0.5f), 0.f, 1.f);
        }
      fs::path path = folder / ("img" + std::to_string(i) + ".jpg");
      writeImage(path, image, ImageTransfer::Srgb, 8);
      jpegs.push_back(path);
    }
  }
  ~Inputs() {
    std::error_code ignored;
    fs::remove_all(folder, ignored);
  }
};

Inputs& inputs() {
  static Inputs data;
  return data;
}

CameraCorrection benchCorrection() {
  CameraCorrection k;
  k.camera = benchCamera();
  k.linearisation = Linearisation::Srgb;
  k.colour.matrix << 1.3, -0.2, -0.1, -0.15, 1.25, -0.1, 0.05, -0.35, 1.3;
  k.colour.gains = {1.8, 1.0, 1.4};
  return k;
}

// The whole correction of kImages JPEGs on `threads` workers; EXR compression by name.
double processCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) + 1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

void BM_CorrectionPool(benchmark::State& state, const char* compression) {
  const int threads = int(state.range(0));
  Inputs& in = inputs();
  fs::path out = in.folder / "out";
  // One pool for the whole run, as in a capture: its workers keep their buffers.
  CorrectionPool pool({{0, benchCorrection()}}, threads, 4, compression);
  double cpuBefore = processCpuSeconds();
  for (auto _ : state) {
    for (int i = 0; i < kImages; ++i) pool.submit({0, i, in.jpegs[size_t(i)], out / ("c" + std::to_string(i) + ".exr"), 1.0 / 8000});
    pool.finish();
  }
  state.SetItemsProcessed(state.iterations() * kImages);
  // CPU seconds of all threads per image: on a shared machine the wall-clock
  // rate understates what two free cores give (2 / cpu_s_per_image).
  double cpuPerImage = (processCpuSeconds() - cpuBefore) / double(state.iterations() * kImages);
  state.counters["cpu_ms_per_image"] = 1e3 * cpuPerImage;
  state.counters["x_dome_2_free_cores"] = std::min(threads, 2) / cpuPerImage / kDomeImagesPerSecond;
  // Images per second divided by the dome's 9.5: the goal is >= 3.
  state.counters["x_dome"] = benchmark::Counter(kImages / kDomeImagesPerSecond, benchmark::Counter::kIsIterationInvariantRate);
}
// Uncompressed first: the correction's default, and the figure the goal is about.
BENCHMARK_CAPTURE(BM_CorrectionPool, none, "none")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CorrectionPool, zip, "zip")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CorrectionPool, piz, "piz")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CorrectionPool, rle, "rle")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CorrectionPool, b44, "b44")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The stages of one image, on one thread. Decoding: OpenImageIO to float
// RGB (readEncodedImage, the reference), and TurboJPEG to RGBX bytes (the
// correction's path), accurate and fast.
void BM_DecodeOiioFloat(benchmark::State& state) {
  Inputs& in = inputs();
  for (auto _ : state) benchmark::DoNotOptimize(readEncodedImage(in.jpegs[0]));
  state.SetItemsProcessed(state.iterations());
  state.counters["jpeg_MB"] = double(fs::file_size(in.jpegs[0])) / 1e6;
}
BENCHMARK(BM_DecodeOiioFloat)->Unit(benchmark::kMillisecond);

void BM_DecodeTurbo(benchmark::State& state, JpegDecodeMode mode) {
  std::ifstream file(inputs().jpegs[0], std::ios::binary);
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  JpegDecoder decoder;
  std::vector<unsigned char> rgbx;
  for (auto _ : state) {
    decoder.decodeRgbx(bytes.data(), bytes.size(), mode, rgbx, "bench");
    benchmark::DoNotOptimize(rgbx.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_DecodeTurbo, accurate, JpegDecodeMode::Accurate)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeTurbo, fast, JpegDecodeMode::Fast)->Unit(benchmark::kMillisecond);

// Decode, correct and write one image on one thread (the pool's per-image
// work), by EXR compression and by resampling kernel (Best: AVX-512 where the
// CPU has it).
void BM_CorrectFile(benchmark::State& state, const char* compression, ResampleKernel kernel) {
  CameraCorrection k = benchCorrection();
  CorrectionScratch scratch;
  scratch.kernel = kernel;
  for (auto _ : state) correctFile(inputs().jpegs[0], inputs().folder / "f.exr", k, 1.0 / 8000, compression, scratch);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_CorrectFile, none, "none", ResampleKernel::Best)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CorrectFile, none_avx2, "none", ResampleKernel::Avx2)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CorrectFile, none_scalar, "none", ResampleKernel::Scalar)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CorrectFile, zip, "zip", ResampleKernel::Best)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CorrectFile, zip1, "zip:1", ResampleKernel::Best)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CorrectFile, piz, "piz", ResampleKernel::Best)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CorrectFile, rle, "rle", ResampleKernel::Best)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CorrectFile, b44, "b44", ResampleKernel::Best)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CorrectFile, dwaa, "dwaa", ResampleKernel::Best)->Unit(benchmark::kMillisecond);

// OpenImageIO's EXR writer on a float image (the datasets library's writeExr), for comparison.
void BM_WriteExr(benchmark::State& state, const char* compression) {
  Image corrected = correctImage(readEncodedImage(inputs().jpegs[0]), benchCorrection(), 1.0 / 8000);
  ExrOptions options;
  options.compression = compression;
  for (auto _ : state) writeExr(inputs().folder / "w.exr", corrected, options);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_WriteExr, none, "none")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WriteExr, zip, "zip")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WriteExr, piz, "piz")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WriteExr, rle, "rle")->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  useSingleThreadedImageIo();  // the stage benchmarks then measure one thread's work
  benchmark::Initialize(&argc, argv);
  inputs();  // generate the JPEGs before any timing
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
