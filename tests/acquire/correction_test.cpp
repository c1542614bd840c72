#include "dome/acquire/correction.h"
#include "dome/acquire/colour_fit.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"

#include "support/input_error.h"
#include "support/temp_dir.h"
#include "undistort_avx512.h"  // acquire/src: the AVX-512 kernel's counters

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/LU>
#include <cmath>
#include <map>

namespace fs = std::filesystem;
using namespace dome;
using namespace dome::acquire;

namespace {

Camera distortedCamera() {
  Camera c;
  c.id = 4;
  c.width = 200;
  c.height = 150;
  c.K << 180, 0.5, 99.5, 0, 176, 74.5, 0, 0, 1;
  c.distortion = {-0.2, 0.05, 0.001, -0.0015, 0.01};
  return c;
}

// A smooth scene as a function of undistorted normalised coordinates.
Eigen::Vector3d scene(double nx, double ny) {
  return {0.5 + 0.3 * std::sin(3 * nx) * std::cos(2 * ny), 0.4 + 0.1 * nx + 0.05 * ny, 0.3 + 0.2 * nx * ny};
}

// What the lens shows: pixel q sees the scene at undistort(K^-1 q), using the
// datasets library's camera model (independent of the correction code).
Image renderDistorted(const Camera& c) {
  Image image(c.width, c.height);
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      Eigen::Vector3d cam = cameraFromPixel(c, Eigen::Vector2d(x, y), 1.0);
      Eigen::Vector3d v = scene(cam.x(), cam.y());
      for (int ch = 0; ch < 3; ++ch) image.at(x, y)[ch] = float(v[ch]);
    }
  return image;
}

// The ideal pinhole image, and whether its pixel's source lies inside the distorted image.
Eigen::Vector3d idealAt(const Camera& c, int x, int y, bool* inside) {
  Eigen::Vector3d n = c.K.inverse() * Eigen::Vector3d(x, y, 1);
  Eigen::Vector2d src = pixelFromCamera(c, Eigen::Vector3d(n.x(), n.y(), 1));
  *inside = src.x() >= 1 && src.x() <= c.width - 2 && src.y() >= 1 && src.y() <= c.height - 2;
  return scene(n.x(), n.y());
}

Eigen::Matrix3d knownMatrix() {
  Eigen::Matrix3d m;
  m << 1.3, -0.2, -0.1, -0.15, 1.25, -0.1, 0.05, -0.35, 1.3;  // rows sum to 1
  return m;
}

}  // namespace

TEST(Correction, UndistortionRecoversThePinholeImage) {
  Camera c = distortedCamera();
  Image distorted = renderDistorted(c);
  Image undistorted = undistortImage(distorted, c);
  double worst = 0;
  int checked = 0;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      bool inside = false;
      Eigen::Vector3d ideal = idealAt(c, x, y, &inside);
      if (!inside) continue;
      ++checked;
      for (int ch = 0; ch < 3; ++ch) worst = std::max(worst, std::abs(double(undistorted.at(x, y)[ch]) - ideal[ch]));
    }
  EXPECT_GT(checked, c.width * c.height / 2);
  EXPECT_LT(worst, 1e-3);
  // The distortion is strong enough that doing nothing would be far off.
  double untouched = 0;
  for (int ch = 0; ch < 3; ++ch) {
    bool inside;
    untouched = std::max(untouched, std::abs(double(distorted.at(10, 10)[ch]) - idealAt(c, 10, 10, &inside)[ch]));
  }
  EXPECT_GT(untouched, 1e-2);
}

