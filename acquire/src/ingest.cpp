#include "dome/acquire/ingest.h"

#include "dome/acquire/manifest.h"
#include "dome/acquire/sha256.h"
#include "dome/datasets/atomic_file.h"
#include "dome/datasets/dome_layout.h"
#include "dome/datasets/error.h"
#include "dome/datasets/progress.h"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <regex>
#include <set>

namespace fs = std::filesystem;

namespace dome::acquire {
namespace {

bool isImageFile(const fs::path& path) {
  static const std::set<std::string> known = {".jpg", ".jpeg", ".png", ".tif", ".tiff", ".exr", ".hdr", ".bmp",
                                              ".cr2", ".cr3", ".nef", ".arw", ".dng", ".raf", ".orf", ".rw2",
                                              ".pef", ".srw", ".crw", ".mrw", ".3fr", ".erf", ".kdc"};
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return known.count(ext) > 0;
}

std::string lowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

// "c{camera}/l{light}.png" -> a regex with two capture groups (and which is which).
struct IdPattern {
  std::string text;
  std::regex regex;
  int cameraGroup = 0, lightGroup = 0;
};

IdPattern compilePattern(const std::string& pattern) {
  IdPattern p;
  p.text = pattern;
  std::string re;
  int group = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    char ch = pattern[i];
    if (ch == '{') {
      size_t close = pattern.find('}', i);
      if (close == std::string::npos) throw InputError("pattern \"" + pattern + "\": '{' without '}'");
      std::string name = pattern.substr(i + 1, close - i - 1);
      name = name.substr(0, name.find(':'));  // "{camera:03}" is accepted too
      if (name == "camera")
        p.cameraGroup = ++group;
      else if (name == "light")
        p.lightGroup = ++group;
      else
        throw InputError("pattern \"" + pattern + "\": unknown placeholder {" + name + "} (use {camera} and {light})");
      re += "([0-9]+)";
      i = close;
    } else if (ch == '*') {
      re += "[^/]*";
    } else if (std::string("\\^$.|?+()[]").find(ch) != std::string::npos) {
      re += '\\';
      re += ch;
    } else {
      re += ch;
    }
  }
  if (!p.cameraGroup || !p.lightGroup) throw InputError("pattern \"" + pattern + "\": needs both {camera} and {light}");
  p.regex = std::regex(re, std::regex::icase);
  return p;
}

int nearest(const std::vector<Eigen::Vector3d>& directions, const Eigen::Vector3d& d, double* angleDeg) {
  int best = -1;
  double bestDot = -2;
  for (size_t i = 0; i < directions.size(); ++i)
    if (double dot = directions[i].dot(d); dot > bestDot) {
      bestDot = dot;
      best = int(i);
    }
  *angleDeg = std::acos(std::clamp(bestDot, -1.0, 1.0)) * 180.0 / M_PI;
  return best;
}

std::string isoTimeNow() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

std::string angleText(double theta, double phi) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "(theta %.2f, phi %.2f)", theta, phi);
  return buffer;
}

}  // namespace

std::optional<BonnAngles> parseBonnName(const std::string& fileName) {
  static const std::regex bonn(
      R"(tl\s*([0-9]+(?:\.[0-9]*)?)[\s_-]*pl\s*([0-9]+(?:\.[0-9]*)?)[\s_-]*tv\s*([0-9]+(?:\.[0-9]*)?)[\s_-]*pv\s*([0-9]+(?:\.[0-9]*)?))",
      std::regex::icase);
  // Only a known image extension is dropped: "tl07.5 pl000 tv060 pv015" has none.
  fs::path name = fs::path(fileName).filename();
  std::string stem = isImageFile(name) ? name.stem().string() : name.string();
  std::smatch m;
  if (!std::regex_search(stem, m, bonn)) return std::nullopt;
  return BonnAngles{std::stod(m[1]), std::stod(m[2]), std::stod(m[3]), std::stod(m[4])};
}

