// BTF files (format "dome-btf", version 1; btf/README.md documents it): a
// folder `NAME.btf/` with header.json and .npy arrays (see btf_archive.h).
//   raw BTF:        values (N, V, L, 3) <f2, missing (N, V, L) |u1
//   compressed BTF: the codec's arrays (e.g. lpca_means, lpca_bases, ...)
// both with lights (L, 3) and views (V, 3) <f4 in the local frame.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/btf_archive.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <string>

namespace dome::btf {

// A BTF in one codec's compressed form: the codec's arrays and parameters.
struct CompressedBtf {
  std::string codec;  // "lpca", "pca", "perview", "fmf", "analytic"
  nlohmann::json params = nlohmann::json::object();
  int width = 0, height = 0;
  DirectionLayout lights, views;
  std::map<std::string, NpyArray> arrays;
  // The stored size: every array's bytes plus the direction tables.
  size_t sizeBytes() const;
};

// The header keys shared by raw and compressed files (quantity, frame, ...).
nlohmann::json btfHeaderBase(int width, int height, const DirectionLayout& lights, const DirectionLayout& views);

void writeBtf(const std::filesystem::path& path, const Btf& btf);
Btf readBtf(const std::filesystem::path& path);  // verifies every checksum
void writeCompressedBtf(const std::filesystem::path& path, const CompressedBtf& compressed);
CompressedBtf readCompressedBtf(const std::filesystem::path& path);
// "raw" or "compressed" (InputError if the file is neither).
std::string btfFileKind(const std::filesystem::path& path);

// Streaming a raw BTF texel range by texel range (values as half floats).
class BtfStreamWriter {
 public:
  // completed: the header's "completed" key (the missing entries were filled).
  BtfStreamWriter(std::filesystem::path path, int width, int height, DirectionLayout lights, DirectionLayout views,
                  bool completed = false);
  // Texels must come in order; `missing` may be null (nothing missing).
  void write(size_t texelCount, const uint16_t* values, const uint8_t* missing);
  void commit();  // all texels written

 private:
  ArchiveWriter writer_;
  nlohmann::json header_;
  size_t total_, done_ = 0, dimension_, entries_;
};

class BtfReader {
 public:
  explicit BtfReader(const std::filesystem::path& path);  // checks header and sizes, not checksums
  int width() const { return width_; }
  int height() const { return height_; }
  const DirectionLayout& lights() const { return lights_; }
  const DirectionLayout& views() const { return views_; }
  // The header's "completed" key (false when absent: files before it existed).
  bool completed() const { return completed_; }
  // A Btf of the texel range [first, first + count) as a 1-row-high atlas
  // (width = count); its missing mask is empty when nothing is missing there.
  Btf readTexels(size_t first, size_t count) const;
  void verify() const { archive_.verifyAll(); }
  const ArchiveReader& archive() const { return archive_; }

 private:
  ArchiveReader archive_;
  int width_ = 0, height_ = 0;
  bool completed_ = false;
  DirectionLayout lights_, views_;
};

// A compressed BTF written in pieces, for texel arrays larger than memory:
// `fixed`'s arrays (the model) go in at once, per-texel arrays are streamed
// (as ArchiveWriter: exactly the promised bytes before endArray).
class CompressedStreamWriter {
 public:
  CompressedStreamWriter(std::filesystem::path path, const CompressedBtf& fixed);
  void beginArray(const std::string& name, const std::string& dtype, const std::vector<int64_t>& shape);
  void append(const std::string& name, const void* data, size_t bytes) { writer_.append(name, data, bytes); }
  void endArray(const std::string& name) { writer_.endArray(name); }
  void commit(const nlohmann::json& codecParams);  // all streamed arrays ended

 private:
  ArchiveWriter writer_;
  nlohmann::json header_;
  size_t bytes_ = 0;
};

// What `dome-btf info` prints.
nlohmann::json btfFileInfo(const std::filesystem::path& path, bool verify);

}  // namespace dome::btf
