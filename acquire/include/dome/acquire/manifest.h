// The capture journal: manifest.json (optional in the capture format) lists
// every image taken with its checksum, time, exposure settings and camera
// serial. While a run goes on, each image is appended to manifest.journal (one
// JSON object a line, flushed and synced) right after the image is renamed
// into place; manifest.json is rewritten atomically from time to time and at
// the end. Opening a folder replays both, so an interrupted run knows exactly
// which pairs are done.
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json_fwd.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace dome::acquire {

struct ManifestEntry {
  int camera = 0, light = 0;
  std::string file;       // relative to the capture folder
  std::string sha256;
  uint64_t bytes = 0;
  std::string time;       // UTC, ISO 8601, when the image was committed
  std::string serial;     // the physical camera's serial number
  std::map<std::string, std::string> settings;  // exposure settings read from the camera
  bool recovered = false; // found complete on disk after an interruption, not in the journal
};

struct MissingPair {
  int camera = 0, light = 0;
  std::string reason;
};

class Manifest {
 public:
  // Load folder/manifest.json and replay folder/manifest.journal (a torn last
  // line is ignored). A folder without either gives an empty manifest.
  explicit Manifest(std::filesystem::path folder);
  ~Manifest();
  Manifest(const Manifest&) = delete;
  Manifest& operator=(const Manifest&) = delete;

  bool has(int camera, int light) const;
  std::vector<ManifestEntry> entries() const;  // sorted by (camera, light)
  size_t size() const;

  // Append to the journal and sync (thread-safe).
  void record(const ManifestEntry& entry);
  // Rewrite manifest.json atomically with the entries, the missing pairs and
  // the cameras that went down, then empty the journal.
  void compact(const std::vector<MissingPair>& missing = {}, const std::vector<int>& downCameras = {});

  const std::filesystem::path& folder() const { return folder_; }

 private:
  void insert(const ManifestEntry& entry);
  std::filesystem::path folder_;
  mutable std::mutex mutex_;
  std::map<std::pair<int, int>, ManifestEntry> entries_;
  std::vector<MissingPair> missing_;
  std::vector<int> down_;
  int journalFd_ = -1;
};

nlohmann::json jsonFromManifestEntry(const ManifestEntry& entry);
ManifestEntry manifestEntryFromJson(const nlohmann::json& json, const std::string& where);

// Checks a capture folder against its manifest: every entry's file exists and
// has its checksum, no pair is listed twice, and every image file present is
// listed. Problems are returned one a line (empty: all good).
struct ManifestCheck {
  size_t entries = 0, imagesOnDisk = 0;
  std::vector<std::string> problems;
  bool ok() const { return problems.empty(); }
};
ManifestCheck checkManifest(const std::filesystem::path& folder);

}  // namespace dome::acquire
