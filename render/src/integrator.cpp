#include "dome/render/integrator.h"

#include "dome/render/sampling.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

namespace dome::render {

float defaultFilterRadius(PixelFilter filter) {
  switch (filter) {
    case PixelFilter::Box: return 0.5f;
    case PixelFilter::Gaussian: return 1.5f;
    case PixelFilter::BlackmanHarris: return 0.75f;
  }
  return 0.5f;
}

float FilterSampler::evaluate(PixelFilter filter, float radius, float x) {
  if (std::abs(x) > radius) return 0.f;
  switch (filter) {
    case PixelFilter::Box: return 1.f;
    case PixelFilter::Gaussian: {
      // pbrt-v4: sigma 0.5 (for the default radius), shifted to reach zero at the radius.
      float sigma = radius / 3;
      auto g = [&](float t) { return std::exp(-t * t / (2 * sigma * sigma)); };
      return std::max(0.f, g(x) - g(radius));
    }
    case PixelFilter::BlackmanHarris: {
      // Over the full width 2r, as Cycles defines it (its filter_width = 2r).
      float t = 2 * kPi * (x / (2 * radius) + 0.5f);
      return std::max(0.f, 0.35875f - 0.48829f * std::cos(t) + 0.14128f * std::cos(2 * t) - 0.01168f * std::cos(3 * t));
    }
  }
  return 0.f;
}

FilterSampler::FilterSampler(PixelFilter filter, float radius) : radius_(radius > 0 ? radius : defaultFilterRadius(filter)) {
  if (filter == PixelFilter::Box) return;  // uniform: no table
  // The profile tabulated finely; sampling it as piecewise constant (binary
  // search, no interpolation of an inverse CDF, which distorts the tails).
  const int n = 4096;
  std::vector<float> values(n);
  for (int i = 0; i < n; ++i) values[size_t(i)] = evaluate(filter, radius_, -radius_ + 2 * radius_ * (float(i) + 0.5f) / float(n));
  table_ = Distribution1D(std::move(values));
}

Vec2 FilterSampler::sample(const Vec2& u) const {
  if (table_.count() == 0) return (u * 2 - Vec2(1, 1)) * radius_;
  return {-radius_ + 2 * radius_ * table_.sampleContinuous(u.x(), nullptr),
          -radius_ + 2 * radius_ * table_.sampleContinuous(u.y(), nullptr)};
}

namespace {

inline bool isBlack(const RGB& c) { return !(c[0] > 0 || c[1] > 0 || c[2] > 0); }

// One delta light at a faced interaction (the caller checked the material has a non-delta part).
// Shadow ray from the surface toward a point (finite) or a direction.
bool unoccluded(const Scene& scene, const SurfaceInteraction& si, const Vec3& target, bool finite,
                std::vector<TracedRay>* log) {
  Vec3 dir = finite ? Vec3(target - si.position) : target;
  Vec3 o = scene.spawnOrigin(si, dir);
  float tMax = std::numeric_limits<float>::infinity();
  Vec3 d = dir;
  if (finite) {
    d = target - o;
    float dist = d.norm();
    if (!(dist > 0)) return true;
    d /= dist;
    tMax = dist * (1 - 1e-4f);
  }
  if (log) log->push_back({o, d, tMax, true});
  return !scene.occluded(o, d, tMax);
}

RGB deltaLight(const Scene& scene, const SurfaceInteraction& si, const Vec3& woLocal, const Light& light,
               uint64_t* rays, std::vector<TracedRay>* log) {
  Vec3 wi;
  RGB incident;
  float dist2 = 1;
  if (light.type == Light::Type::Point) {
    Vec3 toLight = light.position.cast<float>() - si.position;
    dist2 = toLight.squaredNorm();
    if (!(dist2 > 0)) return RGB::Zero();
    wi = toLight / std::sqrt(dist2);
    incident = light.intensity.cast<float>().array() / dist2;
  } else {
    wi = light.direction.cast<float>().normalized();
    incident = light.irradiance.cast<float>().array();
  }
  if (!scene.arrivesFrom(si, wi)) return RGB::Zero();  // behind the surface: no light through it
  RGB f = si.material->evaluate(si.shadingPoint(), woLocal, si.shading.toLocal(wi));
  if (isBlack(f)) return RGB::Zero();
  if (rays) ++*rays;
  bool visible = light.type == Light::Type::Point ? unoccluded(scene, si, light.position.cast<float>(), true, log)
                                                   : unoccluded(scene, si, wi, false, log);
  return visible ? RGB(f * incident) : RGB::Zero();
}

}  // namespace

RGB directLighting(const Scene& scene, const SurfaceInteraction& interaction, const Vec3& wo, const Light& light) {
  SurfaceInteraction si = interaction;
  faceForward(si, wo);
  if (si.material->flags() == kBsdfSpecular) return RGB::Zero();
  return deltaLight(scene, si, si.shading.toLocal(wo), light, nullptr, nullptr);
}

RGB pathRadiance(const Scene& scene, const Vec3& origin, const Vec3& direction, Sampler& sampler,
                 const RenderSettings& settings, PathAovs* aovs, uint64_t* rays, std::vector<TracedRay>* log) {
  RGB L = RGB::Zero(), beta = RGB::Ones();
  Vec3 o = origin, d = direction;
  bool specularBounce = false;
  float prevPdf = 0;
  Vec3 prevNormal = Vec3::UnitZ();  // the last vertex's shading normal: its environment-sampling density
  const Environment* env = scene.environment();
  uint64_t localRays = 0;
  for (int depth = 0;; ++depth) {
    ++localRays;
    if (log) log->push_back({o, d, std::numeric_limits<float>::infinity(), false});
    auto hit = scene.intersect(o, d);
    if (!hit) {
      if (env) {
        if (depth == 0 || specularBounce) {
          L += beta * env->radiance(d);
        } else {
          EnvironmentSample e = env->evaluateForSurface(d, prevNormal);
          L += beta * e.radiance * powerHeuristic(prevPdf, e.pdf);
        }
      }
      break;
    }
    SurfaceInteraction& si = *hit;
    Vec3 wo = -d;
    faceForward(si, wo);
    const Material& material = *si.material;
    ShadingPoint sp = si.shadingPoint();
    sp.filterSample = sampler.get1D();
    if (depth == 0 && aovs) {
      aovs->hit = true;
      aovs->albedo = material.albedo(sp);
      aovs->normal = si.shading.z;
      aovs->depth = si.distance;
    }
    Vec3 woL = si.shading.toLocal(wo);
    // Emitters are found by material sampling only (no light sampling of
    // them), so their radiance counts in full.
    L += beta * material.emitted(sp, woL);
    if (depth >= settings.maxDepth) break;
    uint8_t flags = material.flags();
    // The environment's light sample, when there is one to shade.
    std::optional<EnvironmentSample> lightSample;
    if (flags != kBsdfSpecular) {
      for (const Light& light : scene.lights()) L += beta * deltaLight(scene, si, woL, light, &localRays, log);
      if (env) {
        EnvironmentSample es = env->sampleForSurface(sampler.get2D(), si.shading.z);
        if (es.pdf > 0 && !isBlack(es.radiance) && scene.arrivesFrom(si, es.direction)) lightSample = es;
      } else {
        sampler.get2D();  // keep the dimension layout independent of the scene
      }
    } else {
      sampler.get2D();
    }
    Vec2 u2 = sampler.get2D();
    float uc = sampler.get1D();
    float ur = sampler.get1D();
    std::optional<BsdfSample> bs;
    if (lightSample) {
      // The light sample's f and pdf and the material sample in one call
      // (material.h: a BTF decodes both directions together).
      const EnvironmentSample& es = *lightSample;
      EvaluatedAndSampled m = material.evaluatePdfSample(sp, woL, si.shading.toLocal(es.direction), u2, uc);
      if (!isBlack(m.f)) {
        ++localRays;
        if (unoccluded(scene, si, es.direction, false, log)) {
          float w = powerHeuristic(es.pdf, m.pdf);
          L += beta * m.f * es.radiance * (w / es.pdf);
        }
      }
      bs = m.sample;
    } else {
      bs = material.sample(sp, woL, u2, uc);
    }
    if (!bs) break;
    Vec3 wi = si.shading.fromLocal(bs->wi).normalized();
    if (!scene.arrivesFrom(si, wi)) break;  // a shading-normal reflection into the surface: lost
    beta *= bs->value;
    specularBounce = (bs->flags & kBsdfSpecular) != 0;
    prevPdf = bs->pdf;
    prevNormal = si.shading.z;
    o = scene.spawnOrigin(si, wi);
    d = wi;
    if (depth + 1 >= settings.russianRouletteDepth) {
      float m = beta.maxCoeff();
      if (m < 1) {
        float q = std::max(0.f, 1 - m);
        if (ur < q) break;
        beta /= 1 - q;
      }
    }
    if (isBlack(beta)) break;
  }
  if (rays) *rays += localRays;
  return L;
}

Film render(const Scene& scene, const Camera& camera, const RenderSettings& settings, ProgressBar* progress,
            RenderStats* stats) {
  auto start = std::chrono::steady_clock::now();
  const int w = camera.width, h = camera.height;
  Film film(w, h, settings.aovs);
  const int spp = std::max(1, settings.samplesPerPixel);
  FilterSampler filter(settings.filter, settings.filterRadius);
  const bool distorted = camera.hasDistortion();
  const Eigen::Matrix3f Kinv = camera.K.inverse().cast<float>();
  const Eigen::Matrix3f cameraToWorld = camera.R.transpose().cast<float>();
  const Vec3 eye = camera.center().cast<float>();

  const size_t n = size_t(w) * h;
  std::vector<double> sum(3 * n, 0.0), mean(3 * n, 0.0), m2(3 * n, 0.0), aov(settings.aovs ? 7 * n : 0, 0.0);
  const int tile = std::max(4, settings.tileSize);
  const int tilesX = (w + tile - 1) / tile, tilesY = (h + tile - 1) / tile;
  const int tiles = tilesX * tilesY;
  // With a time limit, render in passes so there is a point to stop at.
  const int passSize = settings.timeLimitSeconds > 0 ? std::max(1, std::min(spp, 4)) : spp;
  int done = 0;
  uint64_t rays = 0;
  int threads = settings.threads > 0 ? settings.threads : omp_get_max_threads();
  while (done < spp) {
    const int s0 = done, s1 = std::min(spp, done + passSize);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) reduction(+ : rays)
    for (int t = 0; t < tiles; ++t) {
      int tx = t % tilesX, ty = t / tilesX;
      for (int y = ty * tile; y < std::min(h, (ty + 1) * tile); ++y)
        for (int x = tx * tile; x < std::min(w, (tx + 1) * tile); ++x) {
          size_t p = size_t(y) * w + x;
          for (int s = s0; s < s1; ++s) {
            // Only the sampler in use is seeded (each costs a hash).
            std::optional<SobolSampler> sobol;
            std::optional<IndependentSampler> independent;
            Sampler* sampler;
            if (settings.sampler == SamplerType::Sobol) sampler = &sobol.emplace(settings.seed, p, uint32_t(s));
            else sampler = &independent.emplace(settings.seed, p, uint64_t(s));
            Vec2 offset = filter.sample(sampler->get2D());
            Vec3 dir;
            if (distorted) {
              Ray r = worldRayFromPixel(camera, Eigen::Vector2d(x + offset.x(), y + offset.y()));
              dir = r.direction.cast<float>();
            } else {
              dir = (cameraToWorld * (Kinv * Vec3(float(x) + offset.x(), float(y) + offset.y(), 1.f))).normalized();
            }
            PathAovs a;
            uint64_t r = 0;
            RGB L = pathRadiance(scene, eye, dir, *sampler, settings, settings.aovs ? &a : nullptr, &r);
            rays += r;
            for (int c = 0; c < 3; ++c) {
              double v = std::isfinite(L[c]) ? double(L[c]) : 0.0;
              sum[3 * p + c] += v;
              double k = double(s + 1);  // Welford
              double delta = v - mean[3 * p + c];
              mean[3 * p + c] += delta / k;
              m2[3 * p + c] += delta * (v - mean[3 * p + c]);
            }
            if (settings.aovs && a.hit) {
              for (int c = 0; c < 3; ++c) aov[7 * p + c] += a.albedo[c], aov[7 * p + 3 + c] += a.normal[c];
              aov[7 * p + 6] += a.depth;
            }
          }
        }
      if (progress) {
        int tw = std::min(w, (tx + 1) * tile) - tx * tile, th = std::min(h, (ty + 1) * tile) - ty * tile;
        progress->advance(size_t(tw) * th * size_t(s1 - s0));
      }
    }
    done = s1;
    double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (settings.timeLimitSeconds > 0 && elapsed >= settings.timeLimitSeconds) break;
  }
  film.samplesPerPixel = done;
  for (size_t p = 0; p < n; ++p) {
    for (int c = 0; c < 3; ++c) {
      film.color.pixels[3 * p + c] = float(sum[3 * p + c] / done);
      if (settings.aovs) {
        film.variance.pixels[3 * p + c] = done > 1 ? float(m2[3 * p + c] / (done - 1) / done) : 0.f;
        film.albedo.pixels[3 * p + c] = float(aov[7 * p + c] / done);
        film.normal.pixels[3 * p + c] = float(aov[7 * p + 3 + c] / done);
        film.depth.pixels[3 * p + c] = float(aov[7 * p + 6] / done);
      }
    }
  }
  if (stats) {
    stats->samplesPerPixel = done;
    stats->rays = rays;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return film;
}

}  // namespace dome::render
