// dome-acquire: detect and configure cameras, plan and run a dome capture
// (libgphoto2 or the virtual dome), verify its manifest, ingest image
// folders, fit colour corrections and correct captures to linear EXR.
#include "dome/acquire/capture_run.h"
#include "dome/acquire/colour_fit.h"
#include "dome/acquire/correction.h"
#include "dome/acquire/gphoto2_camera.h"
#include "dome/acquire/ingest.h"
#include "dome/acquire/manifest.h"
#include "dome/acquire/virtual_dome.h"
#include "dome/cli/tool.h"
#include "dome/datasets/error.h"
#include "dome/datasets/progress.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <set>
#include <thread>

namespace fs = std::filesystem;
using nlohmann::json;
using namespace dome;
using namespace dome::acquire;

namespace {

// Options shared by `capture --correct`, `correct` and `fit-colour`.
struct CorrectionOptions {
  std::string linearise = "auto";  // auto, srgb, none, curve
  std::string response;            // curve file
  std::string dark;                // folder of dark frames
  std::string colour;              // colour.json
  bool noUndistort = false;
  bool noExposure = false;
  std::string compression = "none";  // fastest; see README for the trade-off
};

void addCorrectionOptions(CLI::App* app, CorrectionOptions& o, bool withColour) {
  app->add_option("--linearise", o.linearise, "Transfer curve to undo: auto (from the capture's encoding), srgb, none, curve")
      ->check(CLI::IsMember({"auto", "srgb", "none", "curve"}));
  app->add_option("--response", o.response, "Measured response curve (JSON, see README) for --linearise curve");
  app->add_option("--dark", o.dark, "Folder of linear dark frames: c{camera:03}.exr per camera, or dark.exr for all");
  if (withColour) {
    app->add_option("--colour", o.colour, "Colour calibration from fit-colour (colour.json); absent: no colour correction");
    app->add_flag("--no-undistort", o.noUndistort, "Keep the lens distortion");
    app->add_flag("--no-exposure", o.noExposure, "Do not normalise by the exposure recorded in the manifest");
    app->add_option("--exr-compression", o.compression, "EXR compression: none, rle, zips, zip, piz, pxr24, b44, dwaa");
  }
}

// Corrections for the rig's cameras (or only those in `cameras`, when given).
std::map<int, CameraCorrection> buildCorrections(const Rig& rig, const CorrectionOptions& o,
                                                 const std::set<int>* cameras = nullptr) {
  Linearisation lin = Linearisation::None;
  std::string mode = o.linearise == "auto" ? (rig.images.encoding == Encoding::Srgb ? "srgb" : "none") : o.linearise;
  ResponseCurve curve;
  if (mode == "srgb") lin = Linearisation::Srgb;
  if (mode == "curve") {
    if (o.response.empty()) throw InputError("--linearise curve needs --response FILE");
    lin = Linearisation::Curve;
    curve = readResponseCurve(o.response);
  }
  std::map<int, ColourCorrection> colours;
  if (!o.colour.empty()) colours = readColourCalibration(o.colour);
  std::shared_ptr<const Image> sharedDark;
  if (!o.dark.empty() && fs::exists(fs::path(o.dark) / "dark.exr"))
    sharedDark = std::make_shared<Image>(readImage(fs::path(o.dark) / "dark.exr", ImageTransfer::Linear));
  std::map<int, CameraCorrection> out;
  for (const Camera& c : rig.cameras) {
    if (cameras && !cameras->count(c.id)) continue;
    CameraCorrection k;
    k.camera = c;
    k.undistort = !o.noUndistort;
    k.linearisation = lin;
    k.curve = curve;
    if (!o.dark.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "c%03d.exr", c.id);
      fs::path own = fs::path(o.dark) / name;
      k.dark = fs::exists(own) ? std::make_shared<Image>(readImage(own, ImageTransfer::Linear)) : sharedDark;
      if (!k.dark) throw InputError(own.string() + ": no dark frame for camera " + std::to_string(c.id) + " (nor dark.exr)");
    }
    if (!o.colour.empty()) {
      auto it = colours.find(c.id);
      if (it == colours.end()) throw InputError(o.colour + ": no colour correction for camera " + std::to_string(c.id));
      k.colour = it->second;
    }
    k.colour.gains *= rig.images.scale;  // the capture's own radiance scale
    out[c.id] = k;
  }
  return out;
}

