// Synthetic BTFs with real low-rank structure for tests and benchmarks: a
// mixture of a few analytic materials (Lambert + anisotropic GGX) laid out in
// patches over the atlas, albedo and roughness varying smoothly per texel,
// a per-texel mesostructure tilt of the normal and self-shadowing / masking
// that darkens grazing light and view directions by a per-texel amount.
#pragma once
#include "dome/btf/analytic_brdf.h"
#include "dome/btf/btf.h"

#include <cstdint>
#include <functional>
#include <vector>

namespace dome::btf {

struct SyntheticBtfSpec {
  int width = 32, height = 32;
  DirectionLayout lights = bonnLayout(), views = bonnLayout();
  int materials = 4;          // distinct base materials
  float variation = 0.2f;     // relative per-texel variation of albedo and roughness
  float maxTiltDeg = 10.0f;   // mesostructure normal tilt
  float shadowing = 0.5f;     // strength of grazing-angle self-shadowing and masking
  float roughnessScale = 1.0f;  // multiplies every GGX alpha (< 1: glossier)
  float specularScale = 1.0f;   // multiplies every GGX lobe scale ks
  uint64_t seed = 1;
};

// The base materials of spec.seed (what the patches are made of).
std::vector<AnalyticMaterial> syntheticMaterials(const SyntheticBtfSpec& spec);
Btf syntheticBtf(const SyntheticBtfSpec& spec);

// A BTF whose texel t stores exactly `material(t)` at the sample directions.
Btf analyticBtf(int width, int height, const DirectionLayout& lights, const DirectionLayout& views,
                const std::function<AnalyticMaterial(size_t texel)>& material);

}  // namespace dome::btf

namespace dome::btf {

// Mark entries missing in the texels t with hash(seed, t) < texelFraction:
// random: each (view, light) entry with probability `fraction`;
// cones: the shapes occlusion makes, every entry whose light lies in a cone
// around a random light axis or whose view lies in a cone around a random
// view axis, the cones grown until `fraction` of the present entries are
// hidden. Entries already missing stay missing (with their reason); new
// ones are marked 1 (unspecified).
enum class HidePattern { Random, Cones };
void hideEntries(Btf& btf, HidePattern pattern, double fraction, double texelFraction, uint64_t seed);
// The shapes a real measurement leaves: in the same texels, each gets the
// missing mask (reasons kept) of masks[hash(seed, t) mod size] (e.g. the
// incomplete texels of a measured BTF, measuredMasks). Each mask holds one
// byte per (view, light) entry; throws std::invalid_argument when the sizes
// differ or there is none.
void hideByMasks(Btf& btf, const std::vector<std::vector<uint8_t>>& masks, double texelFraction, uint64_t seed);

}  // namespace dome::btf
