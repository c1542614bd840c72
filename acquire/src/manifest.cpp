#include "dome/acquire/manifest.h"

#include "dome/acquire/sha256.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"
#include "dome/datasets/json_file.h"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <fstream>
#include <limits>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::acquire {

json jsonFromManifestEntry(const ManifestEntry& e) {
  json j{{"camera", e.camera}, {"light", e.light}, {"file", e.file},     {"sha256", e.sha256},
         {"bytes", e.bytes},   {"time", e.time},   {"serial", e.serial}, {"settings", e.settings}};
  if (e.recovered) j["recovered"] = true;
  return j;
}

namespace {

// nlohmann's get<int>() casts a float (1e300: undefined behaviour) and wraps
// a large integer (2^32 + 1 read as camera 1); ids and sizes are whole
// numbers in their type's range or the entry is refused.
template <class Int>
Int wholeNumberKey(const json& j, const char* key, const std::string& where) {
  const json& v = j.at(key);
  bool fits = false;
  if (v.is_number_unsigned()) {
    fits = v.get<uint64_t>() <= uint64_t(std::numeric_limits<Int>::max());
  } else if (v.is_number_integer()) {
    const int64_t x = v.get<int64_t>();
    fits = x < 0 ? x >= int64_t(std::numeric_limits<Int>::min()) : uint64_t(x) <= uint64_t(std::numeric_limits<Int>::max());
  }
  if (!fits)
    throw InputError(where + ": bad image entry: key '" + key + "' must be a whole number from " +
                     std::to_string(std::numeric_limits<Int>::min()) + " to " +
                     std::to_string(std::numeric_limits<Int>::max()) + ", got " + v.dump());
  return v.is_number_unsigned() ? Int(v.get<uint64_t>()) : Int(v.get<int64_t>());
}

}  // namespace

ManifestEntry manifestEntryFromJson(const json& j, const std::string& where) {
  try {
    ManifestEntry e;
    e.camera = wholeNumberKey<int>(j, "camera", where);
    e.light = wholeNumberKey<int>(j, "light", where);
    e.file = j.at("file").get<std::string>();
    e.sha256 = j.at("sha256").get<std::string>();
    e.bytes = j.contains("bytes") ? wholeNumberKey<uint64_t>(j, "bytes", where) : 0;
    e.time = j.value("time", std::string());
    e.serial = j.value("serial", std::string());
    if (j.contains("settings")) e.settings = j.at("settings").get<std::map<std::string, std::string>>();
    e.recovered = j.value("recovered", false);
    return e;
  } catch (const json::exception& error) {
    throw InputError(where + ": bad image entry: " + error.what());
  }
}

Manifest::Manifest(fs::path folder) : folder_(std::move(folder)) {
  fs::path manifestFile = folder_ / "manifest.json";
  if (fs::exists(manifestFile)) {
    json j = readJsonFile(manifestFile);
    if (!j.is_object() || !j.contains("images") || !j["images"].is_array())
      throw InputError(manifestFile.string() + ": key 'images': missing or not an array");
    for (const json& entry : j["images"]) insert(manifestEntryFromJson(entry, manifestFile.string()));
  }
  fs::path journal = folder_ / "manifest.journal";
  if (fs::exists(journal)) {
    std::istringstream lines(readFile(journal));
    for (std::string line; std::getline(lines, line);) {
      if (line.empty()) continue;
      json j = json::parse(line, nullptr, false);
      if (j.is_discarded()) continue;  // torn by an interruption mid-write: that image is not committed
      insert(manifestEntryFromJson(j, journal.string()));
    }
  }
}

Manifest::~Manifest() {
  if (journalFd_ >= 0) ::close(journalFd_);
}

void Manifest::insert(const ManifestEntry& entry) { entries_[{entry.camera, entry.light}] = entry; }

bool Manifest::has(int camera, int light) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.count({camera, light}) > 0;
}

std::vector<ManifestEntry> Manifest::entries() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<ManifestEntry> out;
  for (const auto& [key, entry] : entries_) out.push_back(entry);
  return out;
}

size_t Manifest::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