TEST(Correction, ColourMatrixAndGainsAreRecoveredFromANoisyTarget) {
  Eigen::Matrix3d matrix = knownMatrix();
  Eigen::Vector3d gains(1.8, 1.0, 1.4);
  Eigen::Matrix3d A = matrix * gains.asDiagonal();
  // A 6x4 chart of 12x12-pixel patches; the camera sees A^-1 reference plus noise.
  Image chart(6 * 14, 4 * 14, 0.f);
  Rng rng(7);
  std::vector<std::array<int, 4>> boxes;
  std::vector<Eigen::Vector3d> references;
  for (int i = 0; i < 24; ++i) {
    Eigen::Vector3d truth(0.05 + 0.6 * rng.uniformDouble(), 0.05 + 0.6 * rng.uniformDouble(), 0.05 + 0.6 * rng.uniformDouble());
    references.push_back(A * truth);
    int x0 = (i % 6) * 14 + 1, y0 = (i / 6) * 14 + 1;
    boxes.push_back({x0, y0, x0 + 11, y0 + 11});
    // Zero-mean noise per patch (antithetic pairs), so the patch means are exact up to float rounding.
    for (int y = y0; y <= y0 + 11; ++y)
      for (int x = x0; x <= x0 + 11; x += 2)
        for (int ch = 0; ch < 3; ++ch) {
          float noise = 0.02f * (rng.uniformFloat() - 0.5f);
          chart.at(x, y)[ch] = float(truth[ch]) + noise;
          chart.at(x + 1, y)[ch] = float(truth[ch]) - noise;
        }
  }
  ColourFit fit = fitColourCorrection(measurePatches(chart, boxes), references);
  EXPECT_TRUE(fit.fullMatrix);
  EXPECT_EQ(fit.patches, 24);
  EXPECT_LT((fit.correction.matrix - matrix).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((fit.correction.gains - gains).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT(fit.rms, 1e-4);
  EXPECT_THROW(measurePatches(chart, {{0, 0, 200, 5}}), InputError);
}

TEST(Correction, WhiteTargetGivesGains) {
  std::vector<Eigen::Vector3d> measured = {{0.4, 0.5, 0.25}, {0.2, 0.25, 0.125}};
  std::vector<Eigen::Vector3d> reference = {{0.9, 0.9, 0.9}, {0.45, 0.45, 0.45}};
  ColourFit fit = fitColourCorrection(measured, reference);
  EXPECT_FALSE(fit.fullMatrix);
  EXPECT_NEAR(fit.correction.gains[0], 2.25, 1e-12);
  EXPECT_NEAR(fit.correction.gains[1], 1.8, 1e-12);
  EXPECT_NEAR(fit.correction.gains[2], 3.6, 1e-12);
  EXPECT_TRUE(fit.correction.matrix.isIdentity());
}

TEST(Correction, CalibrationAndTargetFilesRoundTrip) {
  test::TempDir dir;
  ColourFit fit;
  fit.correction.matrix = knownMatrix();
  fit.correction.gains = {1.5, 1.0, 2.0};
  writeColourCalibration(dir / "colour.json", {{3, fit}});
  auto read = readColourCalibration(dir / "colour.json");
  ASSERT_EQ(read.count(3), 1u);
  EXPECT_EQ(read[3].matrix, knownMatrix());
  EXPECT_EQ(read[3].gains, fit.correction.gains);
  writeFileAtomically(dir / "target.json", R"({"format": "dome-colour-target", "version": 1,
    "patches": [{"name": "white", "reference": [0.9, 0.9, 0.9], "box": [1, 2, 3, 4]},
                {"name": "red", "reference": [0.5, 0.1, 0.1], "box": [5, 2, 7, 4]}],
    "boxes": {"2": [[0, 0, 1, 1], [2, 2, 3, 3]]}})");
  ColourTarget target = readColourTarget(dir / "target.json");
  ASSERT_EQ(target.patches.size(), 2u);
  EXPECT_EQ(target.patches[1].name, "red");
  EXPECT_EQ(target.boxesFor(0)[1], (std::array<int, 4>{5, 2, 7, 4}));
  EXPECT_EQ(target.boxesFor(2)[1], (std::array<int, 4>{2, 2, 3, 3}));
  writeFileAtomically(dir / "bad.json", R"({"patches": [{"reference": [1, 1, 1], "box": [3, 0, 1, 1]}]})");
  EXPECT_THROW(readColourTarget(dir / "bad.json"), InputError);
  // A misspelt key is refused with its place, not ignored (the patch would
  // have lost its box, or its name).
  EXPECT_NE(test::inputErrorOf([&] {
              writeFileAtomically(dir / "typo.json", R"({"patches": [{"name": "w", "reference": [1, 1, 1], "bxo": [0, 0, 1, 1]}]})");
              readColourTarget(dir / "typo.json");
            }).find("typo.json: patches[0]: unknown key \"bxo\" (did you mean \"box\"?)"),
            std::string::npos);
  EXPECT_NE(test::inputErrorOf([&] {
              writeFileAtomically(dir / "typo.json", R"({"patchs": []})");
              readColourTarget(dir / "typo.json");
            }).find("typo.json: unknown key \"patchs\""),
            std::string::npos);
}

TEST(Correction, ExposureComesFromTheSettings) {
  EXPECT_DOUBLE_EQ(exposureFromSettings({{"shutterspeed", "1/125"}, {"iso", "200"}, {"aperture", "f/8"}}),
                   (1.0 / 125) * 2 / 64);
  EXPECT_DOUBLE_EQ(exposureFromSettings({{"shutterspeed", "0.5"}, {"aperture", "4"}}), 0.5 / 16);
  EXPECT_DOUBLE_EQ(exposureFromSettings({}), 1.0);
  EXPECT_DOUBLE_EQ(exposureFromSettings({{"shutterspeed", "bulb"}, {"iso", "Auto"}}), 1.0);
}

TEST(Correction, ResponseCurveFileIsInterpolated) {
  test::TempDir dir;
  writeFileAtomically(dir / "curve.json", R"({"format": "dome-response-curve", "version": 1, "curve": [0, 0.25, 1]})");
  ResponseCurve curve = readResponseCurve(dir / "curve.json");
  EXPECT_FLOAT_EQ(curve.linear(0, 0.25f), 0.125f);
  EXPECT_FLOAT_EQ(curve.linear(2, 0.75f), 0.625f);
  EXPECT_FLOAT_EQ(curve.linear(1, 2.0f), 1.0f);
  writeFileAtomically(dir / "bad.json", R"({"curve": [0, 0.5, 0.25]})");
  EXPECT_THROW(readResponseCurve(dir / "bad.json"), InputError);
  // Misspelt keys, two tables at once, another file's format: refused, named.
  auto refusal = [&](const std::string& text) {
    return test::inputErrorOf([&] {
      writeFileAtomically(dir / "odd.json", text);
      readResponseCurve(dir / "odd.json");
    });
  };
  EXPECT_NE(refusal(R"({"curve": [0, 1], "vresion": 1})").find("odd.json: unknown key \"vresion\" (did you mean \"version\"?)"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"curve": [0, 1], "curves": [[0, 1], [0, 1], [0, 1]]})").find("odd.json: keys 'curve' and 'curves'"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"format": "dome-colour-target", "curve": [0, 1]})").find("odd.json: key 'format'"),
            std::string::npos);
  ResponseCurve srgb = srgbResponseCurve();
  for (float e : {0.0f, 0.02f, 0.3f, 0.77f, 1.0f}) EXPECT_NEAR(srgb.linear(0, e), linearFromSrgb(e), 1e-6);
}