// The corrected capture's rig: no distortion left, linear EXR.
void writeCorrectedRig(const fs::path& out, Rig rig, const CorrectionOptions& o) {
  if (!o.noUndistort)
    for (Camera& c : rig.cameras) c.distortion = {0, 0, 0, 0, 0};
  rig.images = {"images/c{camera:03}/l{light:03}.exr", Encoding::Linear, 1.0};
  writeRig(out, rig, json{{"correction", {{"linearise", o.linearise}, {"dark", o.dark}, {"colour", o.colour},
                                          {"undistorted", !o.noUndistort}, {"exposure_normalised", !o.noExposure}}}});
}

void printJsonOrText(bool asJson, const json& j, const std::string& text) {
  if (asJson)
    std::cout << j.dump(2) << "\n";
  else
    std::cout << text;
}

struct CaptureCommand {
  std::string out, domeFile, virtualFolder;
  std::vector<std::string> faults;
  double virtualExposure = 0, virtualDownload = 0;
  CaptureRunOptions run;
  bool keepOnCard = false, noVerify = false;
  std::string correctOut;
  CorrectionOptions correction;
};

void addDomeSource(CLI::App* app, CaptureCommand& c) {
  auto* dome = app->add_option("--dome", c.domeFile, "Dome description (JSON, see README): real cameras through libgphoto2");
  auto* virt = app->add_option("--virtual", c.virtualFolder, "Simulate the dome: its cameras deliver this capture folder's images");
  dome->excludes(virt);
  app->add_option("--fault", c.faults, "Virtual dome fault camera:disconnect|timeout|corrupt:exposure[:seconds] (repeatable)");
  app->add_option("--virtual-exposure", c.virtualExposure, "Virtual dome: seconds from trigger to file");
  app->add_option("--virtual-download", c.virtualDownload, "Virtual dome: seconds per download");
  app->add_option("--lights", c.run.lights, "Only these light ids (default: all)");
}

struct DomeSetup {
  DomeDescription description;
  std::unique_ptr<VirtualDome> virtualDome;
  DeviceOpener opener;
};

DomeSetup setUpDome(const CaptureCommand& c) {
  DomeSetup s;
  if (!c.virtualFolder.empty()) {
    Capture source = readCapture(c.virtualFolder, {false});
    VirtualImageSource images = imageSourceFromCapture(source);
    s.description = virtualDomeDescription(source.rig, images.extension, source.rig.images.encoding);
    s.description.file = c.virtualFolder;
    VirtualDomeOptions options;
    options.exposureSeconds = c.virtualExposure;
    options.downloadSeconds = c.virtualDownload;
    for (const std::string& f : c.faults) options.faults.push_back(parseVirtualFault(f));
    s.description.timing = {0.0, c.virtualExposure, c.virtualDownload};
    s.virtualDome = std::make_unique<VirtualDome>(source.rig, images, options);
    VirtualDome* dome = s.virtualDome.get();
    s.opener = [dome](const DomeCameraEntry& e) { return dome->open(e.id); };
  } else if (!c.domeFile.empty()) {
    if (!c.faults.empty()) throw InputError("--fault is for the virtual dome only");
    s.description = readDomeDescription(c.domeFile);
    s.opener = [](const DomeCameraEntry& e) { return openDomeCamera(e); };
  } else {
    throw InputError("give --dome FILE (real cameras) or --virtual FOLDER (simulation)");
  }
  return s;
}

