// Ground-truth objects for synthetic dome captures: procedural shapes (sphere,
// torus, a planar material sample, and an echinite: a fossil sea urchin with a
// rounded-pentagonal outline, five ambulacral rows of tubercles and one
// concave defect on its side that no silhouette reveals), any mesh placed in
// the dome's working volume, and displacement by a mesostructure height field.
// World units are metres; the object rests on (or floats above) z = 0.
#pragma once
#include "dome/datasets/mesh.h"
#include "dome/datasets/mesostructure.h"

#include <nlohmann/json_fwd.hpp>
#include <string>

namespace dome {

struct EchiniteParams {
  double radius = 0.045;         // of the outline's circumcircle (m)
  double height = 0.042;         // of the dome above its base (m)
  double pentagonality = 0.07;   // relative depth of the outline's five lobes
  double baseFlatness = 0.25;    // underside height relative to `height`
  int tubercleRows = 2;          // per ambulacrum (five ambulacra)
  double tubercleHeight = 0.0012, tubercleRadius = 0.0022;  // m
  double defectDepth = 0.006, defectRadius = 0.011;         // m; the dent on the side
  double defectAzimuthDeg = 36.0, defectPolarDeg = 62.0;    // where it is (between two ambulacra)
  int latitudeSegments = 96, longitudeSegments = 192;
};

// Closed, outward-oriented echinite resting on z = 0.
TriangleMesh makeEchinite(const EchiniteParams& params = {});
// Radial distance of the echinite's surface along the unit direction d from its centre
// (the function makeEchinite samples), and the centre itself.
double echiniteRadiusAlong(const EchiniteParams& params, const Eigen::Vector3d& direction);
Eigen::Vector3d echiniteCentre(const EchiniteParams& params);

// A flat material sample: a square slab `size` wide and `thickness` thick on z = 0.
TriangleMesh makePlanarSample(double size = 0.08, double thickness = 0.004, int segments = 64);

// Scale uniformly so the largest extent is `size`, centre in x and y on the
// z axis, and put the lowest point at z = `floatHeight` (0: resting on the holder).
TriangleMesh placeInWorkingVolume(const TriangleMesh& mesh, double size, double floatHeight = 0.0);

// Split every triangle 1:4 (shared midpoints, so closed stays closed) until
// no edge is longer than maxEdge; normals are interpolated and renormalised.
TriangleMesh subdivideToEdgeLength(const TriangleMesh& mesh, double maxEdge, size_t maxTriangles = 8'000'000);
// Move each vertex along its base normal by the material's height there; the
// result carries area-weighted normals of the displaced surface.
TriangleMesh displaceMesh(const TriangleMesh& tessellatedBase, const MesoMaterial& material);

// Per-vertex uvs from material.surfaceUv at the vertices (of the base surface
// for a displaced mesh, which shares its vertex order), so the renderer's
// tangent follows the fibres.
void assignSurfaceUvs(TriangleMesh& mesh, const TriangleMesh& base, const MesoMaterial& material);

// A ground-truth object by name: "sphere", "torus", "sample", "echinite" or a mesh file path.
struct ObjectSpec {
  std::string shape = "echinite";
  double size = 0.09;         // largest extent (m) for spheres, tori and mesh files
  double floatHeight = 0.0;   // lowest point above z = 0
  EchiniteParams echinite;
};
// With maxEdge > 0 the shape is built (and then subdivided) so no edge is
// longer, ready for displacement; 0 gives the shape's default resolution.
TriangleMesh makeGroundTruthObject(const ObjectSpec& spec, double maxEdge = 0);
// The shape at a resolution chosen for maxEdge, without the final subdivision.
TriangleMesh makeGroundTruthShape(const ObjectSpec& spec, double maxEdge = 0);
nlohmann::json jsonFromObjectSpec(const ObjectSpec& spec);

}  // namespace dome
