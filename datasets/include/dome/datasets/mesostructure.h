// Ground-truth materials with real mesostructure: a displacement height field
// over the base surface and a spatially varying BRDF (Lambert albedo plus an
// anisotropic GGX lobe), both solid (3D) procedural textures evaluated at
// object-space positions, so they need no parameterisation of the object.
//
// Parameters (all lengths in metres):
//   leather: grain cell size, groove depth, colour, roughness of plateaus and grooves
//   fabric:  thread period, thread height, warp and weft colours, fibre direction
//            (the weave is laid in the plane normal to `weaveNormal`, threads
//            running along `fibreDirection` and across it), along/across roughness
//   wood:    ring spacing, axis of the log, early/late wood colours, pore size and depth
#pragma once
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace dome {

// The BRDF parameters at one surface point: Lambert `albedo` under a
// dielectric GGX coat of normal reflectance `specular` (F0), with roughness
// alphaU along the surface's u direction (that of surfaceUv(), the direction
// of the fabric's warp threads) and alphaV across it. The ground-truth
// material of eval/ evaluates it with the renderer's microfacet code.
struct SvbrdfSample {
  Eigen::Vector3d albedo{0.5, 0.5, 0.5};
  double specular = 0.04;
  double alphaU = 0.3, alphaV = 0.3;
};

struct MesoMaterial {
  enum class Kind { Plain, Leather, Fabric, Wood };
  Kind kind = Kind::Leather;
  uint32_t seed = 1;
  double scale = 1.0;  // multiplies every length of the pattern (period, cell size, spacing)
  double heightScale = 1.0;  // multiplies the displacement amplitude; 0 gives the flat SVBRDF

  // Plain
  Eigen::Vector3d plainAlbedo{0.6, 0.6, 0.6};
  double plainSpecular = 0.0, plainAlpha = 0.3;
  // Leather
  double leatherCell = 1.6e-3, leatherGroove = 0.25e-3;
  Eigen::Vector3d leatherColour{0.33, 0.17, 0.08};
  double leatherAlphaTop = 0.28, leatherAlphaGroove = 0.6;
  // Fabric
  double fabricPeriod = 1.2e-3, fabricHeight = 0.25e-3;
  Eigen::Vector3d warpColour{0.55, 0.08, 0.08}, weftColour{0.75, 0.65, 0.35};
  Eigen::Vector3d fibreDirection{1, 0, 0}, weaveNormal{0, 0, 1};
  double fabricAlphaAlong = 0.12, fabricAlphaAcross = 0.5, fabricSpecular = 0.06;
  // Wood
  double ringSpacing = 2.5e-3, poreSize = 0.35e-3, poreDepth = 0.12e-3, ringRelief = 0.04e-3;
  Eigen::Vector3d earlyColour{0.72, 0.52, 0.30}, lateColour{0.42, 0.24, 0.11};
  Eigen::Vector3d logAxis{1, 0.15, 0}, logCentre{0, -0.03, -0.02};
  double woodAlpha = 0.18, woodSpecular = 0.05;

  // Height above the base surface at an object-space point (zero mean, metres).
  double height(const Eigen::Vector3d& p) const;
  // Largest |height| the pattern can reach (for bounds and tessellation).
  double maxHeight() const;
  // The smallest feature length: tessellate the displaced surface finer than this.
  double featureSize() const;
  // BRDF parameters at an object-space point.
  SvbrdfSample svbrdf(const Eigen::Vector3d& p) const;
  // Texture coordinates (metres) whose u axis is the fibre direction: the
  // projection onto the weave plane. Ground-truth meshes carry them, so the
  // renderer's tangent (dp/du) follows the warp threads.
  Eigen::Vector2d surfaceUv(const Eigen::Vector3d& p) const;
};

std::string kindName(MesoMaterial::Kind kind);
MesoMaterial::Kind kindFromName(const std::string& name);  // InputError for unknown names
MesoMaterial makeMesoMaterial(const std::string& name);    // "plain", "leather", "fabric", "wood" with defaults

nlohmann::json jsonFromMesoMaterial(const MesoMaterial& material);
// Missing keys keep their defaults; unknown keys and keys of the wrong type
// are an InputError naming `where` (keys and defaults: datasets/README.md).
MesoMaterial mesoMaterialFromJson(const nlohmann::json& json, const std::string& where);

}  // namespace dome
