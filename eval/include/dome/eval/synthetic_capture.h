// Synthetic dome captures with ground truth: a known object with a known
// mesostructure material, photographed by a dome rig, one image per (camera,
// flash) pair, written as a capture folder (shared/spec/capture-format.md)
// plus groundtruth/ with everything needed to re-render it exactly.
//
// Each image is the object lit by one point light (inverse-square falloff)
// seen from one camera, with shadows and optionally one bounce of
// interreflection, antialiased with `samplesPerPixel` stratified samples
// (box filter; one sample is the pixel centre), then passed through the
// sensor model. The camera rays of one camera are traced once and shared by
// all its lights: per light only one shadow ray per sample (two with the bounce).
#pragma once
#include "dome/datasets/capture.h"
#include "dome/datasets/ground_truth_objects.h"
#include "dome/datasets/mesostructure.h"
#include "dome/datasets/progress.h"
#include "dome/eval/sensor_model.h"
#include "dome/render/scene.h"

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

namespace dome::eval {

struct SynthSpec {
  ObjectSpec object;
  MesoMaterial material = makeMesoMaterial("leather");
  bool displaced = true;  // false: the flat SVBRDF on the base surface

  int rings = 10;                 // first N rings of the Bonn layout
  int every = 1;                  // of those, every K-th direction (a sparse dome over the same rings)
  double radius = 0.65;           // dome radius (m)
  Eigen::Vector3d target{0, 0, 0.02};
  int width = 256, height = 192;
  double focalPx = 0;             // 0: frame the object's bounding sphere in 80% of the shorter side
  double flashOffset = 0;         // m, above each lens
  Eigen::Vector3d flashIntensity{2, 2, 2};  // W/sr

  enum class Pairs { Diagonal, All, List };
  Pairs pairs = Pairs::All;
  std::vector<std::pair<int, int>> pairList;  // (camera, light) ids for Pairs::List

  int samplesPerPixel = 1;
  bool interreflection = false;
  SensorModel sensor;
  bool halfFloat = true;          // EXR output when the sensor does not quantise
  uint64_t seed = 1;
  std::string name = "synthetic";
};
// The camera directions of a spec: the first `rings` Bonn rings, every `every`-th.
std::vector<Eigen::Vector3d> synthDirections(const SynthSpec& spec);

// The ground truth of a synthetic capture: the shapes and the material, and
// the rig that photographs them.
struct GroundTruth {
  TriangleMesh base;       // tessellated base surface (uvs along the fibres)
  TriangleMesh surface;    // what is rendered: displaced base, or the base itself when flat
  MesoMaterial material;
  Rig rig;
  nlohmann::json parameters;  // every generator parameter
};

GroundTruth makeGroundTruth(const SynthSpec& spec);
// groundtruth/: base.ply, surface.ply, material.json, generator.json
void writeGroundTruth(const GroundTruth& truth, const std::filesystem::path& folder);
// Read groundtruth/ of a capture folder back (with the capture's rig.json).
GroundTruth readGroundTruth(const std::filesystem::path& captureFolder);
// The renderer's scene of a ground truth (mesh with its GroundTruthMaterial), no lights.
std::unique_ptr<render::Scene> makeGroundTruthScene(const GroundTruth& truth);

// Renders pairs camera by camera.
class CaptureRenderer {
 public:
  CaptureRenderer(const render::Scene& scene, const SynthSpec& spec);
  // The radiance images of one camera under the given lights, in the order given.
  std::vector<Image> renderCamera(const Camera& camera, const std::vector<const Light*>& lights) const;
  // The same into `images`, reusing its buffers when they have the camera's size
  // (a capture renders camera after camera: no fresh pages for each).
  void renderCamera(const Camera& camera, const std::vector<const Light*>& lights, std::vector<Image>& images) const;
  uint64_t raysTraced() const { return rays_; }

 private:
  const render::Scene& scene_;
  const SynthSpec& spec_;
  mutable uint64_t rays_ = 0;
};

// The sub-pixel position of sample s of a pixel (camera rays are a pure
// function of the spec's seed, the camera and the pixel): the centre for one
// sample, stratified jitter on a k x k grid when spp = k^2, jitter otherwise.
Eigen::Vector2d captureSamplePosition(int x, int y, int s, int spp, uint64_t seed, int cameraId);

struct SynthResult {
  size_t images = 0;
  double seconds = 0;
  uint64_t rays = 0;
};

// Which (camera, light) pairs a spec asks for; InputError for ids not in the rig.
std::vector<std::pair<int, int>> selectedPairs(const SynthSpec& spec, const Rig& rig);
// The whole capture: rig.json, images/, groundtruth/. Images are written under
// temporary names; rig.json is written last, so a folder with rig.json is complete.
SynthResult writeSyntheticCapture(const SynthSpec& spec, const std::filesystem::path& folder,
                                  ProgressBar* progress = nullptr);

nlohmann::json jsonFromSynthSpec(const SynthSpec& spec);

}  // namespace dome::eval