std::string formatSeconds(double s) {
  char buffer[64];
  if (s < 120)
    std::snprintf(buffer, sizeof buffer, "%.1f s", s);
  else
    std::snprintf(buffer, sizeof buffer, "%dh %02dm %02ds", int(s / 3600), int(s / 60) % 60, int(s) % 60);
  return buffer;
}

void runPlan(const CaptureCommand& c, bool asJson) {
  DomeSetup s = setUpDome(c);
  std::unique_ptr<Manifest> done;
  if (!c.out.empty() && fs::exists(fs::path(c.out) / "rig.json")) done = std::make_unique<Manifest>(c.out);
  CapturePlan plan = planCapture(s.description, done.get(), c.run.lights);
  json j{{"pairs", plan.totalPairs}, {"done", plan.donePairs}, {"remaining", plan.remainingPairs},
         {"expected_seconds", plan.expectedSeconds}, {"problems", plan.problems}, {"rounds", json::array()}};
  std::string text = "pairs: " + std::to_string(plan.totalPairs) + " (" + std::to_string(plan.donePairs) +
                     " already captured, " + std::to_string(plan.remainingPairs) + " to take)\n";
  text += "expected time: " + formatSeconds(plan.expectedSeconds) + " (per light: arm " +
          std::to_string(s.description.timing.arm) + " s + exposure " + std::to_string(s.description.timing.exposure) +
          " s + download " + std::to_string(s.description.timing.download) + " s)\norder:\n";
  for (size_t i = 0; i < plan.rounds.size(); ++i) {
    const CapturePlanRound& r = plan.rounds[i];
    j["rounds"].push_back({{"light", r.light}, {"flash_camera", r.flashCamera}, {"cameras", r.cameras}});
    text += "  " + std::to_string(i + 1) + ". light " + std::to_string(r.light) + " (flash of camera " +
            std::to_string(r.flashCamera) + "): " + std::to_string(r.cameras.size()) + " cameras\n";
  }
  for (const std::string& p : plan.problems) text += "problem: " + p + "\n";
  printJsonOrText(asJson, j, text);
}

void runCaptureCommand(CaptureCommand& c, const cli::CommonOptions& common) {
  DomeSetup s = setUpDome(c);
  c.run.quiet = common.quiet;
  c.run.deleteFromCard = !c.keepOnCard;
  c.run.verifyImages = !c.noVerify;
  c.run.onMessage = [quiet = common.quiet](const std::string& m) {
    if (!quiet) std::fprintf(stderr, "\ndome-acquire: %s\n", m.c_str());
  };
  std::unique_ptr<CorrectionPool> pool;
  if (!c.correctOut.empty()) {
    // Correction runs beside the capture, fed image by image.
    Rig rig = captureRig(s.description);
    int threads = common.threads > 0 ? common.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    pool = std::make_unique<CorrectionPool>(buildCorrections(rig, c.correction), threads, 64, c.correction.compression);
    writeCorrectedRig(c.correctOut, rig, c.correction);
    bool exposure = !c.correction.noExposure;
    fs::path out = c.correctOut;
    c.run.onImage = [&pool, exposure, out, pattern = rig.images.pattern](const CapturedImage& image) {
      fs::path target = out / expandImagePattern("images/c{camera:03}/l{light:03}.exr", image.camera, image.light);
      pool->submit({image.camera, image.light, image.path, target, exposure ? exposureFromSettings(image.entry.settings) : 1.0});
    };
  }
  CaptureReport report = runCapture(s.description, s.opener, c.out, c.run);
  if (pool) pool->finish();
  json j{{"planned", report.planned}, {"already_done", report.alreadyDone}, {"recovered", report.recovered},
         {"captured", report.captured}, {"interrupted", report.interrupted}, {"seconds", report.seconds},
         {"missing", json::array()}, {"down_cameras", json::object()}};
  for (const MissingPair& m : report.missing) j["missing"].push_back({{"camera", m.camera}, {"light", m.light}, {"reason", m.reason}});
  for (const auto& [id, why] : report.downCameras) j["down_cameras"][std::to_string(id)] = why;
  std::string text = "captured " + std::to_string(report.captured) + " pairs in " + formatSeconds(report.seconds) + " (" +
                     std::to_string(report.alreadyDone) + " already done, " + std::to_string(report.recovered) +
                     " recovered), " + std::to_string(report.missing.size()) + " missing\n";
  for (const auto& [id, why] : report.downCameras) text += "camera " + std::to_string(id) + " down: " + why + "\n";
  for (const MissingPair& m : report.missing)
    text += "missing: camera " + std::to_string(m.camera) + " light " + std::to_string(m.light) + ": " + m.reason + "\n";
  printJsonOrText(common.json, j, text);
  if (!report.missing.empty()) throw std::runtime_error(std::to_string(report.missing.size()) + " pairs missing (run again to resume)");
}

}  // namespace