void Manifest::record(const ManifestEntry& entry) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (journalFd_ < 0) {
    fs::create_directories(folder_);
    journalFd_ = ::open((folder_ / "manifest.journal").c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (journalFd_ < 0) throw std::runtime_error((folder_ / "manifest.journal").string() + ": cannot open");
  }
  std::string line = jsonFromManifestEntry(entry).dump() + "\n";
  // One write of the whole line (O_APPEND), then fsync: the entry is durable
  // before the run counts the pair as done.
  if (::write(journalFd_, line.data(), line.size()) != ssize_t(line.size()) || ::fsync(journalFd_) != 0)
    throw std::runtime_error((folder_ / "manifest.journal").string() + ": write failed");
  insert(entry);
}

void Manifest::compact(const std::vector<MissingPair>& missing, const std::vector<int>& downCameras) {
  std::lock_guard<std::mutex> lock(mutex_);
  json j{{"format", "dome-capture-manifest"}, {"version", 1}, {"images", json::array()}};
  for (const auto& [key, entry] : entries_) j["images"].push_back(jsonFromManifestEntry(entry));
  j["missing"] = json::array();
  for (const MissingPair& m : missing)
    j["missing"].push_back({{"camera", m.camera}, {"light", m.light}, {"reason", m.reason}});
  j["down_cameras"] = downCameras;
  writeFileDurably(folder_ / "manifest.json", j.dump(1) + "\n");  // before the journal it replaces goes
  // Everything in the journal is now in manifest.json (replaying it again would be harmless).
  if (journalFd_ >= 0) {
    ::close(journalFd_);
    journalFd_ = -1;
  }
  std::error_code ignored;
  fs::remove(folder_ / "manifest.journal", ignored);
}

ManifestCheck checkManifest(const fs::path& folder) {
  ManifestCheck check;
  std::vector<ManifestEntry> listed;
  auto add = [&](const json& j, const std::string& where) { listed.push_back(manifestEntryFromJson(j, where)); };
  fs::path manifestFile = folder / "manifest.json";
  std::set<std::pair<int, int>> inManifest;
  if (fs::exists(manifestFile)) {
    json j = json::parse(readFile(manifestFile), nullptr, false);
    if (j.is_discarded() || !j.contains("images")) {
      check.problems.push_back(manifestFile.string() + ": not a manifest");
      return check;
    }
    for (const json& e : j["images"]) add(e, manifestFile.string());
  }
  size_t fromManifest = listed.size();
  fs::path journal = folder / "manifest.journal";
  if (fs::exists(journal)) {
    std::istringstream lines(readFile(journal));
    for (std::string line; std::getline(lines, line);) {
      json j = json::parse(line, nullptr, false);
      if (!j.is_discarded()) add(j, journal.string());
    }
  }
  std::map<std::pair<int, int>, size_t> seen;
  std::set<fs::path> listedFiles;
  for (size_t i = 0; i < listed.size(); ++i) {
    const ManifestEntry& e = listed[i];
    auto key = std::make_pair(e.camera, e.light);
    // A journal line repeating a manifest entry (interrupted compaction) is not a duplicate if it agrees.
    if (auto it = seen.find(key); it != seen.end()) {
      bool replay = it->second < fromManifest && i >= fromManifest && listed[it->second].sha256 == e.sha256;
      if (!replay)
        check.problems.push_back("camera " + std::to_string(e.camera) + " light " + std::to_string(e.light) +
                                 ": listed twice");
      continue;
    }
    seen[key] = i;
    fs::path path = folder / e.file;
    listedFiles.insert(fs::weakly_canonical(path));
    if (!fs::exists(path)) {
      check.problems.push_back(e.file + ": listed but missing");
      continue;
    }
    std::string bytes = readFile(path);
    if (bytes.size() != e.bytes)
      check.problems.push_back(e.file + ": " + std::to_string(bytes.size()) + " bytes, manifest says " +
                               std::to_string(e.bytes));
    else if (sha256Hex(bytes) != e.sha256)
      check.problems.push_back(e.file + ": checksum differs from the manifest");
  }
  check.entries = seen.size();
  if (fs::is_directory(folder / "images"))
    for (const auto& item : fs::recursive_directory_iterator(folder / "images")) {
      if (!item.is_regular_file()) continue;
      std::string name = item.path().filename().string();
      if (name.find(".partial-") != std::string::npos) {
        check.problems.push_back(item.path().string() + ": unfinished temporary file");
        continue;
      }
      ++check.imagesOnDisk;
      if (!listedFiles.count(fs::weakly_canonical(item.path())))
        check.problems.push_back(item.path().string() + ": image not in the manifest");
    }
  return check;
}

}  // namespace dome::acquire