TEST(Correction, WholePipelineInvertsAKnownCamera) {
  // Truth: radiance of the ideal pinhole image. The camera: distortion, then
  // its colour response (A^-1), exposure E, a dark offset, and the sRGB curve.
  Camera c = distortedCamera();
  Eigen::Matrix3d A = knownMatrix() * Eigen::Vector3d(1.6, 1.0, 1.3).asDiagonal();
  const double exposure = (1.0 / 60) * 4 / 16;  // 1/60 s, ISO 400, f/4
  Image truthDistorted = renderDistorted(c);
  auto dark = std::make_shared<Image>(c.width, c.height);
  Image encoded(c.width, c.height);
  Eigen::Matrix3d response = A.inverse() * exposure;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      Eigen::Vector3d radiance = Eigen::Vector3f(truthDistorted.at(x, y)).cast<double>() * 0.01;
      Eigen::Vector3d raw = response * radiance;
      for (int ch = 0; ch < 3; ++ch) {
        float offset = 0.01f + 0.002f * float((x + y + ch) % 5);
        dark->at(x, y)[ch] = offset;
        encoded.at(x, y)[ch] = srgbFromLinear(float(raw[ch]) + offset);
      }
    }
  CameraCorrection k;
  k.camera = c;
  k.linearisation = Linearisation::Srgb;
  k.dark = dark;
  k.colour.matrix = knownMatrix();
  k.colour.gains = {1.6, 1.0, 1.3};
  Image corrected = correctImage(encoded, k, exposure);
  double worst = 0;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      bool inside = false;
      Eigen::Vector3d ideal = idealAt(c, x, y, &inside) * 0.01;
      if (!inside) continue;
      for (int ch = 0; ch < 3; ++ch) worst = std::max(worst, std::abs(corrected.at(x, y)[ch] / 0.01 - ideal[ch] / 0.01));
    }
  EXPECT_LT(worst, 1e-3);  // relative to the radiance scale
  Image wrongSize(10, 10);
  EXPECT_THROW(correctImage(wrongSize, k), InputError);
}