int runAcquireTool(int argc, char** argv) {
  CLI::App app{"dome-acquire: capture with a camera dome (libgphoto2 or simulated), ingest, low-level correction",
               "dome-acquire"};
  cli::configureApp(app);
  app.require_subcommand(1);
  cli::CommonOptions common;
  cli::addQuietOption(app, common);
  cli::addJsonOption(app, common);
  cli::addThreadsOption(app, common);

  // detect
  bool serials = false;
  auto* detect = app.add_subcommand("detect", "List the cameras libgphoto2 finds");
  detect->add_flag("--serials", serials, "Open each camera to read its serial number");
  detect->callback([&] {
    json j = json::array();
    std::string text;
    for (const DetectedCamera& d : detectCameras()) {
      std::string serial;
      if (serials) {
        auto device = openGphoto2Camera(d.model, d.port);
        try {
          device->connect();
          serial = device->serial();
        } catch (const DeviceError& e) {
          serial = std::string("(") + e.what() + ")";
        }
      }
      j.push_back({{"model", d.model}, {"port", d.port}, {"serial", serial}});
      text += d.port + "\t" + d.model + (serials ? "\t" + serial : "") + "\n";
    }
    if (j.empty()) text = "no cameras found (libgphoto2 " + gphoto2Version() + ")\n";
    printJsonOrText(common.json, j, text);
  });

  // config
  std::string configModel, configPort;
  std::vector<std::string> configSet;
  auto* config = app.add_subcommand("config", "Show (and set) one camera's configuration widgets");
  config->add_option("--port", configPort, "libgphoto2 port, e.g. usb:001,004")->required();
  config->add_option("--model", configModel, "libgphoto2 model (default: as detected at the port)");
  config->add_option("--set", configSet, "name=value to set first (repeatable)");
  config->callback([&] {
    DomeCameraEntry entry;
    entry.port = configPort;
    entry.model = configModel;
    auto device = openDomeCamera(entry);
    device->connect();
    for (const std::string& kv : configSet) {
      size_t eq = kv.find('=');
      if (eq == std::string::npos) throw InputError("--set " + kv + ": expected name=value");
      if (!device->setConfig(kv.substr(0, eq), kv.substr(eq + 1)))
        throw InputError("--set " + kv + ": the camera has no widget '" + kv.substr(0, eq) + "'");
    }
    json j = json::array();
    std::string text;
    for (const ConfigEntry& e : device->listConfig()) {
      j.push_back({{"name", e.name}, {"label", e.label}, {"type", e.type}, {"value", e.value}, {"choices", e.choices},
                   {"read_only", e.readOnly}});
      text += e.name + " = " + e.value + (e.readOnly ? "  (read-only)" : "") + "\n";
    }
    printJsonOrText(common.json, j, text);
  });

  // plan and capture
  CaptureCommand planCommand, captureCommand;
  auto* plan = app.add_subcommand("plan", "Print the pairs, their order and the expected time of a capture; touches no camera");
  plan->add_option("out", planCommand.out, "Capture folder (an existing one counts its done pairs)");
  addDomeSource(plan, planCommand);
  plan->callback([&] { runPlan(planCommand, common.json); });

  auto* capture = app.add_subcommand("capture", "Capture every (camera, light) pair into a capture folder; resumes an interrupted run");
  capture->add_option("out", captureCommand.out, "Capture folder to write (or resume)")->required();
  addDomeSource(capture, captureCommand);
  capture->add_option("--retries", captureCommand.run.retries, "Retries per operation and per light's exposure");
  capture->add_option("--retry-delay", captureCommand.run.retryDelaySeconds, "Seconds before each reconnect");
  capture->add_option("--timeout", captureCommand.run.fileTimeoutSeconds, "Seconds to wait for a camera's new file");
  capture->add_flag("--keep-on-card", captureCommand.keepOnCard, "Do not delete images from the cameras after download");
  capture->add_flag("--no-verify", captureCommand.noVerify, "Do not decode downloads before committing them");
  capture->add_option("--stop-after", captureCommand.run.stopAfterPairs, "Stop as if killed after this many pairs (testing; 0: off)");
  capture->add_option("--correct", captureCommand.correctOut, "Also correct each image as it arrives into this capture folder");
  addCorrectionOptions(capture, captureCommand.correction, true);
  capture->callback([&] { runCaptureCommand(captureCommand, common); });

  // verify
  std::string verifyFolder;
  auto* verify = app.add_subcommand("verify", "Check a capture folder against its manifest (files, checksums, duplicates)");
  verify->add_option("folder", verifyFolder, "Capture folder")->required()->check(CLI::ExistingDirectory);
  verify->callback([&] {
    ManifestCheck check = checkManifest(verifyFolder);
    json j{{"entries", check.entries}, {"images_on_disk", check.imagesOnDisk}, {"problems", check.problems}};
    std::string text = std::to_string(check.entries) + " images in the manifest, " + std::to_string(check.imagesOnDisk) +
                       " on disk, " + std::to_string(check.problems.size()) + " problems\n";
    for (const std::string& p : check.problems) text += "problem: " + p + "\n";
    printJsonOrText(common.json, j, text);
    if (!check.ok()) throw InputError(verifyFolder + ": manifest does not check out");
  });

  // ingest
  std::string ingestSource, ingestOut, ingestRig, ingestEncoding = "srgb";
  bool ingestBonnRig = false, noBonnNames = false;
  double fovDeg = 40;
  IngestOptions ingestOptions;
  auto* ingest = app.add_subcommand("ingest", "Import a folder of images (id patterns or Bonn angle names) into a capture folder");
  ingest->add_option("source", ingestSource, "Folder of images")->required()->check(CLI::ExistingDirectory);
  ingest->add_option("out", ingestOut, "Capture folder to write")->required();
  auto* rigOption = ingest->add_option("--rig", ingestRig, "rig.json (or capture folder) the images belong to");
  auto* bonnFlag = ingest->add_flag("--bonn-rig", ingestBonnRig, "Use the 151-direction Bonn dome, sized for the images");
  rigOption->excludes(bonnFlag);
  ingest->add_option("--fov", fovDeg, "Horizontal field of view of --bonn-rig cameras, degrees");
  ingest->add_option("--pattern", ingestOptions.patterns, "Id pattern such as 'cam{camera}_l{light}.jpg' (repeatable)");
  ingest->add_flag("--no-bonn-names", noBonnNames, "Do not accept tl/pl/tv/pv angle names");
  ingest->add_option("--tolerance", ingestOptions.toleranceDeg, "Largest angle, degrees, between a named direction and its camera or light");
  ingest->add_flag("--copy", ingestOptions.copy, "Copy files unchanged instead of writing linear EXR");
  ingest->add_option("--encoding", ingestEncoding, "Encoding of copied files")->check(CLI::IsMember({"srgb", "linear"}));
  ingest->callback([&] {
    Rig rig;
    if (ingestBonnRig) {
      rig = bonnRigForImages(ingestSource, fovDeg);
    } else if (!ingestRig.empty()) {
      fs::path p = ingestRig;
      rig = readCapture(fs::is_directory(p) ? p : p.parent_path(), {false}).rig;
    } else {
      throw InputError("give --rig FILE or --bonn-rig");
    }
    ingestOptions.bonnNames = !noBonnNames;
    ingestOptions.copyEncoding = ingestEncoding == "srgb" ? Encoding::Srgb : Encoding::Linear;
    ingestOptions.quiet = common.quiet;
    cli::applyThreads(common);
    IngestReport report = ingestFolder(ingestSource, rig, ingestOut, ingestOptions);
    json j{{"images", report.matches.size()}, {"worst_view_error_deg", report.worstViewErrorDeg},
           {"worst_light_error_deg", report.worstLightErrorDeg}};
    char text[200];
    std::snprintf(text, sizeof text, "ingested %zu images; worst direction error: view %.3f deg, light %.3f deg\n",
                  report.matches.size(), report.worstViewErrorDeg, report.worstLightErrorDeg);
    printJsonOrText(common.json, j, text);
  });

  // correct
  std::string correctSource, correctOut;
  CorrectionOptions correctOptions;
  auto* correct = app.add_subcommand("correct", "Correct a capture's images into linear radiance EXR");
  correct->add_option("capture", correctSource, "Capture folder")->required()->check(CLI::ExistingDirectory);
  correct->add_option("out", correctOut, "Capture folder to write")->required();
  addCorrectionOptions(correct, correctOptions, true);
  correct->callback([&] {
    Capture source = readCapture(correctSource, {false});
    std::unique_ptr<Manifest> manifest;
    if (fs::exists(fs::path(correctSource) / "manifest.json")) manifest = std::make_unique<Manifest>(correctSource);
    std::map<std::pair<int, int>, double> exposures;
    if (manifest && !correctOptions.noExposure)
      for (const ManifestEntry& e : manifest->entries()) exposures[{e.camera, e.light}] = exposureFromSettings(e.settings);
    std::vector<CorrectionJob> jobs;
    for (const Camera& c : source.rig.cameras)
      for (const Light& l : source.rig.lights)
        if (source.hasImage(c.id, l.id)) {
          auto it = exposures.find({c.id, l.id});
          jobs.push_back({c.id, l.id, source.imagePath(c.id, l.id),
                          fs::path(correctOut) / expandImagePattern("images/c{camera:03}/l{light:03}.exr", c.id, l.id),
                          it == exposures.end() ? 1.0 : it->second});
        }
    if (jobs.empty()) throw InputError(correctSource + ": no images");
    writeCorrectedRig(correctOut, source.rig, correctOptions);
    int threads = common.threads > 0 ? common.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    ProgressBar bar("correct", jobs.size(), common.quiet);
    std::set<int> withImages;
    for (const CorrectionJob& job : jobs) withImages.insert(job.camera);
    CorrectionPool pool(buildCorrections(source.rig, correctOptions, &withImages), threads, 16, correctOptions.compression);
    pool.setOnDone([&bar](const CorrectionJob&) { bar.advance(); });
    for (const CorrectionJob& job : jobs) pool.submit(job);
    pool.finish();
    bar.finish();
    json j{{"images", jobs.size()}, {"seconds", bar.elapsedSeconds()}, {"images_per_second", jobs.size() / std::max(1e-9, bar.elapsedSeconds())}};
    char text[160];
    std::snprintf(text, sizeof text, "corrected %zu images in %.2f s (%.1f images/s)\n", jobs.size(), bar.elapsedSeconds(),
                  jobs.size() / std::max(1e-9, bar.elapsedSeconds()));
    printJsonOrText(common.json, j, text);
  });

  // fit-colour
  std::string targetFile, fitOut = "colour.json", fitCapture;
  std::vector<std::string> fitImages;
  int fitLight = -1;
  double fitExposure = 1.0;
  CorrectionOptions fitOptions;
  auto* fit = app.add_subcommand("fit-colour", "Fit per-camera colour matrices and gains from images of a colour or white target");
  fit->add_option("--target", targetFile, "Target description (JSON, see README)")->required()->check(CLI::ExistingFile);
  fit->add_option("--image", fitImages, "camera=path of that camera's target image (repeatable)");
  fit->add_option("--capture", fitCapture, "Or: a capture folder whose images under --light show the target");
  fit->add_option("--light", fitLight, "Light id of the target images in --capture");
  fit->add_option("--exposure", fitExposure, "Relative exposure t*ISO/100/N^2 of --image target images (from --capture: the manifest's)")
      ->check(dome::cli::positive());
  fit->add_option("-o,--out", fitOut, "Colour calibration to write");
  addCorrectionOptions(fit, fitOptions, false);
  fit->callback([&] {
    ColourTarget target = readColourTarget(targetFile);
    struct TargetImage {
      int camera;
      fs::path path;
      double exposure;
    };
    std::vector<TargetImage> images;
    Rig rig;
    if (!fitCapture.empty()) {
      Capture capture = readCapture(fitCapture, {false});
      rig = capture.rig;
      if (fitLight < 0) throw InputError("--capture needs --light");
      std::map<int, double> exposures;
      if (fs::exists(fs::path(fitCapture) / "manifest.json") || fs::exists(fs::path(fitCapture) / "manifest.journal"))
        for (const ManifestEntry& e : Manifest(fitCapture).entries())
          if (e.light == fitLight) exposures[e.camera] = exposureFromSettings(e.settings);
      for (const Camera& c : rig.cameras)
        if (capture.hasImage(c.id, fitLight))
          images.push_back({c.id, capture.imagePath(c.id, fitLight), exposures.count(c.id) ? exposures[c.id] : 1.0});
    }
    for (const std::string& item : fitImages) {
      size_t eq = item.find('=');
      if (eq == std::string::npos) throw InputError("--image " + item + ": expected camera=path");
      try {
        images.push_back({std::stoi(item.substr(0, eq)), item.substr(eq + 1), fitExposure});
      } catch (const std::logic_error&) {
        throw InputError("--image " + item + ": the camera must be an integer id");
      }
    }
    if (images.empty()) throw InputError("no target images: give --image camera=path or --capture with --light");
    std::vector<Eigen::Vector3d> references;
    for (const ColourPatch& p : target.patches) references.push_back(p.reference);
    std::map<int, ColourFit> fits;
    json j = json::array();
    std::string text;
    for (const auto& [id, path, exposure] : images) {
      // Patches are measured in the image as stored: linearised and dark-subtracted, not resampled.
      Camera camera;
      camera.id = id;
      Image encoded = readEncodedImage(path);
      camera.width = encoded.width;
      camera.height = encoded.height;
      Rig one;
      one.cameras = {camera};
      one.images.encoding = rig.cameras.empty() ? Encoding::Srgb : rig.images.encoding;
      CorrectionOptions measureOptions = fitOptions;
      measureOptions.noUndistort = true;
      CameraCorrection k = buildCorrections(one, measureOptions).at(id);
      k.colour = {};
      // Fitted on exposure-normalised values, as correction applies it.
      Image linear = correctImage(encoded, k, exposure);
      ColourFit f;
      try {
        f = fitColourCorrection(measurePatches(linear, target.boxesFor(id)), references);
      } catch (const InputError& e) {
        throw InputError(path.string() + ": " + e.what());
      }
      fits[id] = f;
      j.push_back({{"camera", id}, {"rms", f.rms}, {"full_matrix", f.fullMatrix}});
      char line[160];
      std::snprintf(line, sizeof line, "camera %d: %s, rms residual %.2e over %d patches\n", id,
                    f.fullMatrix ? "matrix and gains" : "gains", f.rms, f.patches);
      text += line;
    }
    writeColourCalibration(fitOut, fits);
    printJsonOrText(common.json, j, text);
  });

  return cli::runApp(app, argc, argv);
}
