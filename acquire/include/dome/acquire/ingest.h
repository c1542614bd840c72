// Import a folder of existing images into a capture folder. File names are
// matched by patterns: id patterns with {camera} and {light} placeholders
// ("cam{camera}/light{light}.png"), and the Bonn BTF database's angle names
// "tl{theta_l} pl{phi_l} tv{theta_v} pv{phi_v}" (degrees, integer or
// decimal), whose view and light directions are matched to the nearest rig
// camera and light as seen from the target. Images are read through
// OpenImageIO (JPEG, TIFF, PNG, EXR, camera raw) and written as linear EXR,
// or copied unchanged.
#pragma once
#include "dome/datasets/capture.h"

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dome::acquire {

struct BonnAngles {
  double thetaLight = 0, phiLight = 0, thetaView = 0, phiView = 0;  // degrees
};
// The angles of a Bonn-style name (the four fields anywhere in the file's
// stem, separated by spaces, underscores or nothing); nothing if it is not one.
std::optional<BonnAngles> parseBonnName(const std::string& fileName);
// Unit direction at polar angle theta from +z and azimuth phi (degrees).
Eigen::Vector3d directionFromAngles(double thetaDeg, double phiDeg);

// The point every camera looks at: least-squares closest point to the optical axes.
Eigen::Vector3d rigTarget(const Rig& rig);
// Unit directions from the target to each camera centre and each light (rig order).
std::vector<Eigen::Vector3d> cameraDirections(const Rig& rig, const Eigen::Vector3d& target);
std::vector<Eigen::Vector3d> lightDirections(const Rig& rig, const Eigen::Vector3d& target);

struct IngestOptions {
  // Id patterns, relative to the source folder; "{camera}" and "{light}" match
  // integers; "*" matches any text within a name. Empty: only Bonn names.
  std::vector<std::string> patterns;
  bool bonnNames = true;
  double toleranceDeg = 2.0;   // farthest a named direction may be from its camera or light
  std::optional<Eigen::Vector3d> target;  // default: rigTarget
  bool copy = false;           // copy files unchanged (all must share one extension) instead of writing EXR
  Encoding copyEncoding = Encoding::Srgb;
  bool quiet = true;
};

struct IngestMatch {
  std::filesystem::path file;  // relative to the source folder
  int camera = 0, light = 0;
  double viewErrorDeg = 0, lightErrorDeg = 0;  // Bonn names only
};

// Match every image file of `source` to a (camera, light) pair; InputError
// names the first file that fits no pattern, a direction that fits no camera
// or light, or two files claiming one pair.
std::vector<IngestMatch> matchIngestFolder(const std::filesystem::path& source, const Rig& rig, const IngestOptions& options);

struct IngestReport {
  std::vector<IngestMatch> matches;
  double worstViewErrorDeg = 0, worstLightErrorDeg = 0;
};
// Match, then write `out` (rig.json, images, manifest.json). The images must
// have the rig cameras' sizes.
IngestReport ingestFolder(const std::filesystem::path& source, const Rig& rig, const std::filesystem::path& out,
                          const IngestOptions& options);

// A Bonn dome rig sized for the source images (the first image's size; all
// must agree) with the given field of view.
Rig bonnRigForImages(const std::filesystem::path& source, double fovDeg, double radius = 1.0);

}  // namespace dome::acquire
