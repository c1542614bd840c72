#include "dome/btf/btf_archive.h"

#include <Imath/half.h>

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include <zlib.h>

#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::btf {

uint32_t crc32Update(uint32_t crc, const void* data, size_t bytes) {
  const Bytef* p = static_cast<const Bytef*>(data);
  while (bytes > 0) {  // zlib takes uInt lengths
    uInt n = uInt(std::min<size_t>(bytes, 1u << 30));
    crc = uint32_t(::crc32(crc, p, n));
    p += n;
    bytes -= n;
  }
  return crc;
}

size_t dtypeSize(const std::string& dtype) {
  if (dtype == "<f2" || dtype == "<u2") return 2;
  if (dtype == "<f4" || dtype == "<i4" || dtype == "<u4") return 4;
  if (dtype == "<f8") return 8;
  if (dtype == "|u1") return 1;
  throw std::invalid_argument("unsupported dtype " + dtype);
}

static uint64_t shapeCount(const std::vector<int64_t>& shape) {
  uint64_t n = 1;
  for (int64_t s : shape) {
    if (s < 0) throw std::invalid_argument("negative array dimension");
    // A product that wraps could match a small data_bytes and pass every check.
    if (__builtin_mul_overflow(n, uint64_t(s), &n)) throw std::invalid_argument("array shape too large");
  }
  return n;
}

// Bytes of an array of `shape` and `dtype`, refusing a product past 64 bits.
static uint64_t shapeBytes(const std::vector<int64_t>& shape, const std::string& dtype) {
  uint64_t bytes = 0;
  if (__builtin_mul_overflow(shapeCount(shape), uint64_t(dtypeSize(dtype)), &bytes))
    throw std::invalid_argument("array shape too large");
  return bytes;
}

// A header number that must be a whole number in [0, max of T]: nlohmann's
// get<uint64_t>() casts a float (1e300: undefined behaviour) and wraps a
// negative integer.
template <typename T>
static T headerCount(const json& v, const std::string& where, const char* key) {
  if (v.is_number_unsigned() && v.get<uint64_t>() <= uint64_t(std::numeric_limits<T>::max())) return T(v.get<uint64_t>());
  if (v.is_number_integer() && v.get<int64_t>() >= 0 && uint64_t(v.get<int64_t>()) <= uint64_t(std::numeric_limits<T>::max()))
    return T(v.get<int64_t>());
  throw InputError(where + ": key '" + key + "' must be a whole number from 0 to " +
                   std::to_string(std::numeric_limits<T>::max()) + ", got " + v.dump());
}

size_t NpyArray::count() const { return size_t(shapeCount(shape)); }

template <typename T>
static NpyArray fromRaw(const std::string& dtype, std::vector<int64_t> shape, const T* data) {
  NpyArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  a.bytes.resize(a.count() * sizeof(T));
  if (!a.bytes.empty()) std::memcpy(a.bytes.data(), data, a.bytes.size());
  return a;
}
NpyArray NpyArray::fromFloats(std::vector<int64_t> shape, const float* data) { return fromRaw("<f4", std::move(shape), data); }
NpyArray NpyArray::fromHalfs(std::vector<int64_t> shape, const uint16_t* data) { return fromRaw("<f2", std::move(shape), data); }
NpyArray NpyArray::fromInts(std::vector<int64_t> shape, const int32_t* data) { return fromRaw("<i4", std::move(shape), data); }
NpyArray NpyArray::fromBytes(std::vector<int64_t> shape, const uint8_t* data) { return fromRaw("|u1", std::move(shape), data); }

std::vector<float> NpyArray::toFloats() const {
  size_t n = count();
  std::vector<float> out(n);
  if (bytes.size() != n * dtypeSize(dtype)) throw std::invalid_argument("array byte size does not match its shape");
  const uint8_t* p = bytes.data();
  for (size_t i = 0; i < n; ++i) {
    if (dtype == "<f4") {
      std::memcpy(&out[i], p + 4 * i, 4);
    } else if (dtype == "<f2") {
      uint16_t h;
      std::memcpy(&h, p + 2 * i, 2);
      out[i] = imath_half_to_float(h);
    } else if (dtype == "<f8") {
      double d;
      std::memcpy(&d, p + 8 * i, 8);
      out[i] = float(d);
    } else {
      throw std::invalid_argument("array of dtype " + dtype + " is not floating point");
    }
  }
  return out;
}

