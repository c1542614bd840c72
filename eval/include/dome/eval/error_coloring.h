// Error-coloured meshes: each vertex coloured by its distance to another
// mesh through the viridis map over [0, maxDistance] (color_map.h), for
// viewing in any PLY viewer (MeshLab, Blender) or rendering in a report.
#pragma once
#include "dome/datasets/mesh.h"
#include "dome/eval/point_mesh_distance.h"

#include <cstdint>
#include <vector>

namespace dome::eval {

// Exact distance from every vertex of `mesh` to the target mesh.
std::vector<double> vertexDistances(const TriangleMesh& mesh, const PointMeshDistance& target);

// A copy of `mesh` with per-vertex colours viridis(value / maxValue); vertices
// with valid[i] == 0 (when `valid` is non-empty) are mid grey (0.5, 0.5, 0.5).
TriangleMesh colorMeshByValue(const TriangleMesh& mesh, const std::vector<double>& values, double maxValue,
                              const std::vector<uint8_t>& valid = {});

}  // namespace dome::eval
