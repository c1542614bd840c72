#include "dome/btf/measurement.h"

#include <gtest/gtest.h>
#include <cmath>

#include "dome/datasets/dome_layout.h"
#include "dome/datasets/ground_truth_objects.h"
#include "dome/datasets/shapes.h"
#include "dome/eval/synthetic_capture.h"
#include "dome/datasets/error.h"
#include "support/temp_dir.h"

#include <omp.h>
#include <filesystem>
#include <limits>

using namespace dome;
using namespace dome::btf;

namespace {

// Texels on the top face z = top of a planar sample: a w x h grid of spacing `step` around the origin.
TexelSurface planarTexels(int w, int h, float step, float top) {
  TexelSurface s;
  s.width = w, s.height = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      s.px.push_back((x - (w - 1) / 2.f) * step), s.py.push_back((y - (h - 1) / 2.f) * step), s.pz.push_back(top);
      s.nx.push_back(0), s.ny.push_back(0), s.nz.push_back(1);
      s.tx.push_back(1), s.ty.push_back(0), s.tz.push_back(0);
      s.bx.push_back(0), s.by.push_back(1), s.bz.push_back(0);
      s.chart.push_back(0), s.triangle.push_back(0);
      s.kind.push_back(uint8_t(TexelKind::Interior));
    }
  return s;
}

}  // namespace

TEST(BtfMeasurement, LambertSampleMeasuresItsAlbedoTimesCosine) {
  const int rings = 4;
  eval::SynthSpec spec;
  spec.object.shape = "sample";
  spec.object.size = 0.08;
  spec.material = makeMesoMaterial("plain");
  spec.material.plainAlbedo = Eigen::Vector3d(0.6, 0.4, 0.2);
  spec.material.plainSpecular = 0;
  spec.rings = rings;
  spec.width = 64;
  spec.height = 48;
  spec.target = Eigen::Vector3d(0, 0, 0.004);
  test::TempDir dir;
  eval::writeSyntheticCapture(spec, dir.path());
  Capture capture = readCapture(dir.path());
  eval::GroundTruth truth = eval::readGroundTruth(dir.path());

  MeasurementOptions options;
  options.lights = options.views = bonnLayout(rings);
  TexelSurface texels = planarTexels(6, 5, 0.004f, 0.004f);
  MeasurementReport report;
  Btf btf = measureBtf(capture, truth.surface, texels, options, &report);
  EXPECT_EQ(report.coveredTexels, 30u);
  // Flat and unoccluded: nothing is missing (every common direction is above the horizon).
  EXPECT_EQ(report.missingEntries, 0u);
  for (size_t count : report.missingByReason) EXPECT_EQ(count, 0u);
  EXPECT_EQ(report.completeTexels, 30u);
  double worst = 0;
  for (size_t t = 0; t < btf.texelCount(); ++t)
    for (size_t v = 0; v < btf.viewCount(); ++v)
      for (size_t l = 0; l < btf.lightCount(); ++l) {
        ASSERT_FALSE(btf.isMissing(t, v, l));
        float cosL = btf.lights.directions[l].z();
        Eigen::Vector3f rgb = btf.rgb(t, v, l);
        for (int c = 0; c < 3; ++c) {
          double expected = spec.material.plainAlbedo[c] / M_PI * cosL;
          double e = std::abs(rgb[c] - expected) / expected;
          worst = std::max(worst, e);
        }
      }
  EXPECT_LT(worst, 0.01);
}