std::vector<int32_t> NpyArray::toInts() const {
  size_t n = count();
  std::vector<int32_t> out(n);
  if (bytes.size() != n * dtypeSize(dtype)) throw std::invalid_argument("array byte size does not match its shape");
  const uint8_t* p = bytes.data();
  for (size_t i = 0; i < n; ++i) {
    if (dtype == "<i4" || dtype == "<u4") {
      std::memcpy(&out[i], p + 4 * i, 4);
    } else if (dtype == "<u2") {
      uint16_t v;
      std::memcpy(&v, p + 2 * i, 2);
      out[i] = v;
    } else if (dtype == "|u1") {
      out[i] = p[i];
    } else {
      throw std::invalid_argument("array of dtype " + dtype + " is not integer");
    }
  }
  return out;
}

std::string npyHeader(const std::string& dtype, const std::vector<int64_t>& shape) {
  std::ostringstream dict;
  dict << "{'descr': '" << dtype << "', 'fortran_order': False, 'shape': (";
  for (size_t i = 0; i < shape.size(); ++i) dict << shape[i] << (shape.size() == 1 || i + 1 < shape.size() ? ", " : "");
  dict << "), }";
  std::string text = dict.str();
  size_t total = 10 + text.size() + 1;
  size_t padded = (total + 63) / 64 * 64;
  text.append(padded - total, ' ');
  text.push_back('\n');
  if (text.size() > 65535) throw std::invalid_argument("npy header too long");
  std::string header("\x93NUMPY\x01\x00", 8);
  header.push_back(char(text.size() & 0xff));
  header.push_back(char(text.size() >> 8));
  return header + text;
}

// ---- writer ----

ArchiveWriter::ArchiveWriter(fs::path destination) : destination_(std::move(destination)) {
  if (destination_.has_parent_path()) fs::create_directories(destination_.parent_path());
  partial_ = partialPathFor(destination_);
  fs::remove_all(partial_);
  fs::create_directories(partial_);
}

ArchiveWriter::~ArchiveWriter() {
  if (!committed_) {
    std::error_code ignored;
    open_.clear();
    fs::remove_all(partial_, ignored);
  }
}

void ArchiveWriter::beginArray(const std::string& name, const std::string& dtype, const std::vector<int64_t>& shape) {
  if (name.empty() || name.find_first_of("/\\. ") != std::string::npos) throw std::invalid_argument("bad array name " + name);
  if (arrays_.contains(name)) throw std::logic_error("ArchiveWriter: array " + name + " written twice");
  std::string header = npyHeader(dtype, shape);
  auto stream = std::make_unique<Stream>();
  stream->out.open(partial_ / (name + ".npy"), std::ios::binary | std::ios::trunc);
  if (!stream->out) throw std::runtime_error("cannot write " + (partial_ / (name + ".npy")).string());
  stream->out.write(header.data(), std::streamsize(header.size()));
  stream->crc = crc32Update(0, header.data(), header.size());
  stream->expected = shapeBytes(shape, dtype);
  json entry;
  entry["file"] = name + ".npy";
  entry["dtype"] = dtype;
  entry["shape"] = shape;
  entry["data_offset"] = header.size();
  entry["data_bytes"] = stream->expected;
  arrays_[name] = entry;
  open_[name] = std::move(stream);
}

void ArchiveWriter::append(const std::string& name, const void* data, size_t bytes) {
  auto it = open_.find(name);
  if (it == open_.end()) throw std::logic_error("ArchiveWriter: array " + name + " is not open");
  Stream& s = *it->second;
  if (s.written + bytes > s.expected) throw std::logic_error("ArchiveWriter: more data than the shape of " + name);
  s.out.write(static_cast<const char*>(data), std::streamsize(bytes));
  s.crc = crc32Update(s.crc, data, bytes);
  s.written += bytes;
}

void ArchiveWriter::endArray(const std::string& name) {
  auto it = open_.find(name);
  if (it == open_.end()) throw std::logic_error("ArchiveWriter: array " + name + " is not open");
  Stream& s = *it->second;
  if (s.written != s.expected) throw std::logic_error("ArchiveWriter: array " + name + " incomplete");
  s.out.flush();
  if (!s.out) throw std::runtime_error("write failed: " + (partial_ / (name + ".npy")).string());
  s.out.close();
  arrays_[name]["crc32"] = s.crc;
  open_.erase(it);
}

