// Unidirectional path tracing with next-event estimation, multiple importance
// sampling (power heuristic) between material and environment sampling, and
// Russian roulette. Every pixel sample draws from its own PCG stream seeded by
// (seed, pixel, sample index) (sampler.h), so images are bit-identical for
// any thread count.
#pragma once
#include "dome/datasets/camera.h"
#include "dome/datasets/progress.h"
#include "dome/datasets/random.h"
#include "dome/render/film.h"
#include "dome/render/sampler.h"
#include "dome/render/sampling.h"
#include "dome/render/scene.h"

#include <cstdint>

namespace dome::render {

enum class PixelFilter { Box, Gaussian, BlackmanHarris };
enum class SamplerType { Sobol, Independent };  // see sampler.h

struct RenderSettings {
  int samplesPerPixel = 64;
  int maxDepth = 8;             // path vertices; 1 = direct lighting only (Cycles' max bounces = maxDepth - 1)
  int russianRouletteDepth = 3; // roulette from this depth on
  double timeLimitSeconds = 0;  // > 0: stop after the pass that crosses it (then not deterministic)
  uint64_t seed = 1;
  PixelFilter filter = PixelFilter::BlackmanHarris;
  float filterRadius = 0;       // pixels; 0 = default: box 0.5, gaussian 1.5 (sigma 0.5), blackman-harris 0.75
  int threads = 0;              // 0: OpenMP's default
  SamplerType sampler = SamplerType::Sobol;
  bool aovs = true;
  int tileSize = 16;
};

struct RenderStats {
  int samplesPerPixel = 0;
  double seconds = 0;
  uint64_t rays = 0;            // intersect + occlusion queries
};

// Samples the separable pixel filter from its finely tabulated profile, so
// each sample has weight 1 (the pixel is the plain mean of its samples).
class FilterSampler {
 public:
  FilterSampler(PixelFilter filter, float radius);
  Vec2 sample(const Vec2& u) const;  // offset from the pixel centre
  float radius() const { return radius_; }
  static float evaluate(PixelFilter filter, float radius, float x);  // 1D profile (unnormalised)

 private:
  float radius_;
  Distribution1D table_;  // the 1D profile over [-radius, radius]; empty for the box
};
float defaultFilterRadius(PixelFilter filter);

struct PathAovs {
  bool hit = false;
  RGB albedo = RGB::Zero();
  Vec3 normal = Vec3::Zero();
  float depth = 0;
};

// One ray query the integrator made (for benchmarks that replay them).
struct TracedRay {
  Vec3 origin, direction;
  float tMax;
  bool shadow;  // an occlusion query; otherwise a closest-hit query
};

// Radiance along one camera ray (unit direction); counts queries into *rays
// and, when `log` is given, appends every query to it. Each path vertex takes
// the same sampler dimensions (2D light, 2D + 1D material, 1D roulette).
RGB pathRadiance(const Scene& scene, const Vec3& origin, const Vec3& direction, Sampler& sampler,
                 const RenderSettings& settings, PathAovs* aovs = nullptr, uint64_t* rays = nullptr,
                 std::vector<TracedRay>* log = nullptr);

// Reflected radiance toward wo (world, unit, pointing away from the surface)
// from one point or directional light with one shadow ray: what a synthetic
// capture of a one-light dome image needs per camera hit. Two-sided shading
// as the path tracer does it (the interaction is faced toward wo inside).
RGB directLighting(const Scene& scene, const SurfaceInteraction& si, const Vec3& wo, const Light& light);

Film render(const Scene& scene, const Camera& camera, const RenderSettings& settings,
            ProgressBar* progress = nullptr, RenderStats* stats = nullptr);

}  // namespace dome::render