TEST(BtfMeasurement, EntriesBlockedByABumpAreExactlyTheMissingOnes) {
  // A dome so far away that every texel sees the rig's directions (no
  // parallax): each common direction then takes one camera and one light, and
  // an entry must be missing exactly when the bump blocks its view or light ray.
  const int rings = 5;
  const double R = 0.01;
  const Eigen::Vector3d bump(0, 0, 0.004);
  TriangleMesh hull = mergeMeshes({makePlanarSample(0.08, 0.004, 16), makeIcosphere(R, 6, bump)});
  DomeRigSpec rigSpec;
  rigSpec.directions = bonnDomeDirections(rings);
  rigSpec.radius = 2000;
  rigSpec.width = 16;
  rigSpec.height = 16;
  rigSpec.focalPx = 16 * 2000 / 0.1;
  rigSpec.target = Eigen::Vector3d(0, 0, 0.004);
  test::TempDir dir;
  Rig rig = buildDomeRig(rigSpec);
  rig.images.pattern = "images/c{camera:03}/l{light:03}.exr";
  Capture capture{dir.path(), rig};
  // One (camera, light) image is left out: its entry goes missing as NoImage.
  const size_t noImageView = 2, noImageLight = 3;
  for (const Camera& c : rig.cameras)
    for (const Light& l : rig.lights)
      if (!(c.id == rig.cameras[noImageView].id && l.id == rig.lights[noImageLight].id))
        writeExr(capture.imagePath(c.id, l.id), Image(16, 16, 1.f));
  writeRig(dir.path(), rig);
  capture = readCapture(dir.path(), {false});

  MeasurementOptions options;
  options.lights = options.views = bonnLayout(rings);
  TexelSurface texels = planarTexels(12, 12, 0.003f, 0.004f);
  // Texels under the bump are not on the visible surface: leave them out.
  for (size_t t = 0; t < texels.size(); ++t)
    if ((texels.position(t).cast<double>() - bump).norm() < R + 1e-3) texels.kind[t] = uint8_t(TexelKind::Empty);
  MeasurementReport report;
  Btf btf = measureBtf(capture, hull, texels, options, &report);

  auto blocked = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& d, double* margin) {
    // Analytic ray-sphere test: the ray p + s d (s > 0) passes within R of the centre.
    double s = (bump - p).dot(d);
    double dist = (p + s * d - bump).norm();
    *margin = std::abs(dist - R);
    return s > 0 && dist < R;
  };
  size_t missing = 0, checked = 0, occluded = 0, shadowed = 0, noImage = 0;
  auto reason = [&](size_t t, size_t v, size_t l) { return MissingReason(btf.missing[btf.entryIndex(t, v, l)]); };
  for (size_t t = 0; t < btf.texelCount(); ++t) {
    if (texels.kindOf(t) == TexelKind::Empty) {
      ASSERT_EQ(reason(t, 0, 0), MissingReason::Uncovered);  // outside every chart
      continue;
    }
    Eigen::Vector3d p = texels.position(t).cast<double>();
    for (size_t v = 0; v < btf.viewCount(); ++v)
      for (size_t l = 0; l < btf.lightCount(); ++l) {
        double mv, ml;
        bool hidden = blocked(p, btf.views.directions[v].cast<double>(), &mv) ||
                      blocked(p, btf.lights.directions[l].cast<double>(), &ml);
        blocked(p, btf.views.directions[v].cast<double>(), &mv);  // both margins, whatever || short-circuited
        blocked(p, btf.lights.directions[l].cast<double>(), &ml);
        // Skip rays that graze the sphere: visibility rays start rayOffset
        // (0.1 mm) off the surface, which moves them sideways by up to that.
        if (std::min(mv, ml) < 2 * options.rayOffset) continue;
        const bool viewBlocked = blocked(p, btf.views.directions[v].cast<double>(), &mv);
        const bool noImageHere = v == noImageView && l == noImageLight;
        EXPECT_EQ(btf.isMissing(t, v, l), hidden || noImageHere)
            << "texel " << t << " view " << v << " light " << l << " mv " << mv << " ml " << ml;
        // Why: the view ray blocked, else the light ray, else the image left out.
        const MissingReason want = viewBlocked ? MissingReason::Occluded
                                   : hidden    ? MissingReason::Shadowed
                                   : noImageHere ? MissingReason::NoImage : MissingReason::Present;
        EXPECT_EQ(int(reason(t, v, l)), int(want)) << "texel " << t << " view " << v << " light " << l;
        missing += hidden;
        occluded += want == MissingReason::Occluded, shadowed += want == MissingReason::Shadowed;
        noImage += want == MissingReason::NoImage;
        ++checked;
      }
  }
  EXPECT_GT(missing, 1000u);
  EXPECT_GT(checked, 100000u);
  EXPECT_GT(occluded, 100u);
  EXPECT_GT(shadowed, 100u);
  EXPECT_GT(noImage, 10u);
  // The report counts the covered texels' missing entries by reason.
  size_t sum = 0;
  for (size_t r = 1; r < report.missingByReason.size(); ++r) sum += report.missingByReason[r];
  EXPECT_EQ(sum, report.missingEntries);
  EXPECT_EQ(report.missingByReason[size_t(MissingReason::Unspecified)], 0u);
  EXPECT_GE(report.missingByReason[size_t(MissingReason::Occluded)], occluded);
}

