#include "dome/btf/ubo2014.h"

#include "dome/btf/codec.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::btf {

namespace {

const char* const kSignatures[] = {"!DFMF08FCR", "!FMF12FCER", "!FMF06FCR", "!FMF06FC"};

class Reader {
 public:
  Reader(const std::string& bytes, std::string name) : bytes_(bytes), name_(std::move(name)) {}
  void need(uint64_t n, const char* what) const {
    if (pos_ + n > bytes_.size())
      throw InputError(name_ + ": truncated (reading " + what + " at byte " + std::to_string(pos_) + ", file has " +
                       std::to_string(bytes_.size()) + ")");
  }
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string text(size_t n, const char* what) {
    need(n, what);
    std::string s = bytes_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  double scalar(int size, const char* what) {
    if (size == 2) return imath_half_to_float(get<uint16_t>(what));
    if (size == 4) return get<float>(what);
    return get<double>(what);
  }
  uint64_t pos() const { return pos_; }
  uint64_t size() const { return bytes_.size(); }
  const std::string& name() const { return name_; }

 private:
  const std::string& bytes_;
  std::string name_;
  uint64_t pos_ = 0;
};

class Writer {
 public:
  template <typename T>
  void put(T v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void text(const std::string& s) { out_ += s; }
  void fixed(const std::string& s, size_t n) {
    if (s.size() > n) throw std::invalid_argument("UBO2014 header string longer than " + std::to_string(n) + " bytes");
    out_ += s;
    out_.append(n - s.size(), '\0');
  }
  void scalar(int size, double v) {
    if (size == 2) put<uint16_t>(imath_float_to_half(float(v)));
    else if (size == 4) put<float>(float(v));
    else put<double>(v);
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

std::string trimNul(const std::string& s) { return s.substr(0, s.find('\0')); }

UboMatrixSet readMatrixSet(Reader& r) {
  UboMatrixSet m;
  m.scalarSize = r.get<uint8_t>("scalar size");
  if (m.scalarSize != 2 && m.scalarSize != 4 && m.scalarSize != 8)
    throw InputError(r.name() + ": scalar size " + std::to_string(m.scalarSize) + " is not 2, 4 or 8");
  m.components = r.get<uint32_t>("component count");
  m.rows = r.get<uint32_t>("row count");
  m.cols = r.get<uint32_t>("column count");
  uint64_t count = uint64_t(m.components) * (1 + uint64_t(m.rows) + uint64_t(m.cols));
  r.need(count * uint64_t(m.scalarSize), "matrix data");
  m.s.resize(m.components);
  for (auto& v : m.s) v = r.scalar(m.scalarSize, "S");
  m.u.resize(size_t(m.rows) * m.components);
  for (auto& v : m.u) v = r.scalar(m.scalarSize, "U");
  m.sxv.resize(size_t(m.cols) * m.components);
  for (auto& v : m.sxv) v = r.scalar(m.scalarSize, "SxV");
  return m;
}

void writeMatrixSet(Writer& w, const UboMatrixSet& m) {
  if (m.s.size() != m.components || m.u.size() != size_t(m.rows) * m.components || m.sxv.size() != size_t(m.cols) * m.components)
    throw std::invalid_argument("UBO2014 matrix sizes are inconsistent");
  w.put<uint8_t>(uint8_t(m.scalarSize));
  w.put<uint32_t>(m.components);
  w.put<uint32_t>(m.rows);
  w.put<uint32_t>(m.cols);
  for (double v : m.s) w.scalar(m.scalarSize, v);
  for (double v : m.u) w.scalar(m.scalarSize, v);
  for (double v : m.sxv) w.scalar(m.scalarSize, v);
}

}  // namespace

UboBtf readUbo2014(const fs::path& path) {
  std::string bytes = readFile(path);
  Reader r(bytes, path.string());
  UboBtf u;
  std::string head = bytes.substr(0, 10);
  u.signature.clear();
  for (const char* s : kSignatures)
    if (head.compare(0, std::strlen(s), s) == 0) {
      u.signature = s;
      break;
    }
  if (u.signature.empty())
    throw InputError(path.string() + ": not a Bonn BTF file (signature '" + trimNul(head) +
                     "', expected !DFMF08FCR, !FMF12FCER, !FMF06FCR or !FMF06FC)");
  r.text(u.signature.size(), "signature");
  // Common header: its byte count includes the count field itself.
  uint64_t start = r.pos();
  uint32_t metaSize = r.get<uint32_t>("header size");
  u.metaVersion = r.get<uint32_t>("header version");
  if (u.metaVersion < 1 || u.metaVersion > 4)
    throw InputError(path.string() + ": header version " + std::to_string(u.metaVersion) + " is not supported (1..4)");
  u.measurementSetup = trimNul(r.text(80, "measurement setup"));
  u.imageSensor = trimNul(r.text(80, "image sensor"));
  u.lightSource = trimNul(r.text(80, "light source"));
  u.pointsPerMm = r.get<float>("ppmm");
  for (int c = 0; c < 3; ++c) u.rgbScale[c] = r.get<float>("rgb scale");
  u.cosineInData = u.metaVersion > 1 ? r.get<uint32_t>("cosine flag") : 0;
  if (u.metaVersion > 2) {
    uint32_t n = r.get<uint32_t>("xml size");
    u.xml = r.text(n, "xml");
  }
  u.channelNames = {"R", "G", "B"};
  if (u.metaVersion > 3) {
    uint32_t n = r.get<uint32_t>("channel count");
    if (n == 0 || n > 64) throw InputError(path.string() + ": channel count " + std::to_string(n) + " is implausible");
    u.channelNames.clear();
    for (uint32_t c = 0; c < n; ++c) {
      uint32_t len = r.get<uint32_t>("channel name size");
      u.channelNames.push_back(r.text(len, "channel name"));
    }
  }
  if (r.pos() - start != metaSize)
    throw InputError(path.string() + ": header size field says " + std::to_string(metaSize) + " bytes, the header has " +
                     std::to_string(r.pos() - start));
  // Directions: per view (theta, phi) and its own light list.
  uint32_t views = r.get<uint32_t>("view count");
  r.need(uint64_t(views) * 12, "view directions");
  for (uint32_t v = 0; v < views; ++v) {
    float theta = r.get<float>("view theta"), phi = r.get<float>("view phi");
    u.views.push_back({theta, phi});
    uint32_t lights = r.get<uint32_t>("light count");
    r.need(uint64_t(lights) * 8, "light directions");
    std::vector<Eigen::Vector2f> list;
    for (uint32_t l = 0; l < lights; ++l) {
      float lt = r.get<float>("light theta"), lp = r.get<float>("light phi");
      list.push_back({lt, lp});
    }
    u.lights.push_back(std::move(list));
  }
  u.width = r.get<uint32_t>("width");
  u.height = r.get<uint32_t>("height");
  if (u.signature.back() == 'R') {
    uint32_t n = r.get<uint32_t>("rotation count");
    r.need(uint64_t(n) * 36, "rotations");
    for (uint32_t i = 0; i < n; ++i) {
      Eigen::Matrix3f m;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) m(a, b) = r.get<float>("rotation");
      u.rotations.push_back(m);
    }
  }
  size_t channelCount = 1;
  if (u.isDfmf()) {
    u.maxComponents = r.get<uint32_t>("component count");
    u.colorModel = r.get<int32_t>("colour model");
    for (int c = 0; c < 3; ++c) u.colorMean[c] = r.get<float>("colour mean");
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) u.colorMatrix(a, b) = r.get<float>("colour matrix");
    channelCount = u.channelNames.size();
  } else {
    u.fmfHeaderVersion = u.signature == "!FMF12FCER" ? r.get<uint8_t>("FMF header version") : 0;
    if (u.fmfHeaderVersion >= 3)
      throw InputError(path.string() + ": FMF header version " + std::to_string(u.fmfHeaderVersion) + " is not supported");
    if (u.fmfHeaderVersion >= 1) u.dynamicRangeReduction = r.get<uint32_t>("dynamic range reduction");
    if (u.fmfHeaderVersion >= 2) {
      u.heightMapWidth = r.get<uint32_t>("height map width");
      u.heightMapHeight = r.get<uint32_t>("height map height");
      uint64_t n = uint64_t(u.heightMapWidth) * u.heightMapHeight;
      r.need(n * 2, "height map");
      u.heightMap.resize(size_t(n));
      for (auto& h : u.heightMap) h = r.get<uint16_t>("height map");
    }
    u.maxComponents = r.get<uint32_t>("component count");
  }
  for (size_t c = 0; c < channelCount; ++c) u.channels.push_back(readMatrixSet(r));
  if (r.pos() != r.size())
    throw InputError(path.string() + ": " + std::to_string(r.size() - r.pos()) + " bytes after the last matrix (inconsistent sizes)");
  // Consistency of the matrices with the sampling and the atlas.
  uint64_t entries = 0;
  for (const auto& l : u.lights) entries += l.size();
  for (size_t c = 0; c < u.channels.size(); ++c) {
    const UboMatrixSet& m = u.channels[c];
    uint64_t rows = u.isDfmf() ? entries : 3 * entries;
    if (m.rows != rows || m.cols != uint64_t(u.width) * u.height)
      throw InputError(path.string() + ": matrix " + std::to_string(c) + " is " + std::to_string(m.rows) + " x " +
                       std::to_string(m.cols) + ", the sampling and atlas need " + std::to_string(rows) + " x " +
                       std::to_string(uint64_t(u.width) * u.height));
    if (m.components > u.maxComponents)
      throw InputError(path.string() + ": matrix " + std::to_string(c) + " has more components than the header allows");
  }
  return u;
}

void writeUbo2014(const fs::path& path, const UboBtf& u) {
  bool known = false;
  for (const char* s : kSignatures) known = known || u.signature == s;
  if (!known) throw std::invalid_argument("unknown UBO2014 signature " + u.signature);
  if (u.views.size() != u.lights.size()) throw std::invalid_argument("UBO2014: one light list per view needed");
  Writer w;
  w.text(u.signature);
  Writer meta;
  meta.put<uint32_t>(u.metaVersion);
  meta.fixed(u.measurementSetup, 80);
  meta.fixed(u.imageSensor, 80);
  meta.fixed(u.lightSource, 80);
  meta.put<float>(u.pointsPerMm);
  for (int c = 0; c < 3; ++c) meta.put<float>(u.rgbScale[c]);
  if (u.metaVersion > 1) meta.put<uint32_t>(u.cosineInData);
  if (u.metaVersion > 2) {
    meta.put<uint32_t>(uint32_t(u.xml.size()));
    meta.text(u.xml);
  }
  if (u.metaVersion > 3) {
    meta.put<uint32_t>(uint32_t(u.channelNames.size()));
    for (const auto& name : u.channelNames) {
      meta.put<uint32_t>(uint32_t(name.size()));
      meta.text(name);
    }
  }
  w.put<uint32_t>(uint32_t(meta.bytes().size() + 4));
  w.text(meta.bytes());
  w.put<uint32_t>(uint32_t(u.views.size()));
  for (size_t v = 0; v < u.views.size(); ++v) {
    w.put<float>(u.views[v].x());
    w.put<float>(u.views[v].y());
    w.put<uint32_t>(uint32_t(u.lights[v].size()));
    for (const auto& l : u.lights[v]) {
      w.put<float>(l.x());
      w.put<float>(l.y());
    }
  }
  w.put<uint32_t>(u.width);
  w.put<uint32_t>(u.height);
  if (u.signature.back() == 'R') {
    w.put<uint32_t>(uint32_t(u.rotations.size()));
    for (const auto& m : u.rotations)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) w.put<float>(m(a, b));
  }
  if (u.isDfmf()) {
    w.put<uint32_t>(u.maxComponents);
    w.put<int32_t>(u.colorModel);
    for (int c = 0; c < 3; ++c) w.put<float>(u.colorMean[c]);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) w.put<float>(u.colorMatrix(a, b));
    if (u.channels.size() != u.channelNames.size()) throw std::invalid_argument("UBO2014 DFMF: one matrix per channel needed");
  } else {
    if (u.signature == "!FMF12FCER") {
      w.put<uint8_t>(u.fmfHeaderVersion);
      if (u.fmfHeaderVersion >= 1) w.put<uint32_t>(u.dynamicRangeReduction);
      if (u.fmfHeaderVersion >= 2) {
        w.put<uint32_t>(u.heightMapWidth);
        w.put<uint32_t>(u.heightMapHeight);
        for (uint16_t h : u.heightMap) w.put<uint16_t>(h);
      }
    }
    w.put<uint32_t>(u.maxComponents);
    if (u.channels.size() != 1) throw std::invalid_argument("UBO2014 FMF: exactly one matrix");
  }
  for (const auto& m : u.channels) writeMatrixSet(w, m);
  writeFileAtomically(path, w.bytes());
}

