#include "dome/btf/synthetic.h"
#include "dome/btf/ubo2014.h"
#include "dome/datasets/error.h"
#include "dome/datasets/random.h"
#include "support/input_error.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <fstream>

namespace fs = std::filesystem;
using namespace dome::btf;

namespace {

// A small DFMF or FMF structure with random factors that the scalar size can hold exactly.
UboBtf randomUbo(const std::string& signature, int scalarSize, uint64_t seed) {
  dome::Rng rng(seed);
  UboBtf u;
  u.signature = signature;
  u.metaVersion = signature == "!FMF06FC" ? 1 : 4;
  u.measurementSetup = "test dome";
  u.imageSensor = "sensor";
  u.lightSource = "flash";
  u.pointsPerMm = 12.5f;
  u.cosineInData = 1;
  u.xml = u.metaVersion > 2 ? "<btf/>" : "";
  u.channelNames = u.metaVersion > 3 ? std::vector<std::string>{"Y", "U", "V"} : std::vector<std::string>{"R", "G", "B"};
  u.width = 3;
  u.height = 2;
  DirectionLayout layout = bonnLayout(2);
  std::vector<Eigen::Vector2f> lights;
  for (const auto& d : layout.directions) lights.push_back({std::acos(d.z()), std::atan2(d.y(), d.x())});
  for (const auto& d : layout.directions) {
    u.views.push_back({std::acos(d.z()), std::atan2(d.y(), d.x())});
    u.lights.push_back(lights);
  }
  if (signature.back() == 'R') u.rotations = {Eigen::Matrix3f::Identity(), Eigen::Matrix3f::Identity() * 2};
  u.fmfHeaderVersion = 2;
  u.dynamicRangeReduction = 0;
  if (signature == "!FMF12FCER") {
    u.heightMapWidth = 2;
    u.heightMapHeight = 2;
    u.heightMap = {floatToHalf(0.5f), floatToHalf(1.0f), floatToHalf(-0.25f), floatToHalf(2.0f)};
  }
  u.colorModel = 11;
  if (u.isDfmf()) u.colorMean = {0.1f, 0.2f, 0.3f};
  auto value = [&] {
    double v = 0.01 + 0.5 * rng.uniformDouble();
    if (scalarSize == 2) return double(roundToHalf(float(v)));
    if (scalarSize == 4) return double(float(v));
    return v;
  };
  size_t channels = u.isDfmf() ? 3 : 1;
  uint32_t rows = uint32_t(lights.size() * layout.size()) * (u.isDfmf() ? 1 : 3);
  for (size_t c = 0; c < channels; ++c) {
    UboMatrixSet m;
    m.scalarSize = scalarSize;
    m.components = uint32_t(2 + c);
    m.rows = rows;
    m.cols = u.width * u.height;
    for (uint32_t i = 0; i < m.components; ++i) m.s.push_back(value());
    for (size_t i = 0; i < size_t(m.rows) * m.components; ++i) m.u.push_back(value());
    for (size_t i = 0; i < size_t(m.cols) * m.components; ++i) m.sxv.push_back(value());
    u.maxComponents = std::max(u.maxComponents, m.components);
    u.channels.push_back(m);
  }
  return u;
}

void expectSame(const UboBtf& a, const UboBtf& b) {
  EXPECT_EQ(a.signature, b.signature);
  EXPECT_EQ(a.metaVersion, b.metaVersion);
  EXPECT_EQ(a.measurementSetup, b.measurementSetup);
  EXPECT_EQ(a.xml, b.xml);
  EXPECT_EQ(a.channelNames, b.channelNames);
  EXPECT_EQ(a.pointsPerMm, b.pointsPerMm);
  EXPECT_EQ(a.views, b.views);
  EXPECT_EQ(a.lights, b.lights);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.rotations.size(), b.rotations.size());
  EXPECT_EQ(a.heightMap, b.heightMap);
  EXPECT_EQ(a.colorModel, b.colorModel);
  EXPECT_EQ(a.colorMean, b.colorMean);
  ASSERT_EQ(a.channels.size(), b.channels.size());
  for (size_t c = 0; c < a.channels.size(); ++c) {
    EXPECT_EQ(a.channels[c].scalarSize, b.channels[c].scalarSize);
    EXPECT_EQ(a.channels[c].s, b.channels[c].s);
    EXPECT_EQ(a.channels[c].u, b.channels[c].u);
    EXPECT_EQ(a.channels[c].sxv, b.channels[c].sxv);
  }
}

std::string readError(const fs::path& path) {
  return dome::test::inputErrorOf([&] { readUbo2014(path); });
}