Eigen::Vector3d directionFromAngles(double thetaDeg, double phiDeg) {
  double t = thetaDeg * M_PI / 180.0, p = phiDeg * M_PI / 180.0;
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

Eigen::Vector3d rigTarget(const Rig& rig) {
  // Minimise the summed squared distance to every optical axis:
  // sum (I - v v^T) (x - c) = 0.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Camera& c : rig.cameras) {
    Eigen::Vector3d v = c.viewDirection().normalized();
    Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - v * v.transpose();
    A += P;
    b += P * c.center();
  }
  auto solver = A.colPivHouseholderQr();
  if (rig.cameras.size() < 2 || solver.rank() < 3) return Eigen::Vector3d::Zero();
  return solver.solve(b);
}

std::vector<Eigen::Vector3d> cameraDirections(const Rig& rig, const Eigen::Vector3d& target) {
  std::vector<Eigen::Vector3d> out;
  for (const Camera& c : rig.cameras) out.push_back((c.center() - target).normalized());
  return out;
}

std::vector<Eigen::Vector3d> lightDirections(const Rig& rig, const Eigen::Vector3d& target) {
  std::vector<Eigen::Vector3d> out;
  for (const Light& l : rig.lights)
    out.push_back(l.type == Light::Type::Point ? Eigen::Vector3d((l.position - target).normalized()) : l.direction);
  return out;
}

