// Volume carving with OpenGL, the paper's method: the grid is a stack of 2D
// slices; every slice is rendered once, and each of its fragments (a voxel)
// looks up every silhouette as a projective texture (the camera's projection,
// lens distortion included, evaluated in the fragment shader), counting the
// views that reject it; the slice is the AND of the silhouettes (or, with
// tolerance k, "at most k rejections"). The context comes from EGL: the
// device platform when a hardware GPU is present, else Mesa's surfaceless
// platform (llvmpipe on a machine without a GPU). No window or display is
// needed. The device platform can be forced, which then also takes Mesa's
// software device (EGL_MESA_device_software): the device code path runs on
// a machine without a GPU.
#pragma once
#include "dome/datasets/progress.h"
#include "dome/recon/carve.h"
#include "dome/recon/silhouette_views.h"
#include "dome/recon/voxel_grid.h"

#include <memory>
#include <string>
#include <vector>

namespace dome::recon {

enum class GlPrecision {
  Double,  // the projection in fp64 (GL 4.0+): agrees with the CPU carver voxel for voxel
  Float,   // fp32, as the 2005 hardware did: ~1e-4 px rounding flips a few boundary voxels
};

struct GlCarveOptions {
  GlPrecision precision = GlPrecision::Double;
};

enum class GlPlatform {
  Auto,         // a hardware EGL device if there is one, else surfaceless
  Device,       // the EGL device platform only: a hardware device, else Mesa's software device
  Surfaceless,  // EGL_PLATFORM_SURFACELESS_MESA only
};
GlPlatform parseGlPlatform(const std::string& name);  // "auto", "device", "surfaceless"; InputError otherwise

// The EGL devices eglQueryDevicesEXT lists, one line each: "hardware (DRM
// /dev/dri/renderD128)" or "software (EGL_MESA_device_software)"; empty
// when EGL has no device enumeration.
std::vector<std::string> eglDevices();

class GlCarver {
 public:
  // Creates the EGL context on `platform`; throws std::runtime_error naming
  // the failing step when there is no usable EGL display or GL 4.3 core context.
  explicit GlCarver(GlPlatform platform = GlPlatform::Auto);
  ~GlCarver();
  GlCarver(const GlCarver&) = delete;
  GlCarver& operator=(const GlCarver&) = delete;

  // "EGL device, hardware (NVIDIA ...)", "EGL device, software (llvmpipe ...)"
  // or "EGL surfaceless (llvmpipe ...)": the platform and GL renderer.
  std::string description() const;

  // Same definition as carveHierarchical: the centre test, or with
  // `conservative` the footprint test (the rectangle of the voxel cube's
  // projected corners, scanned texel by texel), and the tolerance.
  Occupancy carve(const SilhouetteViews& views, const VoxelGrid& grid, const CarveOptions& options = {},
                  const GlCarveOptions& glOptions = {}, ProgressBar* progress = nullptr);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace dome::recon
