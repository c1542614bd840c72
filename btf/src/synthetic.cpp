#include "dome/btf/synthetic.h"

#include "dome/datasets/random.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <stdexcept>
#include <cmath>

namespace dome::btf {

std::vector<AnalyticMaterial> syntheticMaterials(const SyntheticBtfSpec& spec) {
  std::vector<AnalyticMaterial> out;
  for (int m = 0; m < spec.materials; ++m) {
    Rng rng(hashSeed(spec.seed, 0x6d61746cULL, uint64_t(m)));
    AnalyticMaterial mat;
    for (int c = 0; c < 3; ++c) mat.kd[c] = 0.05f + 0.75f * rng.uniformFloat();
    float spec_ = 0.05f + 0.5f * rng.uniformFloat();
    Eigen::Vector3f tint(0.8f + 0.2f * rng.uniformFloat(), 0.8f + 0.2f * rng.uniformFloat(), 0.8f + 0.2f * rng.uniformFloat());
    mat.ks = spec_ * tint;
    mat.alphaX = 0.15f + 0.45f * rng.uniformFloat();
    mat.alphaY = mat.alphaX * (0.5f + 1.0f * rng.uniformFloat());  // some anisotropic
    mat.alphaX *= spec.roughnessScale;
    mat.alphaY *= spec.roughnessScale;
    mat.ks *= spec.specularScale;
    out.push_back(mat);
  }
  return out;
}

Btf analyticBtf(int width, int height, const DirectionLayout& lights, const DirectionLayout& views,
                const std::function<AnalyticMaterial(size_t texel)>& material) {
  Btf btf = makeBtf(width, height, lights, views);
#pragma omp parallel for schedule(dynamic, 16)
  for (long long t = 0; t < (long long)btf.texelCount(); ++t) {
    AnalyticMaterial m = material(size_t(t));
    for (size_t v = 0; v < views.size(); ++v)
      for (size_t l = 0; l < lights.size(); ++l)
        btf.setRgb(size_t(t), v, l, evaluateAnalytic(m, lights.directions[l], views.directions[v]));
  }
  return btf;
}

// A smooth value in [0, 1) over the atlas: a few random sinusoids.
static float smoothField(float u, float v, uint64_t seed) {
  Rng rng(seed);
  float sum = 0;
  for (int k = 0; k < 3; ++k) {
    float fu = 1.0f + 3.0f * rng.uniformFloat(), fv = 1.0f + 3.0f * rng.uniformFloat(), ph = 6.2832f * rng.uniformFloat();
    sum += std::sin(6.2832f * (fu * u + fv * v) + ph);
  }
  return 0.5f + sum / 6.0f;
}

Btf syntheticBtf(const SyntheticBtfSpec& spec) {
  std::vector<AnalyticMaterial> materials = syntheticMaterials(spec);
  Btf btf = makeBtf(spec.width, spec.height, spec.lights, spec.views);
  const float tiltMax = spec.maxTiltDeg * float(M_PI) / 180.0f;
#pragma omp parallel for schedule(dynamic, 8)
  for (long long t = 0; t < (long long)btf.texelCount(); ++t) {
    int x = int(t % spec.width), y = int(t / spec.width);
    float u = (float(x) + 0.5f) / float(spec.width), v = (float(y) + 0.5f) / float(spec.height);
    // Patches: the material whose field is largest here.
    int best = 0;
    float bestValue = -1;
    for (int m = 0; m < spec.materials; ++m) {
      float f = smoothField(u, v, hashSeed(spec.seed, 0x7061ULL, uint64_t(m)));
      if (f > bestValue) bestValue = f, best = m;
    }
    Rng rng(hashSeed(spec.seed, 0x746578ULL, uint64_t(t)));
    AnalyticMaterial m = materials[size_t(best)];
    float albedoScale = 1.0f + spec.variation * (2.0f * smoothField(u, v, hashSeed(spec.seed, 1)) - 1.0f);
    float roughScale = 1.0f + spec.variation * (2.0f * smoothField(u, v, hashSeed(spec.seed, 2)) - 1.0f);
    m.kd *= albedoScale * (1.0f + 0.05f * (rng.uniformFloat() - 0.5f));
    m.alphaX = std::clamp(m.alphaX * roughScale, 0.05f, 1.0f);
    m.alphaY = std::clamp(m.alphaY * roughScale, 0.05f, 1.0f);
    // Mesostructure: tilt the normal, shadow and mask grazing directions.
    float tilt = tiltMax * smoothField(u, v, hashSeed(spec.seed, 3));
    float azimuth = 6.2832f * smoothField(u, v, hashSeed(spec.seed, 4));
    Eigen::Vector3f n(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
    Eigen::Matrix3f frame = Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f::UnitZ(), n).toRotationMatrix();
    float depth = spec.shadowing * smoothField(u, v, hashSeed(spec.seed, 5));
    auto occlusion = [&](const Eigen::Vector3f& w) {
      float c = std::max(0.0f, w.z());
      return 1.0f - depth * std::pow(1.0f - c, 2.0f);
    };
    for (size_t vi = 0; vi < spec.views.size(); ++vi) {
      Eigen::Vector3f wv = frame.transpose() * spec.views.directions[vi];
      float mv = occlusion(spec.views.directions[vi]);
      for (size_t li = 0; li < spec.lights.size(); ++li) {
        const Eigen::Vector3f& wlMacro = spec.lights.directions[li];
        Eigen::Vector3f wl = frame.transpose() * wlMacro;
        Eigen::Vector3f value = evaluateAnalytic(m, wl, wv);
        // Keep the stored quantity relative to the macro normal: rescale cos.
        if (wl.z() > 0) value *= std::max(0.0f, wlMacro.z()) / wl.z();
        btf.setRgb(size_t(t), vi, li, value * (occlusion(wlMacro) * mv));
      }
    }
  }
  return btf;
}

}  // namespace dome::btf