std::vector<IngestMatch> matchIngestFolder(const fs::path& source, const Rig& rig, const IngestOptions& options) {
  if (!fs::is_directory(source)) throw InputError(source.string() + ": no such folder");
  std::vector<IdPattern> patterns;
  for (const std::string& p : options.patterns) patterns.push_back(compilePattern(p));
  Eigen::Vector3d target = options.target ? *options.target : rigTarget(rig);
  std::vector<Eigen::Vector3d> views = cameraDirections(rig, target), lights = lightDirections(rig, target);

  std::vector<fs::path> files;
  for (const auto& item : fs::recursive_directory_iterator(source)) {
    if (!item.is_regular_file() || item.path().filename().string()[0] == '.' || !isImageFile(item.path())) continue;
    files.push_back(fs::relative(item.path(), source));
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(source.string() + ": no image files");

  std::vector<IngestMatch> matches;
  std::map<std::pair<int, int>, fs::path> claimed;
  for (const fs::path& file : files) {
    std::string name = file.generic_string();
    IngestMatch match;
    match.file = file;
    bool found = false;
    for (const IdPattern& p : patterns) {
      std::smatch m;
      if (!std::regex_match(name, m, p.regex)) continue;
      match.camera = std::stoi(m[size_t(p.cameraGroup)]);
      match.light = std::stoi(m[size_t(p.lightGroup)]);
      if (rig.cameraIndex(match.camera) < 0)
        throw InputError(name + ": names camera " + std::to_string(match.camera) + ", which the rig does not have");
      if (rig.lightIndex(match.light) < 0)
        throw InputError(name + ": names light " + std::to_string(match.light) + ", which the rig does not have");
      found = true;
      break;
    }
    if (!found && options.bonnNames)
      if (auto angles = parseBonnName(name)) {
        double viewError = 0, lightError = 0;
        int camera = nearest(views, directionFromAngles(angles->thetaView, angles->phiView), &viewError);
        int light = nearest(lights, directionFromAngles(angles->thetaLight, angles->phiLight), &lightError);
        if (camera < 0 || viewError > options.toleranceDeg)
          throw InputError(name + ": view direction " + angleText(angles->thetaView, angles->phiView) + " is " +
                           std::to_string(viewError) + " degrees from the nearest camera (tolerance " +
                           std::to_string(options.toleranceDeg) + ")");
        if (light < 0 || lightError > options.toleranceDeg)
          throw InputError(name + ": light direction " + angleText(angles->thetaLight, angles->phiLight) + " is " +
                           std::to_string(lightError) + " degrees from the nearest light (tolerance " +
                           std::to_string(options.toleranceDeg) + ")");
        match.camera = rig.cameras[size_t(camera)].id;
        match.light = rig.lights[size_t(light)].id;
        match.viewErrorDeg = viewError;
        match.lightErrorDeg = lightError;
        found = true;
      }
    if (!found) {
      std::string expected;
      for (const IdPattern& p : patterns) expected += (expected.empty() ? "" : ", ") + p.text;
      if (options.bonnNames) expected += std::string(expected.empty() ? "" : ", ") + "tl{theta_l} pl{phi_l} tv{theta_v} pv{phi_v}";
      throw InputError((source / file).string() + ": name fits no pattern (" + expected + ")");
    }
    auto [it, fresh] = claimed.emplace(std::make_pair(match.camera, match.light), file);
    if (!fresh)
      throw InputError(name + " and " + it->second.generic_string() + " both give camera " + std::to_string(match.camera) +
                       " under light " + std::to_string(match.light));
    matches.push_back(match);
  }
  return matches;
}

Rig bonnRigForImages(const fs::path& source, double fovDeg, double radius) {
  std::optional<std::pair<int, int>> size;
  for (const auto& item : fs::recursive_directory_iterator(source)) {
    if (!item.is_regular_file() || !isImageFile(item.path())) continue;
    size = readImageSize(item.path());
    break;
  }
  if (!size) throw InputError(source.string() + ": no image files");
  if (!(fovDeg > 0 && fovDeg < 180)) throw InputError("field of view must be in (0, 180) degrees");
  DomeRigSpec spec;
  spec.width = size->first;
  spec.height = size->second;
  spec.radius = radius;
  spec.focalPx = (spec.width / 2.0) / std::tan(fovDeg * M_PI / 360.0);
  spec.name = "bonn-ingest";
  return buildDomeRig(spec);
}

IngestReport ingestFolder(const fs::path& source, const Rig& inputRig, const fs::path& out, const IngestOptions& options) {
  IngestReport report;
  report.matches = matchIngestFolder(source, inputRig, options);
  Rig rig = inputRig;
  std::string extension = ".exr";
  if (options.copy) {
    extension = lowerExtension(report.matches.front().file);
    for (const IngestMatch& m : report.matches)
      if (lowerExtension(m.file) != extension)
        throw InputError((source / m.file).string() + ": --copy needs one file type, but found " + extension + " and " +
                         lowerExtension(m.file));
    rig.images.encoding = options.copyEncoding;
  } else {
    rig.images.encoding = Encoding::Linear;
  }
  rig.images.pattern = "images/c{camera:03}/l{light:03}" + extension;
  rig.images.scale = 1.0;
  for (const IngestMatch& m : report.matches) {
    report.worstViewErrorDeg = std::max(report.worstViewErrorDeg, m.viewErrorDeg);
    report.worstLightErrorDeg = std::max(report.worstLightErrorDeg, m.lightErrorDeg);
    auto [w, h] = readImageSize(source / m.file);
    const Camera& c = rig.camera(m.camera);
    if (w != c.width || h != c.height)
      throw InputError((source / m.file).string() + ": image is " + std::to_string(w) + "x" + std::to_string(h) +
                       " but camera " + std::to_string(c.id) + " is " + std::to_string(c.width) + "x" +
                       std::to_string(c.height));
  }
  writeRig(out, rig, nlohmann::json{{"ingest", {{"source", fs::absolute(source).string()}}}});
  Capture capture{out, rig};
  Manifest manifest(out);
  ProgressBar bar("ingest", report.matches.size(), options.quiet);
  std::vector<ManifestEntry> entries(report.matches.size());
#pragma omp parallel for schedule(dynamic)
  for (size_t i = 0; i < report.matches.size(); ++i) {
    const IngestMatch& m = report.matches[i];
    fs::path destination = capture.imagePath(m.camera, m.light);
    fs::create_directories(destination.parent_path());
    if (options.copy) {
      writeFileAtomically(destination, readFile(source / m.file));
    } else {
      writeExr(destination, readImage(source / m.file, ImageTransfer::FromFile), ExrOptions{false, "zip"});
    }
    std::string bytes = readFile(destination);
    ManifestEntry& e = entries[i];
    e.camera = m.camera;
    e.light = m.light;
    e.file = fs::relative(destination, out).generic_string();
    e.sha256 = sha256Hex(bytes);
    e.bytes = bytes.size();
    e.serial = "ingest";
    e.time = isoTimeNow();
    e.settings = {{"source", m.file.generic_string()}};
    bar.advance();
  }
  for (const ManifestEntry& e : entries) manifest.record(e);
  manifest.compact();
  bar.finish();
  return report;
}

}  // namespace dome::acquire