TEST(Correction, PoolWritesTheSameImagesAsASingleCorrection) {
  test::TempDir dir;
  Camera c = distortedCamera();  // 200 pixels wide: the vector path leaves an 8-pixel tail to the scalar one
  Image scene = renderDistorted(c);
  CameraCorrection k;
  k.camera = c;
  k.colour.matrix = knownMatrix();
  k.colour.gains = {1.2, 1.0, 0.8};
  auto dark = std::make_shared<Image>(c.width, c.height);
  for (size_t i = 0; i < dark->pixels.size(); ++i) dark->pixels[i] = 0.001f * float(i % 7);
  k.dark = dark;
  CameraCorrection noDark = k;
  noDark.dark = nullptr;
  noDark.camera.id = 5;
  std::vector<CorrectionJob> jobs;
  for (int i = 0; i < 6; ++i) {
    Image encoded = scene;
    for (float& v : encoded.pixels) v = std::min(1.f, v * (0.5f + 0.1f * float(i)));
    // 16-bit TIFFs take the float path, 8-bit PNGs OpenImageIO's decode and
    // JPEGs TurboJPEG's, both into the vector path; odd jobs have no dark frame.
    const char* type = i % 3 == 0 ? ".tif" : i % 3 == 1 ? ".png" : ".jpg";
    fs::path input = dir / ("in" + std::to_string(i) + type);
    writeImage(input, encoded, ImageTransfer::Srgb, i % 3 == 0 ? 16 : 8);
    int camera = i % 2 ? noDark.camera.id : c.id;
    jobs.push_back({camera, i, input, dir / ("out/c00" + std::to_string(camera) + "/l00" + std::to_string(i) + ".exr"), 0.5});
  }
  // Uncompressed EXR is written by the correction itself, compressed EXR by OpenImageIO.
  for (const char* compression : {"none", "piz"}) {
    std::vector<CorrectionJob> run = jobs;
    for (CorrectionJob& job : run) job.output = dir / compression / job.output.filename();
    {
      CorrectionPool pool({{c.id, k}, {noDark.camera.id, noDark}}, 2, 2, compression);
      for (const CorrectionJob& job : run) pool.submit(job);
      pool.finish();
      EXPECT_EQ(pool.done(), run.size());
    }
    for (const CorrectionJob& job : run) {
      Image expected = correctImage(readEncodedImage(job.input), job.camera == c.id ? k : noDark, job.exposure);
      Image written = readImage(job.output);
      ASSERT_EQ(written.width, c.width);
      ASSERT_EQ(written.height, c.height);
      double worst = 0;
      for (size_t i = 0; i < expected.pixels.size(); ++i)
        worst = std::max(worst, double(std::abs(written.pixels[i] - expected.pixels[i]) / std::max(1e-3f, std::abs(expected.pixels[i]))));
      EXPECT_LT(worst, 1e-3) << job.input << " " << compression;  // half-float EXR
    }
  }
  CorrectionPool failing({{c.id, k}}, 1);
  failing.submit({c.id, 0, dir / "nosuch.jpg", dir / "x.exr", 1.0});
  EXPECT_THROW(failing.finish(), InputError);
  EXPECT_THROW(failing.submit({99, 0, jobs[0].input, dir / "y.exr", 1.0}), InputError);
}