std::string bytesOf(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST(Ubo2014, RoundTripsAreExactForFloatHalfAndDouble) {
  dome::test::TempDir dir;
  for (const char* signature : {"!DFMF08FCR", "!FMF12FCER", "!FMF06FCR", "!FMF06FC"})
    for (int size : {2, 4, 8}) {
      UboBtf u = randomUbo(signature, size, uint64_t(size));
      writeUbo2014(dir / "a.btf", u);
      UboBtf back = readUbo2014(dir / "a.btf");
      SCOPED_TRACE(std::string(signature) + " scalar size " + std::to_string(size));
      expectSame(u, back);
      // Writing what was read reproduces the file byte for byte.
      writeUbo2014(dir / "b.btf", back);
      EXPECT_EQ(bytesOf(dir / "a.btf"), bytesOf(dir / "b.btf"));
    }
}

TEST(Ubo2014, BtfExportImportKeepsTheFactors) {
  dome::test::TempDir dir;
  SyntheticBtfSpec spec;
  spec.width = spec.height = 6;
  spec.lights = spec.views = bonnLayout(3);
  Btf btf = syntheticBtf(spec);
  for (int size : {2, 4}) {
    UboBtf u = uboFromBtf(btf, 12, 6, size);
    writeUbo2014(dir / "e.btf", u);
    CompressedBtf a = compressedFromUbo(readUbo2014(dir / "e.btf"), "e.btf");
    CompressedBtf b = compressedFromUbo(u, "u");
    for (const auto& [name, array] : b.arrays) {
      std::vector<float> x = a.arrays.at(name).toFloats(), y = array.toFloats();
      if (size == 4) {
        EXPECT_EQ(x, y) << name;
      }
      for (size_t i = 0; i < x.size(); ++i) ASSERT_EQ(x[i], size == 2 ? roundToHalf(y[i]) : y[i]) << name;
    }
    // And decodes close to the original (12 + 6 + 6 components of 37 x 37 x 36).
    Btf back = btfFromUbo(readUbo2014(dir / "e.btf"), "e.btf");
    BtfError e = compareBtf(btf, back);
    EXPECT_LT(e.rmse, size == 2 ? 5e-3 : 2e-3) << size;
    for (size_t l = 0; l < btf.lightCount(); ++l) EXPECT_LT((back.lights.directions[l] - btf.lights.directions[l]).norm(), 1e-5f);
  }
}

TEST(Ubo2014, CosineIsAddedWhenTheFileLacksIt) {
  UboBtf u = randomUbo("!DFMF08FCR", 4, 3);
  u.colorModel = 0;  // plain RGB factors
  Btf with = btfFromUbo(u, "with");
  u.cosineInData = 0;
  Btf without = btfFromUbo(u, "without");
  size_t l = 5;
  float cosine = with.lights.directions[l].z();
  EXPECT_NEAR(without.rgb(1, 2, l).x(), with.rgb(1, 2, l).x() * cosine, 2e-3f * std::abs(with.rgb(1, 2, l).x()) + 1e-4f);
}

TEST(Ubo2014, WrongSignatureIsRefused) {
  dome::test::TempDir dir;
  writeUbo2014(dir / "s.btf", randomUbo("!DFMF08FCR", 2, 1));
  std::string bytes = bytesOf(dir / "s.btf");
  bytes[1] = 'X';
  std::ofstream(dir / "s.btf", std::ios::binary) << bytes;
  EXPECT_NE(readError(dir / "s.btf").find("not a Bonn BTF file"), std::string::npos);
}

TEST(Ubo2014, TruncationIsRefused) {
  dome::test::TempDir dir;
  writeUbo2014(dir / "t.btf", randomUbo("!DFMF08FCR", 4, 2));
  std::string bytes = bytesOf(dir / "t.btf");
  for (size_t cut : {size_t(12), size_t(200), bytes.size() / 2, bytes.size() - 1}) {
    std::ofstream(dir / "t.btf", std::ios::binary | std::ios::trunc) << bytes.substr(0, cut);
    EXPECT_NE(readError(dir / "t.btf").find("truncated"), std::string::npos) << cut << ": " << readError(dir / "t.btf");
  }
}

TEST(Ubo2014, InconsistentSizesAreRefused) {
  dome::test::TempDir dir;
  // Matrix rows that do not match the direction sampling.
  UboBtf u = randomUbo("!DFMF08FCR", 4, 4);
  u.width = 2;  // atlas 2 x 2 but matrices hold 6 texels
  writeUbo2014(dir / "i.btf", u);
  EXPECT_NE(readError(dir / "i.btf").find("the sampling and atlas need"), std::string::npos) << readError(dir / "i.btf");
  // A header size field that disagrees with the header.
  writeUbo2014(dir / "h.btf", randomUbo("!DFMF08FCR", 4, 4));
  std::string bytes = bytesOf(dir / "h.btf");
  bytes[10] = char(bytes[10] + 1);
  std::ofstream(dir / "h.btf", std::ios::binary | std::ios::trunc) << bytes;
  EXPECT_NE(readError(dir / "h.btf").find("header size field"), std::string::npos);
  // Trailing bytes.
  writeUbo2014(dir / "x.btf", randomUbo("!FMF06FC", 4, 4));
  std::ofstream(dir / "x.btf", std::ios::binary | std::ios::app) << "junk";
  EXPECT_NE(readError(dir / "x.btf").find("after the last matrix"), std::string::npos);
}
