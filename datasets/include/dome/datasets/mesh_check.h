// Topological and geometric checks of a triangle mesh, used by the tests of
// every stage that makes meshes.
#pragma once
#include "dome/datasets/mesh.h"

#include <string>

namespace dome {

struct MeshReport {
  size_t vertices = 0, triangles = 0, edges = 0;
  size_t boundaryEdges = 0;        // edges with one face
  size_t nonManifoldEdges = 0;     // edges with more than two faces
  size_t nonManifoldVertices = 0;  // vertices whose faces form more than one fan
  size_t misorientedEdges = 0;     // interior edges used twice in the same direction
  size_t degenerateTriangles = 0;  // repeated index or zero area
  size_t unreferencedVertices = 0;
  int components = 0;
  int genus = -1;                  // for closed orientable meshes: (2C - V + E - F) / 2 summed
  double signedVolume = 0;         // positive when faces point outward
  double area = 0;

  bool closed() const { return boundaryEdges == 0; }
  bool manifold() const { return nonManifoldEdges == 0 && nonManifoldVertices == 0; }
  bool oriented() const { return misorientedEdges == 0; }
  // Closed, 2-manifold, consistently and outward oriented, no degenerate faces.
  bool watertight() const {
    return closed() && manifold() && oriented() && degenerateTriangles == 0 && signedVolume > 0;
  }
  std::string summary() const;
};

MeshReport checkMesh(const TriangleMesh& mesh, double degenerateAreaTolerance = 0.0);

}  // namespace dome
