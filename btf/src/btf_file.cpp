#include "dome/btf/btf_file.h"

#include "dome/btf/codec.h"
#include "dome/datasets/error.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::btf {

static NpyArray directionArray(const DirectionLayout& layout) {
  std::vector<float> flat;
  for (const Eigen::Vector3f& d : layout.directions) flat.insert(flat.end(), {d.x(), d.y(), d.z()});
  return NpyArray::fromFloats({int64_t(layout.size()), 3}, flat.data());
}

static DirectionLayout readDirections(const ArchiveReader& archive, const std::string& name, const std::string& layoutName) {
  NpyArray a = archive.read(name);
  if (a.shape.size() != 2 || a.shape[1] != 3 || a.shape[0] < 1)
    throw InputError(archive.path().string() + ": array '" + name + "' must have shape (n, 3)");
  std::vector<float> f = a.toFloats();
  DirectionLayout layout;
  layout.name = layoutName;
  for (size_t i = 0; i < size_t(a.shape[0]); ++i) {
    Eigen::Vector3f d(f[3 * i], f[3 * i + 1], f[3 * i + 2]);
    if (std::abs(d.norm() - 1.0f) > 1e-4f)
      throw InputError(archive.path().string() + ": " + name + "[" + std::to_string(i) + "] is not a unit vector");
    layout.directions.push_back(d);
  }
  return layout;
}

// Header values of the type the format says, or an InputError naming the
// file and the key (nlohmann's own message names neither).
static std::string headerString(const ArchiveReader& archive, const char* key, const char* fallback = nullptr) {
  const json& h = archive.header();
  if (!h.contains(key)) {
    if (fallback) return fallback;
    throw InputError(archive.path().string() + ": header key '" + key + "' is missing");
  }
  if (!h[key].is_string()) throw InputError(archive.path().string() + ": header key '" + key + "' must be a string");
  return h[key].get<std::string>();
}

static int headerInt(const ArchiveReader& archive, const char* key) {
  const json& h = archive.header();
  if (!h.contains(key)) throw InputError(archive.path().string() + ": header key '" + key + "' is missing");
  const json& v = h[key];
  // An unsigned value past INT64_MAX would wrap through get<int64_t>() (2^64 - 1 read as -1).
  const bool fits = v.is_number_unsigned() ? v.get<uint64_t>() <= uint64_t(INT32_MAX)
                                           : v.is_number_integer() && v.get<int64_t>() >= INT32_MIN &&
                                                 v.get<int64_t>() <= INT32_MAX;
  if (!fits)
    throw InputError(archive.path().string() + ": header key '" + key + "' must be an integer");
  return v.get<int>();
}

// The header's light_count / view_count, where given, must be the rows of the
// direction array: a header that disagrees is a damaged or hand-edited file,
// and which of the two to trust cannot be told.
static void checkDirectionCount(const ArchiveReader& archive, const char* key, const DirectionLayout& layout,
                                const char* array) {
  const json& h = archive.header();
  if (!h.contains(key)) return;  // optional: README lists it among no required keys
  const json& count = h.at(key);
  if (!count.is_number_unsigned())
    throw InputError(archive.path().string() + ": header key '" + key + "' must be a non-negative integer");
  if (count.get<uint64_t>() != layout.size())
    throw InputError(archive.path().string() + ": header key '" + key + "' is " + count.dump() + " but array '" + array +
                     "' has " + std::to_string(layout.size()) + " rows");
}

static void readLayouts(const ArchiveReader& archive, DirectionLayout& lights, DirectionLayout& views) {
  lights = readDirections(archive, "lights", headerString(archive, "light_layout", "custom"));
  views = readDirections(archive, "views", headerString(archive, "view_layout", "custom"));
  checkDirectionCount(archive, "light_count", lights, "lights");
  checkDirectionCount(archive, "view_count", views, "views");
}

size_t CompressedBtf::sizeBytes() const {
  size_t bytes = (lights.size() + views.size()) * 3 * sizeof(float);
  for (const auto& [name, array] : arrays) bytes += array.bytes.size();
  return bytes;
}

json btfHeaderBase(int width, int height, const DirectionLayout& lights, const DirectionLayout& views) {
  json h;
  h["width"] = width;
  h["height"] = height;
  h["light_layout"] = lights.name;
  h["view_layout"] = views.name;
  h["light_count"] = lights.size();
  h["view_count"] = views.size();
  h["quantity"] = "abrdf_cos";  // f_r * cos(theta_l): radiance per unit normal-incidence irradiance, linear RGB, 1/sr
  h["frame"] = "local: z = outward normal, x = tangent along atlas +u, y = z cross x; directions point away from the surface";
  h["texel_order"] = "row-major: texel = y * width + x";
  h["value_order"] = "[texel][view][light][rgb]";
  return h;
}

static void checkHeaderBase(const ArchiveReader& archive, int& width, int& height) {
  width = headerInt(archive, "width");
  height = headerInt(archive, "height");
  const std::string quantity = headerString(archive, "quantity");
  if (quantity != "abrdf_cos") throw InputError(archive.path().string() + ": quantity '" + quantity + "' is not abrdf_cos");
  if (width <= 0 || height <= 0) throw InputError(archive.path().string() + ": atlas size must be positive");
}