namespace {

// A 4-ring synthetic capture of a bumpy sample (textured, so values differ
// from texel to texel and from light to light) and its texels.
struct SampleCapture {
  test::TempDir dir;
  Capture capture;
  eval::GroundTruth truth;
  TexelSurface texels;
  MeasurementOptions options;
  SampleCapture() {
    eval::SynthSpec spec;
    spec.object.shape = "sample";
    spec.object.size = 0.08;
    spec.material = makeMesoMaterial("leather");
    spec.rings = 4;
    spec.width = 48;
    spec.height = 36;
    spec.target = Eigen::Vector3d(0, 0, 0.004);
    eval::writeSyntheticCapture(spec, dir.path());
    capture = readCapture(dir.path());
    truth = eval::readGroundTruth(dir.path());
    options.lights = options.views = bonnLayout(4);
    texels = planarTexels(9, 7, 0.005f, 0.004f);
    texels.kind[10] = uint8_t(TexelKind::Empty);  // an empty texel between covered ones
  }
};

}  // namespace

TEST(BtfMeasurement, PassesAndLightGroupsGiveTheSameBtfBitForBit) {
  SampleCapture s;
  const Btf whole = measureBtf(s.capture, s.truth.surface, s.texels, s.options);
  // A budget that holds a few texels per pass and a few images at a time.
  MeasurementPlan unlimited = planMeasurement(s.capture.rig, coveredTexelCount(s.texels), s.options);
  EXPECT_EQ(unlimited.passes, 1u);
  EXPECT_EQ(unlimited.lightsPerGroup, s.capture.rig.lights.size());
  MeasurementOptions tight = s.options;
  const size_t image = 48 * 36 * 3 * sizeof(float);
  // (an eighth each for the output chunk and the images of a group, the
  // decoding buffers, and what is left for the texels of a pass)
  tight.memoryBytes = size_t(omp_get_max_threads()) * image * 4 / 3 + 28 * unlimited.bytesPerTexel;
  MeasurementPlan plan = planMeasurement(s.capture.rig, coveredTexelCount(s.texels), tight);
  ASSERT_GT(plan.passes, 2u);
  ASSERT_LT(plan.lightsPerGroup, s.capture.rig.lights.size());
  EXPECT_LE(plan.peakBytes, tight.memoryBytes);
  MeasurementReport report;
  const Btf parts = measureBtf(s.capture, s.truth.surface, s.texels, tight, &report);
  EXPECT_EQ(report.passes, plan.passes);
  EXPECT_EQ(parts.values, whole.values);
  EXPECT_EQ(parts.missing, whole.missing);
}

TEST(BtfMeasurement, TooSmallABudgetIsRefusedBeforeAnyWork) {
  SampleCapture s;
  MeasurementOptions tiny = s.options;
  tiny.memoryBytes = 1000;
  try {
    planMeasurement(s.capture.rig, 5000, tiny);
    FAIL() << "a 1000-byte budget was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--memory"), std::string::npos) << e.what();
  }
}

TEST(BtfMeasurement, AnUnreadableImageIsAnInputErrorAndLeavesNoOutput) {
  SampleCapture s;
  // A zero-byte image in the middle of the capture.
  const Camera& camera = s.capture.rig.cameras[5];
  std::filesystem::resize_file(s.capture.imagePath(camera.id, s.capture.rig.lights[7].id), 0);
  const std::filesystem::path out = s.dir / "out.btf";
  EXPECT_THROW(measureBtfToFile(s.capture, s.truth.surface, s.texels, s.options, out), InputError);
  EXPECT_FALSE(std::filesystem::exists(out));
  for (const auto& entry : std::filesystem::directory_iterator(s.dir.path()))
    EXPECT_EQ(entry.path().filename().string().find(".out.partial"), std::string::npos) << entry.path();
}

TEST(BtfMeasurement, ANonFiniteHullVertexIsAnInputError) {
  SampleCapture s;
  TriangleMesh hull = s.truth.surface;
  hull.positions[3].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(measureBtf(s.capture, hull, s.texels, s.options), InputError);
}
