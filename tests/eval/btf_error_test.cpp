// Per-stage BTF error: the ground-truth BTF against closed form (a Lambert
// sphere), the texel surface of a written uv mesh against the fit's own, the
// error measures against hand-computed values and a brute-force loop, and the
// entry selections against the missing mask.
#include "dome/btf/btf_file.h"
#include "dome/btf/parameterisation.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/random.h"
#include "dome/datasets/shapes.h"
#include "dome/eval/btf_error.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sys/wait.h>

namespace dome::eval {
namespace {

constexpr double kGtRadius = 0.03, kHullRadius = 0.0315;
const Eigen::Vector3d kAlbedo(0.6, 0.3, 0.15);

TriangleMesh groundTruthSphere() {
  TriangleMesh m = makeIcosphere(kGtRadius, 4);
  m.normals.clear();
  for (const auto& p : m.positions) m.normals.push_back(p.normalized());  // the sphere's exact normals at the vertices
  return m;
}

MesoMaterial lambert() {
  MesoMaterial m = makeMesoMaterial("plain");
  m.plainAlbedo = kAlbedo;
  m.plainSpecular = 0;  // no coat reflectance: albedo / pi * cos(theta_l)
  return m;
}


const btf::AtlasParameterisation& hullAtlas() {
  static btf::AtlasParameterisation atlas = [] {
    btf::ParameterisationOptions o;
    o.packing.atlasResolution = 40;
    o.packing.gutter = 2;
    TriangleMesh hull = makeIcosphere(kHullRadius, 2);
    hull.normals = computeVertexNormals(hull);
    return btf::parameterise(hull, o);
  }();
  return atlas;
}

std::vector<uint8_t> usedTexels(const btf::TexelSurface& s) {
  std::vector<uint8_t> used(s.size());
  for (size_t k = 0; k < s.size(); ++k)
    used[k] = s.kindOf(k) == btf::TexelKind::Interior || s.kindOf(k) == btf::TexelKind::Edge;
  return used;
}

TEST(BtfError, LambertSphereTruthIsAlbedoOverPiTimesCosine) {
  const btf::TexelSurface& texels = hullAtlas().texels;
  btf::DirectionLayout layout = btf::bonnLayout(4);
  GroundTruthBtf truth(groundTruthSphere(), lambert(), {});
  btf::Btf t = truth.atlas(texels, layout, layout);
  ASSERT_EQ(t.width, texels.width);
  size_t checked = 0;
  for (size_t k = 0; k < texels.size(); ++k) {
    if (texels.kindOf(k) == btf::TexelKind::Empty) {
      EXPECT_TRUE(t.isMissing(k, 0, 0));
      continue;
    }
    // Closed form: the closest point of a sphere lies on the ray from its centre.
    Eigen::Vector3f n = texels.position(k).normalized();
    for (size_t v = 0; v < layout.size(); ++v)
      for (size_t l = 0; l < layout.size(); ++l) {
        auto world = [&](const Eigen::Vector3f& w) {
          return Eigen::Vector3f(texels.tangent(k) * w.x() + texels.bitangent(k) * w.y() + texels.normal(k) * w.z());
        };
        float cl = world(layout.directions[l]).dot(n), cv = world(layout.directions[v]).dot(n);
        if (std::abs(cl) < 0.05f || std::abs(cv) < 0.05f) continue;  // facets and smooth normals disagree at grazing
        Eigen::Vector3f got = t.rgb(k, v, l);
        EXPECT_FALSE(t.isMissing(k, v, l));
        for (int c = 0; c < 3; ++c) {
          double expected = cl > 0 && cv > 0 ? kAlbedo[c] / M_PI * cl : 0.0;
          // Half floats (1e-3 relative) and the mesh's interpolated normals (within ~0.3 degrees).
          ASSERT_NEAR(got[c], expected, 1e-3 * expected + 0.006 * kAlbedo[c] / M_PI) << k << " " << v << " " << l;
        }
        ++checked;
      }
  }
  EXPECT_GT(checked, 100000u);
}

TEST(BtfError, TexelSurfaceOfTheWrittenUvMeshIsTheFitsOwn) {
  test::TempDir dir;
  const btf::AtlasParameterisation& atlas = hullAtlas();
  btf::writeUvMesh(dir / "hull_uv.ply", atlas);
  TriangleMesh uvMesh = readMesh(dir / "hull_uv.ply");
  std::vector<int> charts = chartsFromUvMesh(uvMesh);
  EXPECT_EQ(*std::max_element(charts.begin(), charts.end()) + 1, atlas.report.charts);
  btf::TexelSurface s = texelSurfaceFromUvMesh(uvMesh, atlas.texels.width, atlas.texels.height, 2);
  ASSERT_EQ(s.size(), atlas.texels.size());
  for (size_t k = 0; k < s.size(); ++k) {
    ASSERT_EQ(s.kind[k], atlas.texels.kind[k]) << k;
    if (s.kindOf(k) == btf::TexelKind::Empty) continue;
    EXPECT_LT((s.position(k) - atlas.texels.position(k)).norm(), 1e-6f);
    EXPECT_LT((s.tangent(k) - atlas.texels.tangent(k)).norm(), 1e-4f);
    EXPECT_LT((s.normal(k) - atlas.texels.normal(k)).norm(), 1e-4f);
  }
}

TEST(BtfError, ErrorMeasuresByHand) {
  EntryErrorSum sum;
  sum.add(1, 1);
  sum.add(2, 4);
  sum.add(0, 0);
  EntryError e = sum.result();
  EXPECT_EQ(e.entries, 1u);
  EXPECT_DOUBLE_EQ(e.rmse, std::sqrt(4.0 / 3));
  EXPECT_DOUBLE_EQ(e.relative, 2 / std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(e.psnr, 20 * std::log10(2 / std::sqrt(4.0 / 3)));
  EXPECT_DOUBLE_EQ(e.meanReference, 1.0);
  EXPECT_DOUBLE_EQ(e.meanTest, 5.0 / 3);
  EntryErrorSum same;
  same.add(0.5f, 0.5f);
  EXPECT_EQ(same.result().rmse, 0);
  EXPECT_TRUE(std::isinf(same.result().psnr));
}

// A random BTF and a random missing mask over it.
btf::Btf randomBtf(int w, int h, const btf::DirectionLayout& layout, uint64_t seed, float missingFraction) {
  btf::Btf b = btf::makeBtf(w, h, layout, layout);
  Rng rng(seed);
  for (size_t t = 0; t < b.texelCount(); ++t)
    for (size_t v = 0; v < layout.size(); ++v)
      for (size_t l = 0; l < layout.size(); ++l)
        b.setRgb(t, v, l, Eigen::Vector3f(rng.uniformFloat(), rng.uniformFloat(), rng.uniformFloat()) * 0.3f);
  if (missingFraction > 0) {
    b.missing.assign(b.texelCount() * b.entriesPerTexel(), 0);
    for (auto& m : b.missing) m = rng.uniformFloat() < missingFraction;
  }
  return b;
}

TEST(BtfError, SelectionsAreExactlyTheMask) {
  btf::DirectionLayout layout = btf::bonnLayout(2);
  btf::Btf truth = randomBtf(6, 5, layout, 1, 0);
  btf::Btf measured = randomBtf(6, 5, layout, 2, 0.3f);
  std::vector<uint8_t> used(truth.texelCount(), 1);
  used[3] = used[17] = 0;
  // Completed: the truth on present entries, the truth plus a known change on missing ones.
  btf::Btf completed = truth;
  completed.missing = measured.missing;
  Rng rng(3);
  double sq = 0;
  size_t missingUsed = 0;
  for (size_t t = 0; t < truth.texelCount(); ++t)
    for (size_t v = 0; v < layout.size(); ++v)
      for (size_t l = 0; l < layout.size(); ++l) {
        if (!measured.isMissing(t, v, l)) continue;
        Eigen::Vector3f c = truth.rgb(t, v, l) + Eigen::Vector3f::Constant(0.1f + 0.2f * rng.uniformFloat());
        completed.setRgb(t, v, l, c);
        if (!used[t]) continue;
        ++missingUsed;
        for (int k = 0; k < 3; ++k) sq += std::pow(double(completed.value(t, v, l, k)) - truth.value(t, v, l, k), 2);
      }
  ASSERT_GT(missingUsed, 0u);
  EntryError onMissing = compareEntries(truth, completed, measured, EntrySet::Missing, used);
  EXPECT_EQ(onMissing.entries, missingUsed);
  EXPECT_NEAR(onMissing.rmse, std::sqrt(sq / double(3 * missingUsed)), 1e-12);
  EntryError onPresent = compareEntries(truth, completed, measured, EntrySet::Present, used);
  EXPECT_EQ(onPresent.entries + onMissing.entries, 28 * truth.entriesPerTexel());
  EXPECT_EQ(onPresent.rmse, 0);
  EXPECT_EQ(compareEntries(truth, truth, measured, EntrySet::All).rmse, 0);
  // Nothing missing: the missing set is empty, the present set is everything.
  EXPECT_EQ(compareEntries(truth, completed, truth, EntrySet::Missing).entries, 0u);
  EXPECT_EQ(compareEntries(truth, completed, truth, EntrySet::Present).entries, truth.texelCount() * truth.entriesPerTexel());
}

TEST(BtfError, StagesFromFilesStreamedInRaggedChunks) {
  test::TempDir dir;
  const btf::AtlasParameterisation& atlas = hullAtlas();
  btf::DirectionLayout layout = btf::bonnLayout(2);
  GroundTruthBtf truth(groundTruthSphere(), lambert(), {});
  btf::Btf t = truth.atlas(atlas.texels, layout, layout);
  // Measured: the truth with a random mask (present entries exact); completed:
  // zeros where missing; compressed: the measured values scaled by 1.01.
  btf::Btf measured = t;
  Rng rng(5);
  measured.missing.assign(t.texelCount() * t.entriesPerTexel(), 0);
  for (auto& m : measured.missing)  // missing as occluded or shadowed, half each
    m = rng.uniformFloat() < 0.2f ? uint8_t(rng.uniformFloat() < 0.5f ? btf::MissingReason::Occluded
                                                                       : btf::MissingReason::Shadowed)
                                  : 0;
  const size_t E = t.entriesPerTexel();
  std::vector<uint8_t> unseen(t.texelCount(), 0);
  for (size_t k = 0; k < t.texelCount(); k += 11) {  // never seen: every entry missing
    unseen[k] = 1;
    std::fill(measured.missing.begin() + long(k * E), measured.missing.begin() + long((k + 1) * E), 1);
  }
  btf::Btf completed = measured, compressed = measured;
  for (size_t e = 0; e < measured.missing.size(); ++e)
    for (int c = 0; c < 3; ++c) {
      if (measured.missing[e]) completed.values[3 * e + size_t(c)] = btf::floatToHalf(0.f);
      compressed.values[3 * e + size_t(c)] = btf::floatToHalf(1.01f * btf::halfToFloat(measured.values[3 * e + size_t(c)]));
    }
  btf::writeBtf(dir / "measured.btf", measured);
  btf::writeBtf(dir / "completed.btf", completed);
  btf::writeBtf(dir / "compressed.btf", compressed);
  BtfStageInputs in;
  in.measured = dir / "measured.btf";
  in.completed = dir / "completed.btf";
  in.compressed = dir / "compressed.btf";
  in.truthOut = dir / "truth.btf";
  in.chunkTexels = 37;  // does not divide 40 x 40
  nlohmann::json j = evaluateBtfStages(truth, atlas.texels, in);

  std::vector<uint8_t> used = usedTexels(atlas.texels);
  EXPECT_EQ(j["measured_vs_truth"]["rmse"].get<double>(), 0);
  EntryError zeroFill = compareEntries(t, completed, measured, EntrySet::Missing, used);
  EXPECT_GT(zeroFill.rmse, 0);
  EXPECT_NEAR(j["completed_vs_truth_missing"]["rmse"].get<double>(), zeroFill.rmse, 1e-12);
  EXPECT_EQ(j["completed_vs_truth_missing"]["entries"].get<size_t>(), zeroFill.entries);
  EXPECT_NEAR(j["completed_vs_truth_missing"]["relative_error"].get<double>(), 1.0, 1e-9);  // zeros: all of the signal is error
  // The missing set split into seen and never-seen texels, brute force.
  std::vector<uint8_t> usedSeen(used), usedUnseen(used);
  size_t unseenUsed = 0;
  for (size_t k = 0; k < used.size(); ++k) {
    usedSeen[k] = used[k] && !unseen[k];
    usedUnseen[k] = used[k] && unseen[k];
    unseenUsed += usedUnseen[k];
  }
  ASSERT_GT(unseenUsed, 0u);
  EXPECT_EQ(j["truth"]["unseen_texels"].get<size_t>(), unseenUsed);
  EntryError seenErr = compareEntries(t, completed, measured, EntrySet::Missing, usedSeen);
  EntryError unseenErr = compareEntries(t, completed, measured, EntrySet::Missing, usedUnseen);
  EXPECT_EQ(unseenErr.entries, unseenUsed * E);
  EXPECT_EQ(j["completed_vs_truth_missing_seen"]["entries"].get<size_t>() + j["completed_vs_truth_unseen"]["entries"].get<size_t>(),
            zeroFill.entries);
  EXPECT_EQ(j["completed_vs_truth_unseen"]["entries"].get<size_t>(), unseenErr.entries);
  EXPECT_NEAR(j["completed_vs_truth_missing_seen"]["rmse"].get<double>(), seenErr.rmse, 1e-12);
  EXPECT_NEAR(j["completed_vs_truth_unseen"]["rmse"].get<double>(), unseenErr.rmse, 1e-12);
  // The seen texels' missing entries by reason, brute force per reason.
  const nlohmann::json& byReason = j["completed_vs_truth_missing_seen_by_reason"];
  EXPECT_EQ(byReason.size(), 2u);
  size_t reasonEntries = 0;
  for (btf::MissingReason r : {btf::MissingReason::Occluded, btf::MissingReason::Shadowed}) {
    btf::Btf ofReason = measured;
    for (auto& m : ofReason.missing) m = m == uint8_t(r);
    EntryError want = compareEntries(t, completed, ofReason, EntrySet::Missing, usedSeen);
    const nlohmann::json& got = byReason[btf::missingReasonName(r)];
    ASSERT_GT(want.entries, 0u);
    EXPECT_EQ(got["entries"].get<size_t>(), want.entries);
    EXPECT_NEAR(got["rmse"].get<double>(), want.rmse, 1e-12);
    reasonEntries += want.entries;
  }
  EXPECT_EQ(reasonEntries, seenErr.entries);
  EXPECT_EQ(j["completed_vs_truth_present"]["rmse"].get<double>(), 0);
  EXPECT_NEAR(j["compressed_vs_measured"]["relative_error"].get<double>(), 0.01, 1e-3);  // 1% up to half rounding
  EXPECT_EQ(j["truth"]["evaluated_texels"].get<size_t>(), size_t(std::count(used.begin(), used.end(), 1)));
  EXPECT_NEAR(j["truth"]["surface_distance_mean"].get<double>(), kHullRadius - kGtRadius, 5e-4);

  btf::Btf written = btf::readBtf(dir / "truth.btf");
  EXPECT_EQ(written.values, t.values);
  EXPECT_EQ(written.missing, t.missing);
}

TEST(BtfError, MismatchedAtlasNamesTheFile) {
  test::TempDir dir;
  const btf::AtlasParameterisation& atlas = hullAtlas();
  btf::DirectionLayout layout = btf::bonnLayout(1);
  btf::writeBtf(dir / "measured.btf", btf::makeBtf(atlas.texels.width, atlas.texels.height, layout, layout));
  btf::writeBtf(dir / "small.btf", btf::makeBtf(8, 8, layout, layout));
  GroundTruthBtf truth(groundTruthSphere(), lambert(), {});
  BtfStageInputs in;
  in.measured = dir / "measured.btf";
  in.completed = dir / "small.btf";
  try {
    evaluateBtfStages(truth, atlas.texels, in);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("small.btf"), std::string::npos) << e.what();
  }
}

// The command on a capture folder's ground truth: JSON figures, the truth
// file, atomic outputs, exit code 2 naming a file that does not fit. (The uv
// mesh carries no atlas size: the measured BTF's is used.)
TEST(BtfError, ToolWritesFiguresAndTruth) {
  test::TempDir dir;
  const btf::AtlasParameterisation& atlas = hullAtlas();
  std::filesystem::create_directories(dir / "capture" / "groundtruth");
  writePly(dir / "capture" / "groundtruth" / "surface.ply", groundTruthSphere());
  writeFileAtomically(dir / "capture" / "groundtruth" / "material.json", jsonFromMesoMaterial(lambert()).dump());
  btf::writeUvMesh(dir / "hull_uv.ply", atlas);
  btf::DirectionLayout layout = btf::bonnLayout(2);
  GroundTruthBtf truth(groundTruthSphere(), lambert(), {});
  btf::Btf t = truth.atlas(atlas.texels, layout, layout);
  btf::writeBtf(dir / "measured.btf", t);
  auto run = [&](const std::string& args, std::string* out) {
    std::string command = std::string(DOME_EVAL_TOOL) + " btf -q --capture " + (dir / "capture").string() +
                          " --uv-mesh " + (dir / "hull_uv.ply").string() + " " + args + " 2>" + (dir / "err.txt").string();
    FILE* pipe = popen(command.c_str(), "r");
    char buffer[4096];
    size_t n;
    while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) out->append(buffer, n);
    int status = pclose(pipe);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  std::string out;
  ASSERT_EQ(run("--measured " + (dir / "measured.btf").string() + " --truth-out " + (dir / "truth.btf").string() +
                    " --report " + (dir / "figures.json").string() + " --json",
                &out),
            0);
  nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["measured_vs_truth"]["rmse"].get<double>(), 0);  // the ground truth read back from the folder is the same
  EXPECT_EQ(nlohmann::json::parse(readFile(dir / "figures.json"))["measured_vs_truth"], j["measured_vs_truth"]);
  EXPECT_EQ(btf::readBtf(dir / "truth.btf").values, t.values);
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();

  btf::writeBtf(dir / "small.btf", btf::makeBtf(8, 8, layout, layout));
  out.clear();
  EXPECT_EQ(run("--measured " + (dir / "measured.btf").string() + " --completed " + (dir / "small.btf").string(), &out), 2);
  EXPECT_NE(readFile(dir / "err.txt").find("small.btf"), std::string::npos) << readFile(dir / "err.txt");
}

}  // namespace
}  // namespace dome::eval