std::string btfFileKind(const fs::path& path) {
  ArchiveReader archive(path);
  std::string kind = headerString(archive, "kind", "");
  if (kind != "raw" && kind != "compressed") throw InputError(path.string() + ": key 'kind' is neither raw nor compressed");
  return kind;
}

// ---- raw ----

BtfStreamWriter::BtfStreamWriter(fs::path path, int width, int height, DirectionLayout lights, DirectionLayout views,
                                 bool completed)
    : writer_(std::move(path)) {
  header_ = btfHeaderBase(width, height, lights, views);
  header_["kind"] = "raw";
  header_["completed"] = completed;
  total_ = size_t(width) * size_t(height);
  entries_ = lights.size() * views.size();
  dimension_ = 3 * entries_;
  writer_.addArray("lights", directionArray(lights));
  writer_.addArray("views", directionArray(views));
  int64_t n = int64_t(total_), v = int64_t(views.size()), l = int64_t(lights.size());
  writer_.beginArray("values", "<f2", {n, v, l, 3});
  writer_.beginArray("missing", "|u1", {n, v, l});
}

void BtfStreamWriter::write(size_t texelCount, const uint16_t* values, const uint8_t* missing) {
  if (done_ + texelCount > total_) throw std::logic_error("BtfStreamWriter: more texels than the atlas holds");
  writer_.append("values", values, texelCount * dimension_ * sizeof(uint16_t));
  if (missing) {
    writer_.append("missing", missing, texelCount * entries_);
  } else {
    std::vector<uint8_t> zeros(entries_, 0);
    for (size_t t = 0; t < texelCount; ++t) writer_.append("missing", zeros.data(), zeros.size());
  }
  done_ += texelCount;
}

void BtfStreamWriter::commit() {
  writer_.endArray("values");
  writer_.endArray("missing");
  writer_.commit(header_);
}

void writeBtf(const fs::path& path, const Btf& btf) {
  checkBtf(btf);
  BtfStreamWriter writer(path, btf.width, btf.height, btf.lights, btf.views, btf.completed);
  writer.write(btf.texelCount(), btf.values.data(), btf.missing.empty() ? nullptr : btf.missing.data());
  writer.commit();
}

BtfReader::BtfReader(const fs::path& path) : archive_(path) {
  if (headerString(archive_, "kind", "") != "raw")
    throw InputError(path.string() + ": not a raw BTF (kind '" + headerString(archive_, "kind", "") + "')");
  checkHeaderBase(archive_, width_, height_);
  const json& completed = archive_.header().value("completed", json(false));
  if (!completed.is_boolean()) throw InputError(path.string() + ": header key 'completed' is not a boolean");
  completed_ = completed.get<bool>();
  readLayouts(archive_, lights_, views_);
  int64_t n = int64_t(width_) * height_, v = int64_t(views_.size()), l = int64_t(lights_.size());
  const ArrayInfo& values = archive_.info("values");
  const ArrayInfo& missing = archive_.info("missing");
  if (values.dtype != "<f2" || values.shape != std::vector<int64_t>{n, v, l, 3})
    throw InputError(path.string() + ": values must be <f2 of shape (width*height, views, lights, 3)");
  if (missing.dtype != "|u1" || missing.shape != std::vector<int64_t>{n, v, l})
    throw InputError(path.string() + ": missing must be |u1 of shape (width*height, views, lights)");
}

Btf BtfReader::readTexels(size_t first, size_t count) const {
  if (first + count > size_t(width_) * size_t(height_)) throw std::out_of_range("readTexels: range outside the atlas");
  Btf btf = makeBtf(int(count), 1, lights_, views_);
  archive_.readRows("values", first, count, btf.values.data());
  btf.missing.resize(count * btf.entriesPerTexel());
  archive_.readRows("missing", first, count, btf.missing.data());
  if (!btf.hasMissing()) btf.missing.clear();
  btf.completed = completed_;
  return btf;
}

Btf readBtf(const fs::path& path) {
  BtfReader reader(path);
  reader.verify();
  Btf btf = reader.readTexels(0, size_t(reader.width()) * size_t(reader.height()));
  btf.width = reader.width();
  btf.height = reader.height();
  return btf;
}

// ---- compressed ----

void writeCompressedBtf(const fs::path& path, const CompressedBtf& compressed) {
  ArchiveWriter writer(path);
  json header = btfHeaderBase(compressed.width, compressed.height, compressed.lights, compressed.views);
  header["kind"] = "compressed";
  header["codec"] = compressed.codec;
  header["codec_params"] = compressed.params;
  header["size_bytes"] = compressed.sizeBytes();
  writer.addArray("lights", directionArray(compressed.lights));
  writer.addArray("views", directionArray(compressed.views));
  for (const auto& [name, array] : compressed.arrays) {
    if (name == "lights" || name == "views") throw std::invalid_argument("codec array name " + name + " is reserved");
    writer.addArray(name, array);
  }
  writer.commit(header);
}

