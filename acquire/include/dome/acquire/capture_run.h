// The capture run of a camera dome: for each light j, camera j's flash on and
// every other off, all cameras triggered together (one worker thread per
// camera), the images downloaded while the next light is fired, verified,
// written under a temporary name and renamed into the capture folder, and
// journalled (manifest.h) so that an interrupted run resumes with no pair
// taken twice and none lost. Failing cameras are retried and reconnected; a
// camera that stays down is reported and its pairs listed as missing while
// the others go on.
#pragma once
#include "dome/acquire/camera_device.h"
#include "dome/acquire/dome_description.h"
#include "dome/acquire/manifest.h"

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace dome::acquire {

// One light of the run: its flash camera fires while `cameras` (those still
// missing the pair) are exposed.
struct CapturePlanRound {
  int light = 0;
  int flashCamera = -1;      // -1: no camera has this light as its flash
  std::vector<int> cameras;  // rig camera ids, in rig order
};

struct CapturePlan {
  std::vector<CapturePlanRound> rounds;  // in capture order
  size_t totalPairs = 0;                 // cameras x lights asked for
  size_t donePairs = 0;                  // already in the manifest
  size_t remainingPairs = 0;
  // Per round: arm + exposure + download (one camera's link carries its
  // images one after another; cameras work in parallel).
  double expectedSeconds = 0;
  std::vector<std::string> problems;     // lights that no flash can give
};

// Which pairs a run would take and in what order; touches no camera.
// `lights` restricts the run to some lights (empty: all of the rig's).
CapturePlan planCapture(const DomeDescription& dome, const Manifest* done, const std::vector<int>& lights = {});

// Opens the physical camera of a description entry (not yet connected).
using DeviceOpener = std::function<std::unique_ptr<CameraDevice>(const DomeCameraEntry&)>;

struct CapturedImage {
  int camera = 0, light = 0;
  std::filesystem::path path;  // the committed file
  ManifestEntry entry;
};

struct CaptureRunOptions {
  int retries = 3;                   // per operation, and repeats of a light's exposure
  double retryDelaySeconds = 0.5;    // before each reconnect
  double fileTimeoutSeconds = 30.0;  // trigger to file-added
  bool deleteFromCard = true;
  bool verifyImages = true;          // decode every download before committing it
  std::vector<int> lights;           // empty: all
  bool quiet = true;                 // no progress bar
  size_t compactEvery = 512;         // rewrite manifest.json after this many new images
  // Testing: behave like a kill once this many pairs are committed (workers
  // stop where they are, the journal is not compacted). 0: off.
  size_t stopAfterPairs = 0;
  // Called from the camera workers after each commit (e.g. to feed correction).
  std::function<void(const CapturedImage&)> onImage;
  // Warnings (a camera going down, a missing widget), from any thread.
  std::function<void(const std::string&)> onMessage;
};

struct CaptureReport {
  size_t planned = 0;      // pairs this run set out to take
  size_t alreadyDone = 0;  // in the manifest before the run
  size_t recovered = 0;    // complete on disk but not journalled (an interruption between rename and journal)
  size_t captured = 0;     // committed by this run
  std::vector<MissingPair> missing;
  std::map<int, std::string> downCameras;  // id -> why
  bool interrupted = false;
  double seconds = 0;
};

CaptureReport runCapture(const DomeDescription& dome, const DeviceOpener& open, const std::filesystem::path& folder,
                         const CaptureRunOptions& options);

// The rig the run writes: the description's rig with the image pattern
// images/c{camera:03}/l{light:03}.<extension> and its encoding.
Rig captureRig(const DomeDescription& dome);

}  // namespace dome::acquire