static Eigen::Vector3f fromSpherical(const Eigen::Vector2f& a) {
  return {std::sin(a.x()) * std::cos(a.y()), std::sin(a.x()) * std::sin(a.y()), std::cos(a.x())};
}

CompressedBtf compressedFromUbo(const UboBtf& u, const std::string& source) {
  if (u.views.empty()) throw InputError(source + ": no view directions");
  for (const auto& l : u.lights)
    if (l != u.lights[0]) throw InputError(source + ": light directions differ between views (only one light set is supported)");
  if (u.isDfmf() && u.channels.size() != 3) throw InputError(source + ": DFMF with " + std::to_string(u.channels.size()) + " channels (3 needed)");
  if (u.isDfmf() && !colorModelSupported(u.colorModel))
    throw InputError(source + ": colour model " + std::to_string(u.colorModel) + " is not supported (0, 1, 11, 12)");
  CompressedBtf c;
  c.codec = "fmf";
  c.width = int(u.width);
  c.height = int(u.height);
  c.lights.name = "ubo2014";
  c.views.name = "ubo2014";
  for (const auto& a : u.lights[0]) c.lights.directions.push_back(fromSpherical(a));
  for (const auto& a : u.views) c.views.directions.push_back(fromSpherical(a));
  c.params["layout"] = u.isDfmf() ? "dfmf" : "fmf";
  c.params["color_model"] = u.isDfmf() ? u.colorModel : 0;
  c.params["eps"] = 1e-5f;
  c.params["log_data"] = !u.isDfmf() && u.dynamicRangeReduction != 0;
  c.params["source_signature"] = u.signature;
  for (size_t ch = 0; ch < u.channels.size(); ++ch) {
    const UboMatrixSet& m = u.channels[ch];
    std::string s = std::to_string(ch);
    std::vector<float> sf(m.s.begin(), m.s.end()), uf(m.u.begin(), m.u.end()), vf(m.sxv.begin(), m.sxv.end());
    c.arrays["fmf_S_" + s] = NpyArray::fromFloats({int64_t(m.components)}, sf.data());
    c.arrays["fmf_U_" + s] = NpyArray::fromFloats({int64_t(m.rows), int64_t(m.components)}, uf.data());
    c.arrays["fmf_SxV_" + s] = NpyArray::fromFloats({int64_t(m.cols), int64_t(m.components)}, vf.data());
  }
  return c;
}