CompressedStreamWriter::CompressedStreamWriter(fs::path path, const CompressedBtf& fixed) : writer_(std::move(path)) {
  header_ = btfHeaderBase(fixed.width, fixed.height, fixed.lights, fixed.views);
  header_["kind"] = "compressed";
  header_["codec"] = fixed.codec;
  writer_.addArray("lights", directionArray(fixed.lights));
  writer_.addArray("views", directionArray(fixed.views));
  bytes_ = fixed.sizeBytes();
  for (const auto& [name, array] : fixed.arrays) {
    if (name == "lights" || name == "views") throw std::invalid_argument("codec array name " + name + " is reserved");
    writer_.addArray(name, array);
  }
}

void CompressedStreamWriter::beginArray(const std::string& name, const std::string& dtype, const std::vector<int64_t>& shape) {
  size_t count = 1;
  for (int64_t n : shape) count *= size_t(n);
  bytes_ += count * dtypeSize(dtype);
  writer_.beginArray(name, dtype, shape);
}

void CompressedStreamWriter::commit(const json& codecParams) {
  header_["codec_params"] = codecParams;
  header_["size_bytes"] = bytes_;
  writer_.commit(header_);
}

CompressedBtf readCompressedBtf(const fs::path& path) {
  ArchiveReader archive(path);
  if (headerString(archive, "kind", "") != "compressed")
    throw InputError(path.string() + ": not a compressed BTF (kind '" + headerString(archive, "kind", "") + "')");
  CompressedBtf c;
  checkHeaderBase(archive, c.width, c.height);
  c.codec = headerString(archive, "codec");
  const auto& known = codecNames();
  if (std::find(known.begin(), known.end(), c.codec) == known.end())
    throw InputError(path.string() + ": header key 'codec' is '" + c.codec + "', not a codec this build decodes");
  c.params = archive.header().value("codec_params", json::object());
  if (!c.params.is_object()) throw InputError(path.string() + ": header key 'codec_params' must be an object");
  readLayouts(archive, c.lights, c.views);
  for (const std::string& name : archive.names())
    if (name != "lights" && name != "views") c.arrays[name] = archive.read(name);
  return c;
}

json btfFileInfo(const fs::path& path, bool verify) {
  ArchiveReader archive(path);
  if (verify) archive.verifyAll();
  {
    DirectionLayout lights, views;  // the counts info prints must be the arrays'
    readLayouts(archive, lights, views);
  }
  json info;
  const json& h = archive.header();
  info["path"] = path.string();
  info["format"] = h["format"];
  info["format_version"] = h["format_version"];
  for (const char* key : {"kind", "codec", "width", "height", "light_layout", "view_layout", "light_count", "view_count",
                          "quantity", "frame", "value_order", "codec_params", "size_bytes"})
    if (h.contains(key)) info[key] = h[key];
  json arrays = json::object();
  uint64_t total = 0;
  for (const std::string& name : archive.names()) {
    const ArrayInfo& a = archive.info(name);
    arrays[name] = {{"dtype", a.dtype}, {"shape", a.shape}, {"bytes", a.dataBytes}};
    total += a.dataBytes;
  }
  info["arrays"] = arrays;
  info["data_bytes"] = total;
  info["checksums_verified"] = verify;
  if (headerString(archive, "kind", "") == "raw") {
    BtfReader reader(path);
    size_t n = size_t(reader.width()) * size_t(reader.height()), e = reader.lights().size() * reader.views().size();
    // Count missing entries and incomplete texels chunk by chunk.
    size_t missing = 0, incomplete = 0, chunk = std::max<size_t>(1, (size_t(64) << 20) / std::max<size_t>(1, e));
    std::array<size_t, 256> byByte{};
    std::vector<uint8_t> mask;
    for (size_t first = 0; first < n; first += chunk) {
      size_t count = std::min(chunk, n - first);
      mask.resize(count * e);
      archive.readRows("missing", first, count, mask.data());
      for (size_t t = 0; t < count; ++t) {
        size_t m = 0;
        for (size_t i = 0; i < e; ++i) m += mask[t * e + i] != 0, ++byByte[mask[t * e + i]];
        missing += m;
        incomplete += m > 0;
      }
    }
    info["missing_entries"] = missing;
    info["missing_fraction"] = n * e > 0 ? double(missing) / double(n * e) : 0.0;
    info["incomplete_texels"] = incomplete;
    // By reason (btf.h); a byte no reason names counts as "unknown".
    nlohmann::json byReason = nlohmann::json::object();
    for (size_t b = 1; b < byByte.size(); ++b) {
      if (!byByte[b]) continue;
      const std::string name = b < size_t(kMissingReasonCount) ? missingReasonName(MissingReason(b)) : "unknown";
      byReason[name] = byReason.value(name, size_t(0)) + byByte[b];
    }
    info["missing_by_reason"] = byReason;
    info["completed"] = reader.completed();
  }
  return info;
}

}  // namespace dome::btf
