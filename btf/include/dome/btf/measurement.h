// BTF measurement: from a capture folder and the hull mesh, the BTF over a
// texture atlas, resampled onto one common set of local directions, with
// every entry that occlusion, shadowing or the dome's coverage hid marked
// missing.
//
// For each texel (surface point p, frame t, b, n) and each (camera, light)
// pair: the point is seen when it faces the camera, projects into its image
// and the segment to the camera centre misses the hull; it is lit when the
// segment to the light misses the hull and the light is above its tangent
// plane. Seen and lit, the image value at the projection (Catmull-Rom, lens
// distortion applied) becomes the stored quantity of btf.h by undoing the
// light's falloff: rho = L * d^2 / I (point light at distance d), or L / E
// (directional). Resampling is separable, as the data arrive: while a
// camera's images are in memory its measurements are interpolated over the
// light directions onto the common light directions, then over the cameras
// onto the common view directions. Interpolation is barycentric over the
// rig's triangulated directions (the directions from the texel itself, so
// the dome's finite size is accounted for), 3 lights x 3 views per entry.
// A common direction is missing when its interpolation needs a missing
// measurement, or when no measured direction lies within maxGapDeg of it;
// the mask records why (MissingReason: uncovered, occluded, shadowed, no
// image; texels outside every chart are uncovered).
//
// Memory: the intermediate buffer holds, per covered texel, every camera's
// values interpolated onto the common lights (half floats). Under a memory
// budget the covered texels are measured in passes (each pass reads every
// image again) and a camera's images are read a group of lights at a time;
// planMeasurement says how, before any work, and refuses a budget too small
// for even 16 texels per pass. The result is the same bit for bit
// whatever the passes and groups.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/texel_surface.h"
#include "dome/datasets/capture.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/progress.h"

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <functional>
#include <vector>

namespace dome::btf {

struct MeasurementOptions {
  DirectionLayout views = bonnLayout(), lights = bonnLayout();
  float maxGapDeg = 12.f;   // see above; the Bonn rings are 6.5 to 12.5 degrees apart
  float minWeight = 1e-3f;  // smaller interpolation weights are dropped (exact at sample directions)
  float rayOffset = 1e-4f;  // m: visibility rays start this far off the surface
  // Deblurring of every image before it is sampled: I + amount (I - G_sigma * I),
  // G_sigma a Gaussian of sigma pixels (0: none). See sharpenImage.
  float sharpenSigmaPx = 0.f, sharpenAmount = 1.f;
  size_t memoryBytes = 0;   // budget for buffers and images; 0: no limit (one pass, a camera's images at once)
};

struct MeasurementPlan {
  size_t coveredTexels = 0;
  size_t texelsPerPass = 0, passes = 1;  // covered texels measured per pass over all images
  size_t lightsPerGroup = 0;             // images of one camera in memory at a time
  size_t bytesPerTexel = 0;              // buffers per covered texel of a pass
  size_t outputBytes = 0;                // one chunk handed to the sink
  size_t peakBytes = 0;                  // estimate of the measurement's own peak
};
// InputError when the budget cannot hold 16 texels per pass (naming the
// figures and the options that fix it).
// I + amount (I - G_sigma * I), clamped at 0: an unsharp mask that undoes
// about as much blur as a Gaussian of sigma pixels adds. A texel's value is
// sampled from images that already carry the camera's blur (its pixels
// integrate over their area, its lens adds more) and the renderer filters
// its pixels again, so without it a rendered edge is blurred twice.
void sharpenImage(Image& image, float sigmaPx, float amount);
MeasurementPlan planMeasurement(const Rig& rig, size_t coveredTexels, const MeasurementOptions& options);
size_t coveredTexelCount(const TexelSurface& surface);

struct MeasurementReport {
  size_t texels = 0, coveredTexels = 0, completeTexels = 0;
  size_t entries = 0, missingEntries = 0;  // over covered texels
  std::array<size_t, kMissingReasonCount> missingByReason{};  // the same by MissingReason (btf.h)
  size_t imagesRead = 0;
  double seconds = 0;
  size_t bufferBytes = 0;  // the intermediate light-resampled buffer (of the largest pass)
  size_t passes = 1;       // passes over the images (planMeasurement)
};

// Measure a BTF over the atlas of `surface` (texel_surface.h); empty texels
// are all missing, gutter texels are measured at the point they copy. The intermediate buffer
// holds covered texels x cameras x common lights x RGB as half floats (plus a
// bit per entry); the result is handed over in chunks of texels in atlas order
// (each chunk a Btf `count` texels wide and 1 high), so it never has to be in
// memory whole.
using BtfChunkSink = std::function<void(size_t firstTexel, const Btf& chunk)>;
void measureBtfStreaming(const Capture& capture, const TriangleMesh& hull, const TexelSurface& surface,
                         const MeasurementOptions& options, const BtfChunkSink& sink,
                         MeasurementReport* report = nullptr, ProgressBar* progress = nullptr);
// Into a BTF file (btf_file.h), streamed.
void measureBtfToFile(const Capture& capture, const TriangleMesh& hull, const TexelSurface& surface,
                      const MeasurementOptions& options, const std::filesystem::path& path,
                      MeasurementReport* report = nullptr, ProgressBar* progress = nullptr);
// The same, whole in memory.
Btf measureBtf(const Capture& capture, const TriangleMesh& hull, const TexelSurface& surface,
               const MeasurementOptions& options, MeasurementReport* report = nullptr,
               ProgressBar* progress = nullptr);

}  // namespace dome::btf
