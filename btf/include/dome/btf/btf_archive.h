// The container under every BTF file: a folder holding header.json and one
// NumPy .npy file (format 1.0, little-endian, C order) per array, each with
// its CRC-32 (zlib's) and size in the header, so Python reads it with numpy
// alone and a truncated or corrupted array is refused. Arrays are written in
// streamed pieces and read by ranges of their first axis, so a BTF larger
// than memory can be processed texel chunk by texel chunk.
#pragma once
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace dome::btf {

constexpr const char* kArchiveFormat = "dome-btf";
constexpr int kArchiveVersion = 1;

// dtype as numpy spells it: "<f2", "<f4", "<f8", "|u1", "<u2", "<i4", "<u4".
size_t dtypeSize(const std::string& dtype);

struct NpyArray {
  std::string dtype = "<f4";
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;

  size_t count() const;
  static NpyArray fromFloats(std::vector<int64_t> shape, const float* data);
  static NpyArray fromHalfs(std::vector<int64_t> shape, const uint16_t* data);
  static NpyArray fromInts(std::vector<int64_t> shape, const int32_t* data);
  static NpyArray fromBytes(std::vector<int64_t> shape, const uint8_t* data);
  // Converting reads (any float dtype to float; integer dtypes to int32).
  std::vector<float> toFloats() const;
  std::vector<int32_t> toInts() const;
};

// The .npy header for an array (padded to a multiple of 64 bytes).
std::string npyHeader(const std::string& dtype, const std::vector<int64_t>& shape);

class ArchiveWriter {
 public:
  // Writes into a hidden partial folder beside `destination`; commit() renames it.
  explicit ArchiveWriter(std::filesystem::path destination);
  ~ArchiveWriter();  // removes the partial folder unless committed
  ArchiveWriter(const ArchiveWriter&) = delete;
  ArchiveWriter& operator=(const ArchiveWriter&) = delete;

  void addArray(const std::string& name, const NpyArray& array);
  // Streamed writing (several arrays may be open at once): exactly
  // count(shape) * dtypeSize bytes must be appended before endArray.
  void beginArray(const std::string& name, const std::string& dtype, const std::vector<int64_t>& shape);
  void append(const std::string& name, const void* data, size_t bytes);
  void endArray(const std::string& name);
  // `header` gets "format", "format_version" and "arrays" added.
  void commit(nlohmann::json header);

 private:
  std::filesystem::path destination_, partial_;
  nlohmann::json arrays_ = nlohmann::json::object();
  struct Stream {
    std::ofstream out;
    uint64_t expected = 0, written = 0;
    uint32_t crc = 0;
  };
  std::map<std::string, std::unique_ptr<Stream>> open_;
  bool committed_ = false;
};

struct ArrayInfo {
  std::string file, dtype;
  std::vector<int64_t> shape;
  uint64_t dataOffset = 0;  // bytes of .npy header before the data
  uint64_t dataBytes = 0;
  uint32_t crc32 = 0;
};

class ArchiveReader {
 public:
  // Reads and checks the header, and that every array file exists with the
  // size and .npy header the header promises (InputError otherwise).
  explicit ArchiveReader(std::filesystem::path path);
  const nlohmann::json& header() const { return header_; }
  const std::filesystem::path& path() const { return path_; }
  bool has(const std::string& name) const { return arrays_.count(name) != 0; }
  const ArrayInfo& info(const std::string& name) const;
  std::vector<std::string> names() const;
  // Recomputes the array's CRC-32 (streaming); InputError on mismatch.
  void verify(const std::string& name) const;
  void verifyAll() const;
  NpyArray read(const std::string& name, bool verifyChecksum = true) const;
  // Rows [first, first + count) of the array's first axis into `out`.
  void readRows(const std::string& name, uint64_t first, uint64_t count, void* out) const;

 private:
  std::filesystem::path path_;
  nlohmann::json header_;
  std::map<std::string, ArrayInfo> arrays_;
};

uint32_t crc32Update(uint32_t crc, const void* data, size_t bytes);

}  // namespace dome::btf