Btf btfFromUbo(const UboBtf& u, const std::string& source) {
  Btf btf = decodeCompressed(compressedFromUbo(u, source));
  // Our stored quantity carries cos(theta_l); the file may not, and may scale RGB.
  bool addCos = u.cosineInData == 0;
  if (addCos || u.rgbScale != Eigen::Vector3f::Ones()) {
    for (size_t t = 0; t < btf.texelCount(); ++t)
      for (size_t v = 0; v < btf.viewCount(); ++v)
        for (size_t l = 0; l < btf.lightCount(); ++l) {
          Eigen::Vector3f rgb = btf.rgb(t, v, l).cwiseProduct(u.rgbScale);
          if (addCos) rgb *= std::max(0.0f, btf.lights.directions[l].z());
          btf.setRgb(t, v, l, rgb);
        }
  }
  return btf;
}

UboBtf uboFromBtf(const Btf& btf, int components, int chromaComponents, int scalarSize) {
  json params = {{"components", components}, {"chroma_components", chromaComponents}, {"color_model", 11}};
  CompressedBtf c = makeCodec("fmf", params)->encode(btf);
  UboBtf u;
  u.signature = "!DFMF08FCR";
  u.metaVersion = 4;
  u.measurementSetup = "dome";
  u.imageSensor = "synthetic";
  u.lightSource = "dome";
  u.cosineInData = 1;
  u.channelNames = {"Y", "U", "V"};
  u.width = uint32_t(btf.width);
  u.height = uint32_t(btf.height);
  std::vector<Eigen::Vector2f> lights;
  auto spherical = [](const Eigen::Vector3f& d) {
    return Eigen::Vector2f(std::acos(std::clamp(d.z(), -1.0f, 1.0f)), std::atan2(d.y(), d.x()));
  };
  for (const auto& d : btf.lights.directions) lights.push_back(spherical(d));
  for (const auto& d : btf.views.directions) {
    u.views.push_back(spherical(d));
    u.lights.push_back(lights);
  }
  u.colorModel = 11;
  for (int ch = 0; ch < 3; ++ch) {
    std::string s = std::to_string(ch);
    UboMatrixSet m;
    m.scalarSize = scalarSize;
    const NpyArray& ua = c.arrays.at("fmf_U_" + s);
    m.rows = uint32_t(ua.shape[0]);
    m.components = uint32_t(ua.shape[1]);
    m.cols = uint32_t(btf.texelCount());
    for (float f : c.arrays.at("fmf_S_" + s).toFloats()) m.s.push_back(f);
    for (float f : ua.toFloats()) m.u.push_back(f);
    for (float f : c.arrays.at("fmf_SxV_" + s).toFloats()) m.sxv.push_back(f);
    u.maxComponents = std::max(u.maxComponents, m.components);
    u.channels.push_back(std::move(m));
  }
  return u;
}

}  // namespace dome::btf