TEST(Correction, DamagedOrMissizedJpegIsAnInputError) {
  test::TempDir dir;
  Camera c = distortedCamera();
  CameraCorrection k;
  k.camera = c;
  writeImage(dir / "good.jpg", renderDistorted(c), ImageTransfer::Srgb, 8);
  std::string bytes = readFile(dir / "good.jpg");
  writeFileAtomically(dir / "cut.jpg", bytes.substr(0, bytes.size() / 2));
  CorrectionScratch scratch;
  EXPECT_THROW(correctFile(dir / "cut.jpg", dir / "cut.exr", k, 1.0, "none", scratch), InputError);
  EXPECT_FALSE(fs::exists(dir / "cut.exr"));
  Image small(20, 10, 0.5f);
  writeImage(dir / "small.jpg", small, ImageTransfer::Srgb, 8);
  EXPECT_THROW(correctFile(dir / "small.jpg", dir / "small.exr", k, 1.0, "none", scratch), InputError);
  // The scratch (and its decoder) still works after the errors.
  correctFile(dir / "good.jpg", dir / "good.exr", k, 1.0, "none", scratch);
  EXPECT_EQ(readImage(dir / "good.exr").width, c.width);
}

TEST(Correction, EveryResamplerAgreesWithTheReference) {
  // The AVX-512 kernel (windows of linear rows, gathers where the lens
  // stretches a group over more than 31 columns or two rows), the AVX2 one
  // and the scalar one, on 8-bit JPEG and PNG input, against correctImage.
  test::TempDir dir;
  Camera gentle = distortedCamera();
  Camera strong = gentle;  // strong pincushion: 16 output pixels span up to ~45 source columns at the corners
  strong.id = 6;
  strong.K << 90, 0, 99.5, 0, 90, 74.5, 0, 0, 1;
  strong.distortion = {1.2, 0.6, 0.002, -0.001, 0.0};
  std::map<dome::acquire::ResampleKernel, const char*> kernels = {
      {ResampleKernel::Best, "best"}, {ResampleKernel::Avx2, "avx2"}, {ResampleKernel::Scalar, "scalar"}};
  size_t windows = 0, gathers = 0;
  for (const Camera& c : {gentle, strong}) {
    for (bool withDark : {false, true}) {
      CameraCorrection k;
      k.camera = c;
      k.colour.matrix = knownMatrix();
      k.colour.gains = {1.1, 1.0, 0.9};
      if (withDark) {
        auto dark = std::make_shared<Image>(c.width, c.height);
        for (size_t i = 0; i < dark->pixels.size(); ++i) dark->pixels[i] = 0.002f * float(i % 5);
        k.dark = dark;
      }
      for (const char* type : {".jpg", ".png"}) {
        fs::path input = dir / (std::to_string(c.id) + type);
        writeImage(input, renderDistorted(c), ImageTransfer::Srgb, 8);
        Image expected = correctImage(readEncodedImage(input), k, 0.25);
        for (auto [kernel, name] : kernels) {
          CorrectionScratch scratch;
          scratch.kernel = kernel;
          fs::path output = dir / (std::string(name) + ".exr");
          correctFile(input, output, k, 0.25, "none", scratch);
          if (scratch.linear) windows += scratch.linear->windowGroups, gathers += scratch.linear->gatherGroups;
          Image written = readImage(output);
          double worst = 0;
          for (size_t i = 0; i < expected.pixels.size(); ++i)
            worst = std::max(worst, double(std::abs(written.pixels[i] - expected.pixels[i]) /
                                           std::max(1e-3f, std::abs(expected.pixels[i]))));
          EXPECT_LT(worst, 1e-3) << name << " camera " << c.id << " " << type << (withDark ? " dark" : "");
        }
      }
    }
  }
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512vl")) {
    EXPECT_GT(windows, 0u);
    EXPECT_GT(gathers, 0u);  // the strong lens took the fallback
  }
}
