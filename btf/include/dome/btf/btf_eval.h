// Evaluating a BTF at any (uv, light, view): the 3 light x 3 view samples of
// the triangulated layouts blended barycentrically (as the Bonn tools do),
// texels bilinearly, and a mip pyramid (2 x 2 box filter per level, blended
// trilinearly) so a distant view whose pixel covers many texels does not
// alias. Returns the stored quantity f_r * cos(theta_l), linear RGB.
// Missing entries are used as stored: complete a measured BTF first.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/hemisphere.h"

#include <vector>

namespace dome::btf {

class BtfEvaluator {
 public:
  // Keeps a pointer to `btf`, which must outlive the evaluator.
  explicit BtfEvaluator(const Btf& btf, bool buildMipmaps = true);
  // uv in [0, 1]^2 (clamped); light and view in the local frame; footprint:
  // the width in uv units that the query covers (0: finest level).
  Eigen::Vector3f evaluate(const Eigen::Vector2f& uv, const Eigen::Vector3f& light, const Eigen::Vector3f& view,
                           float footprint = 0.0f) const;
  // One texel, directions interpolated (level 0).
  Eigen::Vector3f evaluateTexel(size_t texel, const Eigen::Vector3f& light, const Eigen::Vector3f& view) const;
  int levelCount() const { return int(levels_.size()) + 1; }
  const HemisphereTriangulation& lightTriangulation() const { return lights_; }
  const HemisphereTriangulation& viewTriangulation() const { return views_; }

 private:
  struct Level {
    int width, height;
    std::vector<uint16_t> values;
  };
  Eigen::Vector3f bilinear(int level, const Eigen::Vector2f& uv, const DirectionWeights& l, const DirectionWeights& v) const;
  Eigen::Vector3f texelValue(const uint16_t* texel, const DirectionWeights& l, const DirectionWeights& v) const;
  const Btf* btf_;
  HemisphereTriangulation lights_, views_;
  std::vector<Level> levels_;  // level 1, 2, ...
};

}  // namespace dome::btf