void ArchiveWriter::addArray(const std::string& name, const NpyArray& array) {
  if (array.bytes.size() != array.count() * dtypeSize(array.dtype))
    throw std::invalid_argument("array " + name + ": byte size does not match its shape");
  beginArray(name, array.dtype, array.shape);
  append(name, array.bytes.data(), array.bytes.size());
  endArray(name);
}

void ArchiveWriter::commit(json header) {
  if (!open_.empty()) throw std::logic_error("ArchiveWriter: array " + open_.begin()->first + " still open");
  header["format"] = kArchiveFormat;
  header["format_version"] = kArchiveVersion;
  header["arrays"] = arrays_;
  {
    std::ofstream out(partial_ / "header.json", std::ios::trunc);
    out << header.dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write header of " + destination_.string());
  }
  std::error_code error;
  fs::path old;
  if (fs::exists(destination_)) {  // replace an earlier file: move it aside first
    old = partialPathFor(destination_);
    fs::rename(destination_, old, error);
    if (error) throw std::runtime_error("cannot replace " + destination_.string());
  }
  commitPartial(partial_, destination_);
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, error);
}

// ---- reader ----

static std::string readNpyHeaderText(std::ifstream& in, uint64_t& dataOffset) {
  char magic[10];
  in.read(magic, 10);
  if (!in || std::memcmp(magic, "\x93NUMPY", 6) != 0) return {};
  size_t len;
  size_t prefix;
  if (magic[6] == 1) {
    len = size_t(uint8_t(magic[8])) | (size_t(uint8_t(magic[9])) << 8);
    prefix = 10;
  } else {
    char more[2];
    in.read(more, 2);
    len = size_t(uint8_t(magic[8])) | (size_t(uint8_t(magic[9])) << 8) | (size_t(uint8_t(more[0])) << 16) |
          (size_t(uint8_t(more[1])) << 24);
    prefix = 12;
  }
  std::string text(len, '\0');
  in.read(text.data(), std::streamsize(len));
  if (!in) return {};
  dataOffset = prefix + len;
  return text;
}

ArchiveReader::ArchiveReader(fs::path path) : path_(std::move(path)) {
  fs::path headerPath = path_ / "header.json";
  if (!fs::is_directory(path_)) throw InputError(path_.string() + ": not a dome BTF file (expected a folder with header.json)");
  if (!fs::exists(headerPath)) throw InputError(path_.string() + ": header.json is missing");
  try {
    header_ = json::parse(readFile(headerPath));
  } catch (const json::exception& e) {
    throw InputError(headerPath.string() + ": corrupt header (" + e.what() + ")");
  }
  if (!header_.is_object() || header_.value("format", "") != kArchiveFormat)
    throw InputError(headerPath.string() + ": not a dome BTF header (key 'format' is not \"dome-btf\")");
  if (!header_.contains("format_version") || !header_["format_version"].is_number_integer())
    throw InputError(headerPath.string() + ": key 'format_version' missing");
  // Compared as the integer it is: get<int>() wrapped 2^32 + 1 to version 1.
  const json& version = header_["format_version"];
  if (version != kArchiveVersion)
    throw InputError(headerPath.string() + ": format_version " + version.dump() +
                     " is not supported (this build reads version " + std::to_string(kArchiveVersion) + ")");
  if (!header_.contains("arrays") || !header_["arrays"].is_object())
    throw InputError(headerPath.string() + ": key 'arrays' missing");
  try {
    for (auto& [name, entry] : header_["arrays"].items()) {
      ArrayInfo info;
      info.file = entry.at("file").get<std::string>();
      info.dtype = entry.at("dtype").get<std::string>();
      const std::string where = headerPath.string() + ": array '" + name + "'";
      const json& shape = entry.at("shape");
      if (!shape.is_array()) throw InputError(where + ": key 'shape' must be an array");
      for (const json& s : shape) info.shape.push_back(headerCount<int64_t>(s, where, "shape"));
      info.dataOffset = headerCount<uint64_t>(entry.at("data_offset"), where, "data_offset");
      info.dataBytes = headerCount<uint64_t>(entry.at("data_bytes"), where, "data_bytes");
      info.crc32 = headerCount<uint32_t>(entry.at("crc32"), where, "crc32");
      if (info.file.find('/') != std::string::npos) throw InputError(headerPath.string() + ": array file outside the folder");
      if (shapeBytes(info.shape, info.dtype) != info.dataBytes)
        throw InputError(headerPath.string() + ": array '" + name + "' size does not match its shape");
      fs::path file = path_ / info.file;
      if (!fs::exists(file)) throw InputError(file.string() + ": missing");
      uint64_t size = fs::file_size(file);
      if (size != info.dataOffset + info.dataBytes)
        throw InputError(file.string() + ": " + std::to_string(size) + " bytes, expected " +
                         std::to_string(info.dataOffset + info.dataBytes) + " (truncated or corrupt file)");
      std::ifstream in(file, std::ios::binary);
      uint64_t offset = 0;
      std::string text = readNpyHeaderText(in, offset);
      if (text.empty() || offset != info.dataOffset || text != npyHeader(info.dtype, info.shape).substr(10))
        throw InputError(file.string() + ": .npy header does not match header.json (corrupt file)");
      arrays_[name] = info;
    }
  } catch (const json::exception& e) {
    throw InputError(headerPath.string() + ": bad array entry (" + e.what() + ")");
  } catch (const std::invalid_argument& e) {
    throw InputError(headerPath.string() + ": " + e.what());
  }
}

