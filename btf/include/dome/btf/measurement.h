// BTF measurement: from a capture folder and the hull mesh, the BTF over a
// texture atlas, resampled onto one common set of local directions, with
// every entry that occlusion, shadowing or the dome's coverage hid marked
// missing.
//
// For each texel (surface point p, frame t, b, n) and each (camera, light)
// pair: the point is seen when it faces the camera, projects into its image
// and the segment to the camera centre misses the hull; it is lit when the
// segment to the light misses the hull and the light is above its tangent
// plane. Seen and lit, the image value at the projection (bilinear, lens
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
};

struct MeasurementReport {
  size_t texels = 0, coveredTexels = 0, completeTexels = 0;
  size_t entries = 0, missingEntries = 0;  // over covered texels
  std::array<size_t, kMissingReasonCount> missingByReason{};  // the same by MissingReason (btf.h)
  size_t imagesRead = 0;
  double seconds = 0;
  size_t bufferBytes = 0;  // the intermediate light-resampled buffer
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
