// Silhouettes: binary masks of the object in each camera's images. No
// backdrop is needed: what stays dark under the camera's own flash and the
// lights beside it is outside (paper, Sec. 3); a lit holder plate at z = 0
// is told from the object by its shading over the lights (holder_plane.h).
#pragma once
#include "dome/datasets/capture.h"
#include "dome/datasets/image.h"
#include "dome/datasets/progress.h"
#include "dome/recon/holder_plane.h"
#include "dome/recon/light_stack.h"
#include "dome/recon/mask.h"
#include "dome/recon/silhouette_threshold.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace dome::recon {

enum class ThresholdMethod { Noise, OtsuLog };
// "noise" or "otsu-log"; InputError for another name.
ThresholdMethod parseThresholdMethod(const std::string& name);
const char* thresholdMethodName(ThresholdMethod method);

struct SilhouetteOptions {
  ThresholdMethod method = ThresholdMethod::Noise;
  std::optional<double> threshold;  // fixed, on linear luminance; replaces the method
  NoiseThresholdOptions noise;
  int openRadius = 0;               // morphological opening (removes specks thinner than 2r+1 px)
  int closeRadius = 0;              // morphological closing (fills cracks thinner than 2r+1 px)
  int minComponentArea = 64;        // inside components smaller than this (px) are removed
  int maxHoleArea = 64;             // outside components not touching the border and smaller are filled
};

// What decided one camera's silhouette.
struct CameraThreshold {
  int cameraId = 0;
  std::string method;           // "noise", "otsu-log" or "fixed"
  double threshold = 0;         // the luminance that decides the boundary (noise: level + grow sigma)
  double level = 0, sigma = 0;  // noise: the backdrop's level and noise
  bool pooledNoise = false;     // noise: its darkest pixels were no backdrop; the capture's median noise was used
  int lights = 0;               // images combined
  bool darkFrame = false;       // a dark frame was subtracted
  double plateShare = 0;        // share of its bright pixels on the plane that match the plate's albedo
  size_t holderPixels = 0;      // pixels taken for the holder plate and left out
};

// Opening, closing, small-component removal and hole filling, in that order.
void cleanMask(Mask& mask, const SilhouetteOptions& options);
// One image alone, with its own quantisation step; `record` (if given) says
// what decided it.
Mask silhouetteFromImage(const Image& image, const SilhouetteOptions& options, CameraThreshold* record = nullptr);
// The brightest plane of a light stack, before cleaning; `pooled`: the
// backdrop noise to use instead of the plane's own (noise method).
Mask thresholdStack(const LightStack& stack, const SilhouetteOptions& options, const BackdropNoise* pooled,
                    CameraThreshold& record);

// A mask that would carve everything away (empty), nothing (full), or whose
// object is cut by the frame on every side (the object does not fit the view).
enum class MaskProblem { None, Empty, Full, TouchesAllBorders };
MaskProblem diagnoseMask(const Mask& mask);
const char* describeMaskProblem(MaskProblem problem);

// Masks on disk: 8-bit grey PNG, 255 inside. Files are named c<id:03>.png.
std::filesystem::path maskPath(const std::filesystem::path& folder, int cameraId);
void writeMaskPng(const std::filesystem::path& path, const Mask& mask);
// Any image OpenImageIO reads; inside where the value is above half the maximum.
Mask readMask(const std::filesystem::path& path);

// The silhouettes of a capture: one per camera that has an image under its
// own flash (or a mask file), in camera order.
struct Silhouettes {
  std::vector<Camera> cameras;
  std::vector<Mask> masks;
  std::vector<std::string> skipped;         // each camera left out, and why: "camera 12: empty mask", "camera 3: no image under its own flash (light 3)"
  std::vector<CameraThreshold> thresholds;  // every thresholded camera, kept or skipped, in camera order
  HolderReport holder;
};

struct SilhouetteSourceOptions {
  SilhouetteOptions silhouette;
  LightStackOptions lights;
  HolderOptions holder;
  std::optional<std::filesystem::path> maskFolder;  // read masks from here instead of thresholding
  // Dark frames (loadDarkFrame); unset: CAPTURE/darks when that folder
  // exists; an empty path: none.
  std::optional<std::filesystem::path> darkFolder;
  bool skipDegenerate = false;  // leave out degenerate cameras instead of stopping (InputError)
};

Silhouettes silhouettesFromCapture(const Capture& capture, const SilhouetteSourceOptions& options,
                                   ProgressBar* progress = nullptr);

}  // namespace dome::recon