const ArrayInfo& ArchiveReader::info(const std::string& name) const {
  auto it = arrays_.find(name);
  if (it == arrays_.end()) throw InputError(path_.string() + ": array '" + name + "' missing");
  return it->second;
}

std::vector<std::string> ArchiveReader::names() const {
  std::vector<std::string> out;
  for (const auto& [name, info] : arrays_) out.push_back(name);
  return out;
}

void ArchiveReader::verify(const std::string& name) const {
  const ArrayInfo& a = info(name);
  fs::path file = path_ / a.file;
  std::ifstream in(file, std::ios::binary);
  std::vector<char> buffer(1 << 22);
  uint32_t crc = 0;
  uint64_t total = 0;
  while (in) {
    in.read(buffer.data(), std::streamsize(buffer.size()));
    std::streamsize n = in.gcount();
    if (n <= 0) break;
    crc = crc32Update(crc, buffer.data(), size_t(n));
    total += uint64_t(n);
  }
  if (total != a.dataOffset + a.dataBytes) throw InputError(file.string() + ": truncated");
  if (crc != a.crc32) throw InputError(file.string() + ": checksum mismatch (corrupt file)");
}

void ArchiveReader::verifyAll() const {
  for (const auto& [name, info] : arrays_) verify(name);
}

NpyArray ArchiveReader::read(const std::string& name, bool verifyChecksum) const {
  const ArrayInfo& a = info(name);
  NpyArray array;
  array.dtype = a.dtype;
  array.shape = a.shape;
  array.bytes.resize(a.dataBytes);
  fs::path file = path_ / a.file;
  std::ifstream in(file, std::ios::binary);
  std::string prefix(a.dataOffset, '\0');
  in.read(prefix.data(), std::streamsize(prefix.size()));
  in.read(reinterpret_cast<char*>(array.bytes.data()), std::streamsize(array.bytes.size()));
  if (!in) throw InputError(file.string() + ": truncated");
  if (verifyChecksum) {
    uint32_t crc = crc32Update(crc32Update(0, prefix.data(), prefix.size()), array.bytes.data(), array.bytes.size());
    if (crc != a.crc32) throw InputError(file.string() + ": checksum mismatch (corrupt file)");
  }
  return array;
}

void ArchiveReader::readRows(const std::string& name, uint64_t first, uint64_t count, void* out) const {
  const ArrayInfo& a = info(name);
  if (a.shape.empty()) throw std::invalid_argument("readRows on a scalar array");
  uint64_t rowBytes = a.dataBytes / std::max<uint64_t>(1, uint64_t(a.shape[0]));
  if (first + count > uint64_t(a.shape[0])) throw std::out_of_range("readRows: rows out of range in " + name);
  fs::path file = path_ / a.file;
  std::ifstream in(file, std::ios::binary);
  in.seekg(std::streamoff(a.dataOffset + first * rowBytes));
  in.read(static_cast<char*>(out), std::streamsize(count * rowBytes));
  if (!in) throw InputError(file.string() + ": truncated");
}

}  // namespace dome::btf