namespace dome::btf {

void hideByMasks(Btf& btf, const std::vector<std::vector<uint8_t>>& masks, double texelFraction, uint64_t seed) {
  const size_t e = btf.entriesPerTexel();
  if (masks.empty()) throw std::invalid_argument("hideByMasks: no masks");
  for (const auto& m : masks)
    if (m.size() != e)
      throw std::invalid_argument("hideByMasks: a mask of " + std::to_string(m.size()) + " entries for texels of " +
                                  std::to_string(e));
  if (btf.missing.empty()) btf.missing.assign(btf.texelCount() * e, 0);
  for (size_t t = 0; t < btf.texelCount(); ++t) {
    Rng rng(hashSeed(seed, 0x68696465ULL, t));  // the texels hideEntries picks
    if (rng.uniformDouble() >= texelFraction) continue;
    const std::vector<uint8_t>& m = masks[rng.uniformInt(uint32_t(masks.size()))];
    uint8_t* mask = &btf.missing[t * e];
    for (size_t i = 0; i < e; ++i)
      if (m[i]) mask[i] = m[i];
  }
}

void hideEntries(Btf& btf, HidePattern pattern, double fraction, double texelFraction, uint64_t seed) {
  size_t e = btf.entriesPerTexel(), nl = btf.lightCount();
  if (btf.missing.empty()) btf.missing.assign(btf.texelCount() * e, 0);
  for (size_t t = 0; t < btf.texelCount(); ++t) {
    Rng rng(hashSeed(seed, 0x68696465ULL, t));
    if (rng.uniformDouble() >= texelFraction) continue;
    uint8_t* mask = &btf.missing[t * e];
    if (pattern == HidePattern::Random) {
      for (size_t i = 0; i < e; ++i)
        if (rng.uniformDouble() < fraction) mask[i] = 1;
      continue;
    }
    const Eigen::Vector3f& al = btf.lights.directions[rng.uniformInt(uint32_t(nl))];
    const Eigen::Vector3f& av = btf.views.directions[rng.uniformInt(uint32_t(btf.viewCount()))];
    std::vector<std::pair<float, size_t>> score(e);
    for (size_t i = 0; i < e; ++i) {
      const Eigen::Vector3f& l = btf.lights.directions[i % nl];
      const Eigen::Vector3f& v = btf.views.directions[i / nl];
      score[i] = {std::max(l.dot(al), v.dot(av)), i};  // larger: closer to a cone axis
    }
    std::sort(score.begin(), score.end(), std::greater<>());
    // Of the entries still present (a measured BTF misses some already).
    const size_t present = size_t(std::count(mask, mask + e, uint8_t(0)));
    size_t hide = size_t(std::lround(fraction * double(present)));
    for (size_t i = 0; i < e && hide > 0; ++i)
      if (!mask[score[i].second]) mask[score[i].second] = 1, --hide;
  }
}

}  // namespace dome::btf
