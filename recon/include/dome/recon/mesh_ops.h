// Post-processing of hull meshes that keeps them closed 2-manifolds: Taubin's
// lambda|mu smoothing (no shrinkage) and quadric edge-collapse decimation
// (Garland & Heckbert 1997) with the checks that keep the surface manifold.
#pragma once
#include "dome/datasets/mesh.h"

namespace dome::recon {

// `iterations` pairs of a shrinking (lambda > 0) and an inflating (mu < -lambda)
// umbrella step; connectivity is untouched.
void taubinSmooth(TriangleMesh& mesh, int iterations, double lambda = 0.5, double mu = -0.53);

struct DecimateStats {
  size_t collapses = 0;
  size_t rejected = 0;  // collapses refused because they would break the manifold or flip a face
};

// Collapse edges in order of quadric error until at most `targetTriangles`
// remain (or no collapse is allowed). An edge is collapsed only if the link
// condition holds, no face would be duplicated, and no remaining face flips
// or degenerates, so a closed 2-manifold stays one, with the same genus.
// Normals are recomputed; other attributes are dropped.
TriangleMesh decimate(const TriangleMesh& mesh, size_t targetTriangles, DecimateStats* stats = nullptr);

}  // namespace dome::recon
